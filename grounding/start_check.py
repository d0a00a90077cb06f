"""The robot's part of the physical checks of a world: no object inside the robot at its start.

:func:`kb.physical.check_physical` checks the objects of a world, and the
robot's links fixed to its base, when it is loaded; the moving links need
their poses from the URDF at the start configuration, which the kb cannot
compute without the kinematics. So the whole robot is checked here, when
grounding starts (:class:`grounding.session.Grounding`, which ``pragmata run``
and the library's ``run_task`` build before planning), with the collision
geometry the motions are checked with: the planning scene's exact FCL world
(:mod:`grounding.sim.collision`), objects as :mod:`kb.collide` builds them.
``pragmata plan`` and ``lint`` do not load the robot's kinematics, so they see
only the fixed links.

A robot link and an object may touch (signed distance down to minus the
tolerance); a deeper overlap is a :class:`~kb.errors.PhysicalError` of kind
``penetration`` naming the object, the robot and its link, at the object's
line in the scene file it came from (:func:`kb.physical.source_of`).
"""

from __future__ import annotations

from kb import KnowledgeBase
from kb.collide import fcl_object
from kb.physical import PhysicalError, bodies, contact_tolerance, source_of

from .planning import PlanningScene
from .sim.scene import GROUND, part_name
from .simstate import SimState

__all__ = ["check_robot_start"]


def check_robot_start(kb: KnowledgeBase, scene: PlanningScene, state: SimState, *, robot: str,
                      tolerance: float) -> None:
    """Refuse a start state in which an object lies inside the robot deeper than ``tolerance`` metres.

    :raises PhysicalError: kind ``penetration``, objects ``(object, robot)``, the depth as ``distance``.
    """
    from kb import mplib_core  # noqa: F401  (mplib's core without its planner)
    from mplib.pymp.collision_detection import fcl

    tol = contact_tolerance(tolerance)
    result = scene.check(state)
    if result.ok:
        return
    links = set(scene.model.link_names)
    model = scene.planner.exact.model.get_fcl_model()
    link_objects = {o.name: o for o in model.get_collision_objects()}
    bods = bodies(kb)
    held = {f[1] for f in kb.world.facts("bound") if len(f) == 3}  # a held object touches its hand
    request = fcl.DistanceRequest(enable_signed_distance=True)
    for a, b in result.pairs:
        link, part = (a, b) if a in links else (b, a)
        if link not in links or part in links or part == GROUND or link not in link_objects:
            continue  # object-object pairs are the kb's check; the floor carries the robot
        obj = part.split("/")[0]
        if obj in held:
            continue
        parts = [x for x in bods.get(obj, []) if part_name(obj, x.link) == part]
        depth = max((-float(fcl.distance(link_objects[link], fcl_object(part, x.link_pose, [x.shape]),
                                         request).min_distance) for x in parts), default=0.0)
        if depth > tol:
            path, lines = source_of(kb.world)
            raise PhysicalError(f"{obj!r} and the robot {robot} (its link {link}) overlap by {depth:.3f} m at the "
                                f"robot's start configuration (tolerance {tol:g} m)", kind="penetration",
                                objects=(obj, robot), distance=depth, path=path, line=lines.get(obj))
