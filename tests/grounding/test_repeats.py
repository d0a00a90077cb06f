"""Failures taken over where their geometry is unchanged (grounding/repeats.py), and one BLAS thread while grounding.

Plain values, no simulation: the rule alone. That the engine takes failures over
in a real run (the non-monotonic problem's re-entered picks, justin seed 0) is asserted in
tests/tamp/test_tamp_problems.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from threadpoolctl import threadpool_info

from grounding.ops import Alternative, Op
from grounding.reasons import Reason
from grounding.repeats import RepeatedFailures
from grounding.robot import Simulation
from grounding.simstate import Held, SimState
from grounding.threads import one_blas_thread
from kb.pose import Pose

ARMS = {"right_arm": ("r1", "r2"), "left_arm": ("l1", "l2")}
ARGS = ("target", "right_arm", "table")
PICK = Alternative("grasp ring_90", (Op("plan_to", ("right_arm",), ("target", "pre")),
                                      Op("move_hand", ("right_arm",), (0.0,))), {"grasp": "ring_90"})


def state(**changes: object) -> SimState:
    s = SimState({"target": Pose((0.66, -0.06, 0.8)), "walls": Pose((0.66, -0.06, 0.73)),
                  "blocker": Pose((0.51, -0.06, 0.8)), "table": Pose((0.85, 0.0, 0.0))}, {},
                 {"r1": 0.1, "r2": 0.2, "l1": 0.3, "l2": 0.4})
    return s.replace(**changes) if changes else s


def failed(kind: str = "collision", *, phase: str = "filter", **fields: object) -> Simulation:
    why = Reason(kind, arm="right_arm", **({"pair": ("right_arm_link6", "walls")} if kind == "collision" else {}),
                 **fields)  # type: ignore[arg-type]
    return Simulation(False, state(), reason=why.text(), op="plan_to(right_arm)", manipulator="right_arm",
                      obj="target", phase=phase, why=why)


def memo(sim: Simulation | None = None, touched: set[str] | None = None, **note: object) -> RepeatedFailures:
    m = RepeatedFailures(ARMS)
    m.note("_object.pick", ARGS, PICK, state(), sim or failed(), {"walls"} if touched is None else touched,
           note.get("standing", {}), "pick_3")  # type: ignore[arg-type]
    return m


def moved(s: SimState, obj: str, dx: float = 0.01) -> SimState:
    p = s.poses[obj]
    return s.replace(poses={**s.poses, obj: Pose((p.p[0] + dx, p.p[1], p.p[2]), p.q)})


def test_a_failure_repeats_on_the_same_geometry_and_not_once_what_it_met_moved() -> None:
    m = memo()
    hit = m.find("_object.pick", ARGS, PICK, state())
    assert hit is not None and hit[0] == "pick_3" and hit[1].why is not None and hit[1].why.pair == ("right_arm_link6", "walls")
    # an object no failed check named moved (the blocker, put on the tray): the failure still repeats
    assert m.find("_object.pick", ARGS, PICK, moved(state(), "blocker")) is not None
    # the moving arm starts elsewhere (its start is only the IK's seed): still the same failure
    assert m.find("_object.pick", ARGS, PICK, state(robot={**state().robot, "r1": 1.0})) is not None
    # what the checks met moved, the step's own object moved, the other arm moved, a hand holds something
    assert m.find("_object.pick", ARGS, PICK, moved(state(), "walls")) is None
    assert m.find("_object.pick", ARGS, PICK, moved(state(), "target")) is None
    assert m.find("_object.pick", ARGS, PICK, state(robot={**state().robot, "l1": 1.0})) is None
    assert m.find("_object.pick", ARGS, PICK, state(held={"left_arm": Held("blocker", "base", Pose())})) is None
    # another alternative, other operations under the same label, another step's arguments
    assert m.find("_object.pick", ARGS, Alternative("grasp ring_0", PICK.ops), state()) is None
    assert m.find("_object.pick", ARGS, Alternative(PICK.label, PICK.ops[:1]), state()) is None
    assert m.find("_object.pick", ("target", "left_arm", "table"), PICK, state()) is None


def test_an_object_removed_since_is_a_change() -> None:
    assert memo().find("_object.pick", ARGS, PICK, state(removed=frozenset({"walls"}))) is None


@pytest.mark.parametrize("sim, standing", [
    (failed("no_path"), {}),  # an RRT's answer: depends on the start
    (failed(phase=""), {}),  # found while planning motions, not in the filter pass
    (failed(blocker="left_arm"), {}),  # the other arm in the way
    (failed(), {"base": [0.1, 0.2, 0.0]}),  # a mobile base's stance, chosen per attempt
    (Simulation(True, state()), {}),
], ids=["no_path", "motion_pass", "other_arm", "mobile_base", "success"])
def test_only_filter_pass_failures_of_collision_or_ik_are_kept(sim: Simulation, standing: dict[str, object]) -> None:
    assert memo(sim, standing=standing).find("_object.pick", ARGS, PICK, state()) is None


def test_no_ik_is_kept_and_an_array_argument_never_matches() -> None:
    assert memo(failed("no_ik"), set()).find("_object.pick", ARGS, PICK, state()) is not None
    arr = Alternative("q", (Op("plan_to", ("right_arm",), (np.zeros(3),)),))
    m = RepeatedFailures(ARMS)
    m.note("_object.pick", ARGS, arr, state(), failed(), set(), {}, "pick_1")
    assert m.find("_object.pick", ARGS, Alternative("q", (Op("plan_to", ("right_arm",), (np.zeros(3),)),)),
                  state()) is None


def test_one_blas_thread_inside_and_the_previous_limit_after() -> None:
    before = {i["filepath"]: i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}
    assert before, "numpy's BLAS is loaded"
    with one_blas_thread():
        assert all(i["num_threads"] == 1 for i in threadpool_info() if i["user_api"] == "blas")
    assert {i["filepath"]: i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"} == before
