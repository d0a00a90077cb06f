"""Scene files: the initial world of a task (objects, where they are, robot, goal).

Format (YAML)::

    robot: justin                       # a subclass of p:_robot
    goal: (on small_bottle tray)        # optional default goal, a PDDL formula
    objects:                            # name -> description, in order
      table:  {class: table, pose: {x: 0.8, y: 0, z: 0}}  # pose: x y z [roll pitch yaw]
      tray:   {class: tray, on: table, at: {x: 0.6, y: -0.2}}   # at: x y [yaw] on the support's top
      ketchup: {class: ketchup}                           # a content has no pose
      dispenser: {class: ketchup_dispenser, on: table, at: {x: 0.8, y: 0, yaw: 180}, joints: {pump_joint: 0}}

A pose is a mapping of numbers (metres, degrees; an absent component is 0), named
like the components of a ``pc:Pose`` in Turtle (docs/typed-knowledge.md); the old
text form (``pose: "0.8 0 0"``) is refused at its line with the new form.
    facts:
      - (filled dispenser ketchup)

``on: X`` both places the object on X's support area (with ``at``) and states
the fact ``(on name X)``. Errors name the file and line, and a scene that fails
to load leaves the world as it was. What is checked (the type of every field,
the file's size, number ranges, support cycles, names): ``docs/input-limits.md``.
A loaded world must also be physically possible (every ``on`` a contact, no
bodies inside each other: :mod:`kb.physical`, ``docs/physical-checks.md``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from . import limits
from .errors import OldSceneFormError, OntologyError, PragmataError, RobotError, SceneError, WorldError
from .knowledge import KnowledgeBase
from .locate import text_line
from .ontology import closest
from .physical import CONTACT_TOLERANCE, check_physical, saved_world_lines
from .pose import Pose
from .typedform import SCENE_KEYS, old_form, old_forms_read, refusal, scene_value
from .validate import check_instance_name, check_world
from .worldfile import FORMATS as SAVED_WORLD_FORMATS

#: suffixes of files loaded as saved worlds instead of YAML scenes
SAVED_WORLD_SUFFIXES = tuple(SAVED_WORLD_FORMATS)

OBJECT_KEYS = {"class", "pose", "on", "at", "probability", "joints"}
TOP_KEYS = {"robot", "robot_pose", "goal", "objects", "facts", "description", "name", "layout"}
LAYOUT_KEYS = {"draw", "table", "robot"}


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


_KIND = {yaml.MappingNode: "a mapping", yaml.SequenceNode: "a list", yaml.ScalarNode: "a single value"}
#: libyaml's parser when PyYAML has it (about 3x faster than the pure-Python one); safe types only
_LOADER: Any = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _Doc:
    """One composed scene file: typed access to its nodes, errors at their lines."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def error(self, message: str, node: yaml.Node | None = None) -> SceneError:
        return SceneError(message, path=self.path, line=_line(node) if node is not None else None)

    def value(self, node: yaml.Node) -> Any:
        """The plain value of a node (YAML's safe types only: no tags that build Python objects)."""
        try:
            return yaml.load(yaml.serialize(node), Loader=_LOADER)
        except yaml.YAMLError as e:
            raise self.error(f"unsupported YAML value: {getattr(e, 'problem', None) or e}", node) from None

    def scalar(self, node: yaml.Node, what: str, example: str) -> Any:
        """The value of a single-value node (never a list or mapping, however it was built with aliases)."""
        if not isinstance(node, yaml.ScalarNode):
            raise self.error(f"{what} must be a single value such as {example}, not {_KIND[type(node)]}", node)
        value = self.value(node)
        if value is None:
            raise self.error(f"{what} is empty; expected a value such as {example}", node)
        return value

    def text(self, node: yaml.Node, what: str, example: str) -> str:
        """A single value as text (a number too: ``class: 5`` is the text ``5``)."""
        return str(self.scalar(node, what, example))

    def mapping(self, node: yaml.Node, what: str) -> list[tuple[yaml.Node, yaml.Node]]:
        """The (key, value) pairs of a mapping; a key given twice is an error at its second place."""
        if not isinstance(node, yaml.MappingNode):
            raise self.error(f"{what} must be a mapping (name: value), not {_KIND[type(node)]}", node)
        seen: dict[str, int] = {}
        for k, _ in node.value:
            if not isinstance(k, yaml.ScalarNode):
                raise self.error(f"{what}: a key must be a name, not {_KIND[type(k)]}", k)
            if k.value in seen:
                raise self.error(f"{what}: {k.value!r} is given twice (first at line {seen[k.value]})", k)
            seen[k.value] = _line(k)
        return list(node.value)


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


