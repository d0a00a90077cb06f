"""pragmata's packaged ontology: Turtle files and their XML catalog, shipped as package data.

This folder holds data, not code. It is an importable package only so that an
installed pragmata finds its files through :func:`importlib.resources.files`
(:mod:`kb.resources`), wherever it is installed.
"""
