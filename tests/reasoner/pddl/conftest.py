"""Fixtures for the tests of :mod:`reasoner.pddl` (data in ``fixtures/``, world in ``pddl_world.py``)."""

from __future__ import annotations

import pytest
from pddl_world import pick_place_domain, pick_place_problem

from reasoner.pddl import Domain, Problem


@pytest.fixture(scope="session")
def domain() -> Domain:
    return pick_place_domain()


@pytest.fixture(scope="session")
def problem() -> Problem:
    return pick_place_problem()