def load_scene(kb: KnowledgeBase, path: str | Path, *, robot: str | None = None,
               contact_tolerance: float = CONTACT_TOLERANCE, seed: int = 0) -> Scene:
    """Create the world of a scene file in ``kb.world`` (which should be empty).

    ``robot`` replaces the robot the scene names (e.g. ``single_arm``). A
    world saved by ``pragmata run --save-world`` (``.trig`` or ``.nq``: every
    graph, with its failure facts and experience; ``.ttl``: the world graph
    only, see :mod:`kb.worldfile`) is loaded as it is, and has no goal.

    A scene with ``layout:`` draws its objects from ``seed`` (:mod:`kb.layouts`); other scenes ignore it.

    Either way the world must be physically true (:func:`kb.physical.check_physical`, with
    ``contact_tolerance`` metres of gap or overlap counted as contact) before it is kept.

    :raises SceneError: at the file and line of the first problem; the world is then left unchanged.
    :raises kb.PhysicalError: (a ``SceneError``) for a world that cannot be, with its kind,
        objects and distance.
    """
    override = robot
    path = Path(path)
    if path.suffix.lower() in SAVED_WORLD_SUFFIXES:
        return _load_saved_world(kb, path, override, contact_tolerance)
    snap = kb.world.snapshot()
    try:
        lines: dict[Any, int] = {}
        scene = _load_yaml(kb, path, override, lines, seed)
        check_physical(kb, tolerance=contact_tolerance, path=path, lines=lines)
        return scene
    except PragmataError:
        kb.world.restore(snap)
        raise


def _read(path: Path, limit: int, what: str) -> bytes:
    """The bytes of a scene file or saved world; a folder or a file over ``limit`` is refused unread."""
    try:
        limits.check_file(path, limit, what)
        return path.read_bytes()
    except ValueError as e:
        raise SceneError(str(e), path=path) from None
    except OSError as e:
        raise SceneError(f"cannot read {what}: {e.strerror or e}", path=path) from None


def _compose(path: Path) -> yaml.Node:
    data = _read(path, limits.MAX_SCENE_BYTES, "scene file")
    if b"\0" in data:
        raise SceneError("a binary file, not a YAML scene file", path=path)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise SceneError(f"not UTF-8 text (byte {e.start}); a scene file is YAML text", path=path,
                         line=data[: e.start].count(b"\n") + 1) from None
    try:
        root = yaml.compose(text, Loader=_LOADER)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        raise SceneError(f"YAML syntax error: {getattr(e, 'problem', None) or e}", path=path,
                         line=mark.line + 1 if mark else None) from None
    if not isinstance(root, yaml.MappingNode):
        raise SceneError("a scene file must be a mapping with 'objects' (and 'robot', 'goal', 'facts')",
                         path=path, line=1)
    return root


