"""The generated robots' URDFs are what ``grounding/robots/build.py`` makes from today's ``ontology/hands.ttl``."""

from __future__ import annotations

from pathlib import Path

import pytest

from grounding.robots.build import HAND, ROBOT_SPECS, to_urdf
from kb import load_kb

HERE = Path(__file__).resolve().parents[2] / "grounding" / "robots"


@pytest.mark.parametrize("name", sorted(ROBOT_SPECS))
def test_the_committed_urdf_is_regenerated_byte_for_byte(name: str) -> None:
    # stale after an edit of p:two_finger in hands.ttl: run python -m grounding.robots.build
    assert to_urdf(ROBOT_SPECS[name]()) == (HERE / f"{name}.urdf").read_text()


def test_the_arms_hand_is_the_kbs_two_finger() -> None:
    assert HAND == load_kb(use_env=False).hand_spec("two_finger")
