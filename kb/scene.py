"""Scene files: the initial world of a task (objects, where they are, robot, goal).

Format (YAML)::

    robot: justin                       # a subclass of p:_robot
    goal: (on small_bottle tray)        # optional default goal, a PDDL formula
    objects:                            # name -> description, in order
      table:  {class: table, pose: "0.8 0 0"}             # pose: "x y z [roll pitch yaw]"
      tray:   {class: tray, on: table, at: "0.6 -0.2"}    # at: "x y [yaw]" on the support's top
      ketchup: {class: ketchup}                           # a content has no pose
      dispenser: {class: ketchup_dispenser, on: table, at: "0.8 0 180", joints: {pump_joint: 0}}
    facts:
      - (filled dispenser ketchup)

``on: X`` both places the object on X's support area (with ``at``) and states
the fact ``(on name X)``. Errors name the file and line.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .errors import OntologyError, SceneError, WorldError
from .knowledge import KnowledgeBase
from .ontology import closest
from .pose import Pose
from .worldfile import FORMATS as SAVED_WORLD_FORMATS

#: suffixes of files loaded as saved worlds instead of YAML scenes
SAVED_WORLD_SUFFIXES = tuple(SAVED_WORLD_FORMATS)

OBJECT_KEYS = {"class", "pose", "on", "at", "probability", "joints"}
TOP_KEYS = {"robot", "robot_pose", "goal", "objects", "facts", "description", "name"}


@dataclass(frozen=True)
class Scene:
    """What a scene file states besides the world it creates: robot, goal, objects in order."""

    name: str
    path: Path
    robot: str | None
    goal: str | None
    description: str = ""
    objects: tuple[str, ...] = field(default_factory=tuple)


def _line(node: yaml.Node) -> int:
    return node.start_mark.line + 1


def _value(node: yaml.Node) -> Any:
    return yaml.safe_load(yaml.serialize(node))


def parse_fact(text: str) -> tuple[str, ...]:
    """``"(on a b)"`` -> ``("on", "a", "b")``; ``ValueError`` for anything else."""
    toks = text.replace("(", " ( ").replace(")", " ) ").split()
    if len(toks) < 3 or toks[0] != "(" or toks[-1] != ")" or "(" in toks[1:] or ")" in toks[:-1]:
        raise ValueError(f"fact {text!r} must look like '(predicate arg ...)'")
    return tuple(toks[1:-1])


def support_top(kb: KnowledgeBase, support: str) -> Pose:
    """World pose of the centre of ``support``'s support area (its top surface)."""
    area = kb.get_prop(support, "supportArea", default=None)
    base = kb.world.pose(support)
    return base * area.offset if area is not None else base