def _load_yaml(kb: KnowledgeBase, path: Path, override: str | None, lines: dict[Any, int], seed: int = 0) -> Scene:
    """The scene's world; ``lines`` gets the line of each object and of each ``on`` fact."""
    doc = _Doc(path)
    pairs = doc.mapping(_compose(path), "the scene")
    top = {k.value: v for k, v in pairs}
    for k, _ in pairs:
        if k.value not in TOP_KEYS:
            raise doc.error(f"unknown key {k.value!r}{closest(k.value, TOP_KEYS)}", k)
    if "objects" not in top and "layout" not in top:
        raise SceneError("a scene needs 'objects:' (name: {class: ..., pose: ...}, one per line)", path=path, line=1)
    world = kb.world
    robot = doc.text(top["robot"], "'robot'", "justin") if "robot" in top else None
    if override is not None:
        try:
            world.set_robot(override)
        except OntologyError as e:
            if isinstance(e, RobotError) and e.path is not None:
                raise  # the robot's own description is at fault: its file and line, not the scene's
            raise SceneError(f"--robot: {e.message}", path=path) from None
        robot = override
    elif robot is not None:
        try:
            world.set_robot(robot)
        except OntologyError as e:
            if isinstance(e, RobotError) and e.path is not None:
                raise
            raise doc.error(e.message, top["robot"]) from None
    if "robot_pose" in top and override is None:  # a pose for the scene's robot; another keeps its own
        try:
            world.set_robot_base(_pose(doc, top["robot_pose"], "robot_pose", "'robot_pose'"))
        except ValueError as e:
            raise doc.error(f"robot_pose: {e}", top["robot_pose"]) from None
    names: list[str] = []
    if "layout" in top:
        names.extend(_add_layout(kb, doc, top["layout"], lines, seed))
    for key, node in doc.mapping(top["objects"], "'objects'") if "objects" in top else ():
        names.append(key.value)
        _add_object(kb, doc, key.value, key, node, lines)
    facts = top.get("facts")
    if facts is not None and not (isinstance(facts, yaml.ScalarNode) and doc.value(facts) is None):
        if not isinstance(facts, yaml.SequenceNode):
            raise doc.error(f"'facts' must be a list with one '- (predicate arg ...)' per line, not "
                            f"{_KIND[type(facts)]}", facts)
        for node in facts.value:
            _add_fact(kb, doc, node, lines)
    goal = doc.text(top["goal"], "'goal'", "'(on small_bottle tray)'") if "goal" in top else None
    desc = doc.text(top["description"], "'description'", "a sentence") if "description" in top else ""
    name = doc.text(top["name"], "'name'", "pick_and_place") if "name" in top else path.stem
    return Scene(name, path, robot, goal, desc, tuple(names))


def _add_layout(kb: KnowledgeBase, doc: _Doc, node: yaml.Node, lines: dict[Any, int], seed: int) -> list[str]:
    """``layout: {draw: NAME, table: {ROBOT: {x: .., y: .., z: ..}}, robot: {ROBOT: POSE}}``: the objects drawn
    (:mod:`kb.layouts`), and where the robot starts when ``robot`` names it."""
    from .layouts import LAYOUTS, draw

    pairs = doc.mapping(node, "'layout'")
    fields = {k.value: v for k, v in pairs}
    for k, _ in pairs:
        if k.value not in LAYOUT_KEYS:
            raise doc.error(f"layout: unknown key {k.value!r}{closest(k.value, LAYOUT_KEYS)}", k)
    for need in ("draw", "table"):
        if need not in fields:
            raise doc.error(f"layout needs {need!r} ({', '.join(sorted(LAYOUT_KEYS))})", node)
    name = doc.text(fields["draw"], "layout: 'draw'", "peer_packed")
    if name not in LAYOUTS:
        raise doc.error(f"layout: unknown layout {name!r}{closest(name, LAYOUTS)} (known: {', '.join(LAYOUTS)})",
                        fields["draw"])
    tables = {k.value: v for k, v in doc.mapping(fields["table"], "layout: 'table'")}
    robot = kb.world.robot()
    if robot not in tables:
        raise doc.error(f"layout: no table pose for robot {robot!r} (given for {', '.join(sorted(tables))})",
                        fields["table"])
    try:
        table = _pose(doc, tables[robot], "table", f"layout: table for {robot}")
    except ValueError as e:
        raise doc.error(f"layout: table for {robot}: {e}", tables[robot]) from None
    starts = {k.value: v for k, v in doc.mapping(fields["robot"], "layout: 'robot'")} if "robot" in fields else {}
    if robot in starts:  # where this robot starts (a mobile robot drives to the table from there)
        try:
            kb.world.set_robot_base(_pose(doc, starts[robot], "robot", f"layout: robot for {robot}"))
        except ValueError as e:
            raise doc.error(f"layout: robot {robot}: {e}", starts[robot]) from None
    drawn = draw(name, table, seed, path=doc.path, line=_line(fields["draw"]))
    for d in drawn:
        try:
            check_instance_name(kb, d.name, d.cls)
            kb.world.add_instance(d.name, d.cls, pose=d.pose)
            if d.on is not None:
                kb.world.assert_fact("on", d.name, d.on)
        except (WorldError, OntologyError) as e:
            raise doc.error(f"layout {name}: {e}", fields["draw"]) from None
        lines[d.name] = _line(fields["draw"])
        if d.on is not None:
            lines[("on", d.name, d.on)] = _line(fields["draw"])
    return [d.name for d in drawn]


