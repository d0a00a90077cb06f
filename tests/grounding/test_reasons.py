"""Failure reasons as data: every kind renders its sentence from its fields and round-trips through JSON."""

from __future__ import annotations

import json
from dataclasses import replace

import jsonschema
import pytest

from grounding.reasons import KINDS, Reason
from grounding.trace import schema

CASES = [
    (Reason("no_ik", arm="right_arm", target=(0.5, -0.1, 0.9), at="line"),
     "no IK for right_arm along the straight line to (0.500, -0.100, 0.900)", "no_ik"),
    (Reason("no_ik", arm="left_arm", obj="hedge_shear", target=(0.4, 0.2, 1.0), at="follow"),
     "no IK for left_arm following hedge_shear to (0.400, 0.200, 1.000)", "no_ik"),
    (Reason("collision", arm="right_arm", target=(0.6, 0.0, 0.91), at="ik", pair=("right_arm_link4", "big_bottle"),
            more=2), "no collision-free IK for right_arm at (0.600, 0.000, 0.910): collision between right_arm_link4 "
     "and big_bottle (and 2 more pairs)", "collision"),
    (Reason("collision", arm="right_arm", pair=("right_arm_palm", "ketchup_dispenser"), at="path", more=1),
     "collision between right_arm_palm and ketchup_dispenser (and 1 more pair) along the path", "collision"),
    (Reason("collision", arm="right_arm", pair=("right_arm_finger2", "bottle"), at="opening"),
     "opening the hand: collision between right_arm_finger2 and bottle", "collision"),
    (Reason("collision", arm="right_arm", obj="bowl", pair=("right_arm_finger1", "bowl"), at="pregrasp", value=0.08),
     "pre-grasp opening 0.080 m: collision between right_arm_finger1 and bowl", "collision"),
    (Reason("no_path", arm="left_arm", target=(0.3, 0.3, 1.0), status="no_path", detail="budget of 10000 checks"),
     "no path for left_arm to (0.300, 0.300, 1.000) (budget of 10000 checks)", "no_path"),
    (Reason("not_held", arm="right_arm", obj="bowl"), "right_arm does not hold bowl", "precondition"),
    (Reason("empty_hand", arm="right_arm"), "right_arm holds nothing to squeeze", "precondition"),
    (Reason("already_holding", arm="right_arm", obj="tray"), "right_arm already holds tray", "precondition"),
    (Reason("already_held", arm="left_arm", obj="hedge_shear", link="handle2"), "hedge_shear/handle2 is already held",
     "precondition"),
    (Reason("static", arm="right_arm", obj="table"), "table is static; it cannot be held", "precondition"),
    (Reason("too_far", arm="right_arm", obj="bowl", link="base", value=0.734),
     "right_arm is 0.73 m from bowl; too far to hold it", "out_of_reach"),
    (Reason("not_provided", robot="single_arm", detail="follow"), "robot single_arm does not provide operation follow",
     "unsupported"),
    (Reason("no_stance", arm="l_arm", obj="b1", target=(0.62, 2.8, 0.88), value=2, status="collision",
            detail="(0.57, 2.13, 70 deg) collision; (0.63, 2.28, 70 deg) collision"),
     "no base pose lets l_arm reach b1 at (0.620, 2.800, 0.880): 2 tried, mostly collision ((0.57, 2.13, 70 deg) "
     "collision; (0.63, 2.28, 70 deg) collision)", "out_of_reach"),
    (Reason("no_stance", arm="r_arm", obj="b1", target=(0.62, 2.8, 0.88), value=0),
     "no base pose lets r_arm reach b1 at (0.620, 2.800, 0.880): none lies within the base's bounds", "out_of_reach"),
    (Reason("collision", arm="left_arm", target=(0.6, -0.22, 0.96), at="ik", pair=("left_arm_palm", "right_arm_link4"),
            blocker="right_arm"),
     "no collision-free IK for left_arm at (0.600, -0.220, 0.960): collision between left_arm_palm and "
     "right_arm_link4 (right_arm in the way)", "collision"),
    (Reason("collision", arm="l_arm", at="goal", pair=("l_forearm_link", "b3"), blocker="r_arm",
            detail="collision between l_forearm_link and r_gripper_l_finger_link at the goal"),
     "collision between l_forearm_link and b3 at the goal (r_arm in the way; parked, then: collision between "
     "l_forearm_link and r_gripper_l_finger_link at the goal)", "collision"),
    (Reason("no_grasp_fits", arm="right_arm", obj="bottle", value=0.06, status="too_wide",
            detail="object width 0.0600 m is more than the hand's opening 0.0497 m"),
     "no grasp of bottle fits the hand of right_arm: object width 0.0600 m is more than the hand's opening 0.0497 m",
     "no_grasp_fits"),
    (Reason("knowledge", arm="right_arm", obj="sink", detail="ontology/objects/tamp.ttl:40: sink has no graspSet"),
     "the knowledge of sink lacks what the step needs: ontology/objects/tamp.ttl:40: sink has no graspSet",
     "knowledge"),
]