def load_scene(kb: KnowledgeBase, path: str | Path, *, robot: str | None = None) -> Scene:
    """Create the world of a scene file in ``kb.world`` (which should be empty).

    ``robot`` replaces the robot the scene names (e.g. ``single_arm``). A
    world saved by ``pragmata run --save-world`` (``.trig`` or ``.nq``: every
    graph, with its failure facts and experience; ``.ttl``: the world graph
    only, see :mod:`kb.worldfile`) is loaded as it is, and has no goal.
    """
    override = robot
    path = Path(path)
    if path.suffix.lower() in SAVED_WORLD_SUFFIXES:
        return _load_saved_world(kb, path, override)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise SceneError(f"cannot read scene file: {e.strerror}", path=path) from None
    try:
        root = yaml.compose(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        raise SceneError(f"YAML syntax error: {getattr(e, 'problem', e)}", path=path,
                         line=mark.line + 1 if mark else None) from None
    if not isinstance(root, yaml.MappingNode):
        raise SceneError("a scene file must be a mapping with 'objects' (and 'robot', 'goal', 'facts')",
                         path=path, line=1)
    top = {k.value: v for k, v in root.value}
    for k, v in root.value:
        if k.value not in TOP_KEYS:
            raise SceneError(f"unknown key {k.value!r}{closest(k.value, TOP_KEYS)}", path=path, line=_line(k))
    world = kb.world
    robot = str(_value(top["robot"])) if "robot" in top else None
    if override is not None:
        try:
            world.set_robot(override)
        except OntologyError as e:
            raise SceneError(f"--robot: {e.message}", path=path) from None
        robot = override
    elif robot is not None:
        try:
            world.set_robot(robot)
        except OntologyError as e:
            raise SceneError(e.message, path=path, line=_line(top["robot"])) from None
    if "robot_pose" in top and override is None:  # a pose for the scene's robot; another keeps its own
        try:
            world.set_robot_base(Pose.parse(str(_value(top["robot_pose"]))))
        except ValueError as e:
            raise SceneError(f"robot_pose: {e}", path=path, line=_line(top["robot_pose"])) from None
    names: list[str] = []
    objects = top.get("objects")
    if objects is not None and not isinstance(objects, yaml.MappingNode):
        raise SceneError("'objects' must map names to descriptions", path=path, line=_line(objects))
    for key, node in (objects.value if objects is not None else []):
        name = key.value
        names.append(name)
        _add_object(kb, path, name, key, node)
    for node in (top["facts"].value if "facts" in top else []):
        try:
            fact = parse_fact(str(_value(node)))
            world.assert_fact(fact[0], *fact[1:])
        except (ValueError, WorldError, OntologyError) as e:
            raise SceneError(str(e), path=path, line=_line(node)) from None
    goal = str(_value(top["goal"])) if "goal" in top else None
    desc = str(_value(top["description"])) if "description" in top else ""
    name = str(_value(top["name"])) if "name" in top else path.stem
    return Scene(name, path, robot, goal, desc, tuple(names))


def _add_object(kb: KnowledgeBase, path: Path, name: str, key: yaml.Node, node: yaml.Node) -> None:
    world = kb.world
    if not isinstance(node, yaml.MappingNode):
        raise SceneError(f"object {name!r} must be a mapping with at least 'class'", path=path, line=_line(key))
    fields = {k.value: v for k, v in node.value}
    for k, _ in node.value:
        if k.value not in OBJECT_KEYS:
            raise SceneError(f"object {name!r}: unknown key {k.value!r}{closest(k.value, OBJECT_KEYS)}",
                             path=path, line=_line(k))
    if "class" not in fields:
        raise SceneError(f"object {name!r} has no 'class'", path=path, line=_line(key))
    cls = str(_value(fields["class"]))
    if cls not in kb.classes:
        raise SceneError(f"object {name!r}: unknown class {cls!r}{closest(cls, kb.classes)}",
                         path=path, line=_line(fields["class"]))
    if kb.classes[cls].abstract:
        concrete = [c for c in kb.subclasses(cls) if not kb.classes[c].abstract]
        hint = f"; physical classes below it: {', '.join(concrete)}" if concrete else ""
        raise SceneError(f"object {name!r}: {cls} is an abstract class and cannot be instantiated{hint}",
                         path=path, line=_line(fields["class"]))

    def err(field_: str, msg: str) -> SceneError:
        return SceneError(f"object {name!r}: {msg}", path=path, line=_line(fields[field_]))

    pose = None
    support = str(_value(fields["on"])) if "on" in fields else None
    if support is not None and not world.has(support):
        raise err("on", f"support {support!r} is not (yet) in the scene; list it before {name!r}")
    try:
        if "pose" in fields:
            pose = Pose.parse(str(_value(fields["pose"])))
        elif "at" in fields:
            if support is None:
                raise err("at", "'at' needs 'on' (the support whose top it is on)")
            nums = [float(x) for x in str(_value(fields["at"])).replace(",", " ").split()]
            if len(nums) not in (2, 3):
                raise err("at", f"at {_value(fields['at'])!r} must be 'x y [yaw_degrees]'")
            top = support_top(kb, support)
            pose = Pose.from_xyz_rpy((nums[0], nums[1], top.p[2]), (0, 0, nums[2] if len(nums) == 3 else 0.0))
    except ValueError as e:
        raise err("pose" if "pose" in fields else "at", str(e)) from None
    prob = float(_value(fields["probability"])) if "probability" in fields else 1.0
    joints = _value(fields["joints"]) if "joints" in fields else None
    try:
        world.add_instance(name, cls, pose=pose, probability=prob,
                           joint_values={str(k): float(v) for k, v in joints.items()} if joints else None)
        if support is not None:
            world.assert_fact("on", name, support)
    except (WorldError, OntologyError) as e:
        raise SceneError(str(e), path=path, line=_line(key)) from None


def _load_saved_world(kb: KnowledgeBase, path: Path, robot: str | None) -> Scene:
    try:
        kb.world.load(path)
    except WorldError as e:
        raise SceneError(str(e)) from None  # the message already names the file (and line)
    saved = kb.world.robot()
    if robot is not None and robot != saved:
        raise SceneError(f"a saved world keeps its robot ({saved}); --robot {robot} cannot replace it", path=path)
    return Scene(path.stem, path, saved, None, "saved world", tuple(kb.world.instances()))