def _below(kb: KnowledgeBase, name: str) -> list[str]:
    """What ``name`` stands on, transitively (its ``on`` facts), nearest first; stops at a repeat."""
    on = {f[1]: f[2] for f in kb.world.facts("on") if len(f) == 3}
    chain: list[str] = []
    current = on.get(name)
    while current is not None and current not in chain:
        chain.append(current)
        current = on.get(current)
    return chain


def _add_fact(kb: KnowledgeBase, doc: _Doc, node: yaml.Node, lines: dict[Any, int]) -> None:
    text = doc.text(node, "a fact", "'(on a b)'")
    try:
        fact = parse_fact(text)
        if fact[0] == "on" and len(fact) == 3:
            obj, support = fact[1:]
            if obj == support:
                raise ValueError(f"{text}: {obj!r} cannot stand on itself")
            below = _below(kb, support)
            if obj in below:
                cycle = [obj, support, *below[: below.index(obj) + 1]]
                raise ValueError(f"{text} would make a support cycle: {' on '.join(cycle)}")
        kb.world.assert_fact(fact[0], *fact[1:])
    except (ValueError, WorldError, OntologyError) as e:
        raise doc.error(str(e), node) from None
    lines.setdefault(fact, _line(node))


def _add_object(kb: KnowledgeBase, doc: _Doc, name: str, key: yaml.Node, node: yaml.Node,
                lines: dict[Any, int]) -> None:
    world = kb.world
    if not isinstance(node, yaml.MappingNode):
        raise doc.error(f"object {name!r} must be a mapping with at least 'class'", key)
    pairs = doc.mapping(node, f"object {name!r}")
    fields = {k.value: v for k, v in pairs}
    for k, _ in pairs:
        if k.value not in OBJECT_KEYS:
            raise doc.error(f"object {name!r}: unknown key {k.value!r}{closest(k.value, OBJECT_KEYS)}", k)
    if "class" not in fields:
        raise doc.error(f"object {name!r} has no 'class'", key)

    def err(field_: str, msg: str) -> SceneError:
        return doc.error(f"object {name!r}: {msg}", fields[field_])

    cls = doc.text(fields["class"], f"object {name!r}: 'class'", "small_bottle")
    if cls not in kb.classes:
        raise err("class", f"unknown class {cls!r}{closest(cls, kb.classes)}")
    if kb.classes[cls].abstract:
        concrete = [c for c in kb.subclasses(cls) if not kb.classes[c].abstract]
        hint = f"; physical classes below it: {', '.join(concrete)}" if concrete else ""
        raise err("class", f"{cls} is an abstract class and cannot be instantiated{hint}")
    try:
        check_instance_name(kb, name, cls)
    except WorldError as e:
        raise doc.error(str(e), key) from None

    support = doc.text(fields["on"], f"object {name!r}: 'on'", "table") if "on" in fields else None
    if support == name:
        raise err("on", f"{name!r} cannot stand on itself")
    if support is not None and not world.has(support):
        raise err("on", f"support {support!r} is not (yet) in the scene; list it before {name!r}")
    if "pose" in fields and "at" in fields:
        raise err("at", "give either 'pose' (x y z [roll pitch yaw] in the world) or 'at' (x y [yaw] on the "
                        "support), not both")
    pose = None
    try:
        if "pose" in fields:
            pose = _pose(doc, fields["pose"], "pose", f"object {name!r}: 'pose'")
        elif "at" in fields:
            pose = _at(kb, doc, name, support, fields["at"])
    except ValueError as e:
        raise err("pose" if "pose" in fields else "at", str(e)) from None
    prob = 1.0
    if "probability" in fields:
        try:
            prob = limits.probability(doc.scalar(fields["probability"], f"object {name!r}: 'probability'", "0.8"))
        except ValueError as e:
            raise err("probability", str(e)) from None
    joints = _joints(kb, doc, name, cls, fields["joints"]) if "joints" in fields else None
    try:
        world.add_instance(name, cls, pose=pose, probability=prob, joint_values=joints)
        if support is not None:
            world.assert_fact("on", name, support)
    except (WorldError, OntologyError) as e:
        raise doc.error(str(e), key) from None
    lines[name] = _line(key)
    if support is not None:
        lines[("on", name, support)] = _line(fields["on"])


