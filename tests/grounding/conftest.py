"""Session fixtures for the grounding tests (robot models are loaded once)."""

from __future__ import annotations

import pytest

from grounding.sim import RobotModel


@pytest.fixture(scope="session")
def justin() -> RobotModel:
    return RobotModel("justin")


@pytest.fixture(scope="session")
def single_arm() -> RobotModel:
    return RobotModel("single_arm")
