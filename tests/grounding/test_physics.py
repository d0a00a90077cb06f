"""The physics presets: the solver a scene is made with, settling by count, closed chains, the setting."""

from __future__ import annotations

import pytest
import sapien
from sim_fixtures import TABLE_TOP, box_geometry, table_geometry

from grounding.physics import PHYSICS, Physics
from grounding.playback import closed_chain
from grounding.sim import ObjectSpec, SimScene
from grounding.simstate import Segment, Settings
from kb.errors import GroundingError
from kb.pose import Pose


def test_a_quick_scene_steps_at_its_rate_with_its_solver_and_leaves_the_default_alone() -> None:
    quick = SimScene("justin", [ObjectSpec("table", table_geometry(), Pose((0.8, 0, 0)), static=True),
                                ObjectSpec("box", box_geometry((0.05, 0.05, 0.05)), Pose((0.7, 0, TABLE_TOP + 0.02)),
                                           mass=0.2)], physics=PHYSICS[Settings().physics])
    assert quick.timestep == pytest.approx(1 / 60) and not quick.scene.physx_system.config.enable_tgs
    assert sapien.physx.get_scene_config().enable_tgs  # SAPIEN's default for the next scene: unchanged
    steps = quick.settle(60)  # the box falls 2 cm, lands, and stops: counted, never timed
    assert PHYSICS["quick"].settle_quiet < steps < 60
    assert quick.get_pose("box").p[2] == pytest.approx(TABLE_TOP, abs=2e-3)
    assert quick.settle(60) == PHYSICS["quick"].settle_quiet  # nothing moves any more
    assert PHYSICS["fast"].timestep == pytest.approx(1 / 120) and not PHYSICS["fast"].tgs


def test_a_plan_holding_one_object_in_two_hands_is_a_closed_chain() -> None:
    def bind(arm: str, obj: str, link: str = "base", fixed: bool = False) -> Segment:
        return Segment("bind", (arm,), obj=obj, link=link, fixed=fixed)

    shear = [bind("right_arm", "shear"), bind("left_arm", "shear", "blade2")]
    handover = [bind("right_arm", "bottle"), Segment("release", ("right_arm",), obj="bottle"),
                bind("left_arm", "bottle")]
    pump = [bind("right_arm", "bowl"), bind("left_arm", "dispenser", "pump", fixed=True),
            bind("right_arm", "dispenser", "pump", fixed=True)]
    assert closed_chain(shear) and not closed_chain(handover) and not closed_chain(pump)
    assert PHYSICS["quick"].closed_chain is PHYSICS["fast"].closed_chain is PHYSICS["fine"]
    assert PHYSICS["fine"].closed_chain is None


def test_the_physics_setting_names_a_preset() -> None:
    assert Settings().physics == "quick" and Settings.from_dict({"physics": "fine"}).physics == "fine"
    with pytest.raises(GroundingError, match="setting physics is one of fine, fast, quick, got 'slow'"):
        Settings.from_dict({"physics": "slow"})
    with pytest.raises(GroundingError, match="a rate of 30..2000 Hz"):
        Physics(rate=10)