def _at(kb: KnowledgeBase, doc: _Doc, name: str, support: str | None, node: yaml.Node) -> Pose:
    """``at: "x y [yaw]"``: a pose on the top of the support (x, y in the world, in range)."""
    if support is None:
        raise doc.error(f"object {name!r}: 'at' needs 'on' (the support whose top it is on)", node)
    if isinstance(node, yaml.MappingNode):
        parts = _numbers(doc, node, "at", f"object {name!r}: 'at'")
        at = "at"
        x, y = (limits.coordinate(parts.get(k, 0.0), f"at: {k}") for k in ("x", "y"))
        yaw = limits.angle(parts.get("yaw", 0.0), "at: yaw")
    else:
        at = doc.text(node, f"object {name!r}: 'at'", "{x: 0.6, y: -0.2}")
        words = at.replace(",", " ").split()
        if len(words) not in (2, 3):
            raise ValueError(f"at {at!r} must be 'x y [yaw_degrees]'")
        x, y = (limits.coordinate(v, f"at {at!r}: coordinate") for v in words[:2])
        yaw = limits.angle(words[2], f"at {at!r}: yaw") if len(words) == 3 else 0.0
        at = f"at {at!r}"
    top = support_top(kb, support)
    return limits.check_pose(Pose.from_xyz_rpy((x, y, top.p[2]), (0, 0, yaw)), at)


def _numbers(doc: _Doc, node: yaml.Node, key: str, what: str) -> dict[str, Any]:
    """The components of a typed pose mapping (``{x: 0.6, y: -0.2, yaw: 90}``): known names, numbers only."""
    names = [n for n, _ in SCENE_KEYS[key]]
    if isinstance(node, yaml.ScalarNode):
        value = doc.value(node)
        if isinstance(value, str) and old_forms_read():  # pragmata migrate reads the file as it was
            try:
                return {k: float(v) for k, v in scene_value(key, value).items()}
            except ValueError as e:
                raise doc.error(f"{key} {value!r}: {e}", node) from None
        if isinstance(value, str):  # the old text form: refused with the new form
            found = old_form(key, value, yaml=True)
            owner = what.rsplit(": ", 1)[0] + ": " if ": " in what else ""  # "object 'table': "
            raise OldSceneFormError(f"{owner}{refusal(found, yaml=True)}", term=key, old=value, new=found.new,
                                    path=doc.path, line=_line(node))
    if not isinstance(node, yaml.MappingNode):
        raise doc.error(f"{what} must be a mapping of numbers such as {{{', '.join(f'{n}: 0' for n in names)}}}, "
                        f"not {_KIND[type(node)]}", node)
    out: dict[str, Any] = {}
    for k, v in doc.mapping(node, what):
        if k.value not in names:
            raise doc.error(f"{what}: unknown component {k.value!r}{closest(k.value, names)}; it has "
                            f"{', '.join(names)}", k)
        value = doc.scalar(v, f"{what}: {k.value}", "0.6")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise doc.error(f"{what}: {k.value} {limits.shown(value)} is not a number", v)
        limits.number(value, f"{key}: {k.value}")
        out[k.value] = value
    return out


