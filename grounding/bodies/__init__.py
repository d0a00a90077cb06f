"""Template bodies (process models) and the registry ontologies name them from."""

from .registry import BODIES as BODIES, Body as Body, BodyContext as BodyContext, LaterStep as LaterStep
from .registry import origin as origin, register as register, registered as registered, resolve as resolve

__all__ = ["BODIES", "Body", "BodyContext", "LaterStep", "origin", "register", "registered", "resolve"]