@pytest.mark.parametrize("reason, text, family", CASES, ids=[c[0].kind + "-" + (c[0].at or "") for c in CASES])
def test_sentence_is_rendered_from_the_fields(reason: Reason, text: str, family: str) -> None:
    assert reason.text() == text and reason.family == family
    data = json.loads(json.dumps(reason.to_json()))
    assert data["text"] == text and Reason.from_json(data) == reason
    jsonschema.validate(data, {"$defs": schema()["$defs"], "$ref": "#/$defs/reason"})


def test_every_kind_is_covered_and_unknown_kinds_are_refused() -> None:
    assert {c[0].kind for c in CASES} == set(KINDS)
    with pytest.raises(ValueError, match="reason kind 'bad_luck' must be one of no_ik, collision"):
        Reason("bad_luck")


def test_a_failure_fact_records_the_reasons_family_pair_obstacle_and_value() -> None:
    """What the world's failure facts store is derived from the reason, not from its sentence."""
    from grounding.engine import fact_reason
    from grounding.engine import NO_FACT_KINDS
    from kb.records import REASON_KINDS

    # every family is a failure-fact kind, but those never written as a fact (no grasp fits, missing knowledge)
    assert {c[2] for c in CASES} - set(NO_FACT_KINDS) <= set(REASON_KINDS)
    assert not set(NO_FACT_KINDS) & set(REASON_KINDS)
    hit = Reason("collision", arm="right_arm", pair=("right_arm_palm", "cubby/roof"), at="path")
    fr = fact_reason(hit, {"cubby", "bottle"})
    assert (fr.kind, fr.pair, fr.obstacle, fr.text, fr.numbers) == (
        "collision", ("right_arm_palm", "cubby/roof"), "cubby", hit.text(), ())
    far = Reason("too_far", arm="right_arm", obj="bowl", value=0.734)
    fr = fact_reason(far, {"bowl"})
    assert (fr.kind, fr.obstacle, fr.numbers) == ("out_of_reach", "", (("distance", 0.734),))
    fr = fact_reason(Reason("collision", arm="right_arm", obj="bowl", pair=("right_arm_finger1", "bowl"),
                            at="pregrasp", value=0.08), {"bowl"})
    assert (fr.obstacle, fr.numbers) == ("bowl", (("opening", 0.08),))


def test_the_arm_in_the_way_is_the_failure_facts_blocker_not_its_obstacle() -> None:
    from grounding.engine import fact_reason

    # the PR2's tower: l_arm's fingers hit b3's neighbour with r_arm in the way
    why = Reason("collision", arm="l_arm", pair=("l_forearm_link", "r_gripper_l_finger_link"), at="goal",
                 blocker="r_arm")
    fr = fact_reason(why, {"b1", "b2", "b3"})
    assert (fr.kind, fr.obstacle, fr.blocker) == ("collision", "", "r_arm")
    fr = fact_reason(replace(why, pair=("l_forearm_link", "b3")), {"b1", "b2", "b3"})
    assert (fr.obstacle, fr.blocker) == ("b3", "r_arm")