def _pose(doc: _Doc, node: yaml.Node, key: str, what: str) -> Pose:
    """A world pose: ``{x: .., y: .., z: .., roll: .., pitch: .., yaw: ..}`` (metres, degrees; absent: 0)."""
    parts = _numbers(doc, node, key, what)
    xyz = [limits.coordinate(parts.get(k, 0.0), f"{key}: {k}") for k in ("x", "y", "z")]
    rpy = [limits.angle(parts.get(k, 0.0), f"{key}: {k}") for k in ("roll", "pitch", "yaw")]
    return Pose.from_xyz_rpy(xyz, rpy)


def _joints(kb: KnowledgeBase, doc: _Doc, name: str, cls: str, node: yaml.Node) -> dict[str, float]:
    """``joints: {pump_joint: 0.01}``: joints the class has, values within their limits."""
    known = {j.name: j for j in kb.get_prop(cls, "joint", default=None) or []}
    out: dict[str, float] = {}
    for k, v in doc.mapping(node, f"object {name!r}: 'joints'"):
        joint = known.get(k.value)
        if joint is None:
            have = f"its joints: {', '.join(sorted(known))}" if known else f"{cls} has no joints"
            raise doc.error(f"object {name!r}: unknown joint {k.value!r}{closest(k.value, known)} ({have})", k)
        try:
            value = limits.number(doc.scalar(v, f"object {name!r}: joint {k.value}", "0.01"), f"joint {k.value}")
        except ValueError as e:
            raise doc.error(f"object {name!r}: {e}", v) from None
        if not joint.lower <= value <= joint.upper:
            raise doc.error(f"object {name!r}: joint {k.value} = {value:g} lies outside its limits "
                            f"{joint.lower:g}..{joint.upper:g}", v)
        out[k.value] = value
    return out


def _load_saved_world(kb: KnowledgeBase, path: Path, robot: str | None, contact_tolerance: float) -> Scene:
    try:  # a folder or a huge file: refused before parsing
        limits.check_file(path, limits.MAX_RDF_FILE_BYTES, "saved world")
    except ValueError as e:
        raise SceneError(str(e), path=path) from None
    snap = kb.world.snapshot()
    try:
        kb.world.load(path)
    except WorldError as e:  # the message names the file (and line); a located one says so as data too
        located = getattr(e, "located", None)
        raise (SceneError(located[2], path=located[0], line=located[1]) if located else SceneError(str(e))) from None
    try:
        check_world(kb)  # names, poses, probabilities and joint values, as for a YAML scene
    except WorldError as e:
        kb.world.restore(snap)
        name = getattr(e, "instance", None)
        raise SceneError(str(e), path=path, line=text_line(path, f"w:{name}") if name else None) from None
    try:  # a world that cannot be is refused whole, as a YAML scene is
        check_physical(kb, tolerance=contact_tolerance, path=path, lines=saved_world_lines(kb, path))
    except PragmataError:
        kb.world.restore(snap)
        raise
    saved = kb.world.robot()
    if robot is not None and robot != saved:
        raise SceneError(f"a saved world keeps its robot ({saved}); --robot {robot} cannot replace it", path=path)
    return Scene(path.stem, path, saved, None, "saved world", tuple(kb.world.instances()))
