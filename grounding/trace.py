"""The record of a run: every attempt of every plan, as data, versioned JSON and a tree like the paper's Fig. 5.

The JSON (:meth:`Trace.to_json`) follows the published JSON Schema
``docs/schema/trace-v2.schema.json`` (:data:`SCHEMA_PATH`; ``"format":
"pragmata-trace", "version": 2``); :func:`validate` checks a document against
the schema of its version (version 1, without timed trajectories and measured
states, is still read) with the ``jsonschema`` library. In short::

    {"format": "pragmata-trace", "version": 2,
     "scene", "goal", "seed", "robot", "planner", "success", "backtracks", "replans", "message",
     "times": {"planning", "ik", "collision", "motion", "execution", "total"},
     "counts": {"ik", "collision", "motion", "motion_checks"},
     "plans": [{"replan": 0, "steps": ["_object.pick small_bottle right_arm table", ...],
                "result": "success" | "failed",
                "failure": null | {"fact", "object", "manipulator", "step", "template", "reason", "tried",
                                   "kind", "pair", "obstacles", "cause": null | <reason>},
                "attempts": [{"id": "pick_1", "step": 0, "template": "_object.pick",
                              "alternative": "grasp ring_180", "params": {...}, "outcome": "ok" | "failed",
                              "reason": null | {"kind": "collision", "pair": [...], ..., "text": "..."},
                              "op": "...", "parent": null | "<attempt id>"}]}],
     "final_facts": [...], "learned": [...], "execution": {...}, "settings": {...},
     "motion": null | {"robot", "arms", "start", "segments": [...], "final"},
     "scene_file": {"path", "sha256", "bytes", "text"}}            (optional)

Two fields are optional within version 2 (traces without them are read as
before): ``scene_file``, the scene the run was given (its text, so that a
report draws the run alone; :mod:`grounding.trace_scene`), and an attempt's
``motion``, what a failed attempt planned before its failed operation
(:func:`grounding.keyframes.attempt_motion`).

A reason is a :class:`~grounding.reasons.Reason` (kind and fields; ``text`` is
rendered from them). A plan's ``failure`` is :meth:`grounding.engine.Failure.to_json`:
the failure fact written, its sentence, the coarse ``kind`` (a
:attr:`Reason.family <grounding.reasons.Reason.family>`, or ``no_alternative``), the
commonest colliding ``pair``, the ``obstacles`` hit, and the last failure as a
reason (``cause``). ``motion`` holds what was executed: per arm the joint
names and the rows of every path, finger openings, grasps (the object's pose
in the tool frame), releases and removals, and object poses after every
segment; each path's commanded ``trajectory`` (times, positions, velocities)
and, when executed in physics, its ``measured`` joint states and tracking error — enough for :func:`grounding.replay.replay` to rebuild the motion
without planning.

``counts.motion_checks`` is the work of the RRT-Connect motion plans: the
collision checks they made (bounded per plan by ``Settings.motion_budget``);
unlike ``times`` it does not depend on the machine.

Attempt ids number per action name across a run (``pick_1``, ``pick_2``, ...,
``place_8``); ``parent`` is the attempt of the previous step whose result the
attempt continued from. On a mobile robot an alternative is tried where the
robot stands and then from base poses, each an attempt of its own whose
``params`` add ``base`` (x, y in metres, yaw in degrees), ``stance`` (its
rank) and ``of`` (the id of the alternative's first attempt); the last
attempt of an alternative that failed at every stance lists them in
``stances`` (``tried``, ``status``, ``poses``, and the alternative's
``failure``, the reason its failure facts are derived from;
:mod:`grounding.base.stand`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from kb.errors import GroundingError
from kb.resources import package_path

from .reasons import Reason

__all__ = ["FORMAT", "MAX_TRACE_BYTES", "MAX_TRACE_DEPTH", "SCHEMA_PATH", "VERSION", "VERSIONS", "Attempt", "PlanTrace",
           "Trace", "attempt_count", "jsonable", "load_json", "plan_label", "read_trace", "schema", "stood", "validate"]

FORMAT = "pragmata-trace"
VERSION = 2
#: every version still read (version 1: paths without times or measured states)
VERSIONS = (1, 2)
#: the published JSON Schema of the trace (also installed as package data beside this module)
SCHEMA_PATH = package_path("grounding", "schema", f"trace-v{VERSION}.schema.json")  # package data


def schema(version: int = VERSION) -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of trace ``version`` as a dict."""
    path = SCHEMA_PATH.with_name(f"trace-v{version}.schema.json")
    return dict(json.loads(path.read_text(encoding="utf-8")))


def validate(data: Mapping[str, Any], *, source: str = "trace") -> None:
    """Check ``data`` against the :func:`schema` of its ``version`` (one of :data:`VERSIONS`; the newest otherwise).

    :param source: what to call the document in the error (a file name).
    :raises GroundingError: naming the first violation and where in the document it is.
    """
    import jsonschema

    given = data.get("version") if isinstance(data, Mapping) else None
    version = given if isinstance(given, int) and not isinstance(given, bool) and given in VERSIONS else VERSION
    validator = jsonschema.Draft202012Validator(schema(version))
    errors = sorted(validator.iter_errors(data), key=lambda e: list(map(str, e.absolute_path)))
    if errors:
        e = errors[0]
        at = "/".join(str(p) for p in e.absolute_path) or "(top level)"
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise GroundingError(f"{source}: not a valid pragmata trace v{version} at {at}: {_short(e)}{more}")


#: characters of an offending value a schema error quotes (a tampered trace may hold megabytes there)
EXCERPT = 80


def _short(e: Any) -> str:
    """The schema error's message, or (when it would quote a long value) the rule and an excerpt."""
    if len(e.message) <= 2 * EXCERPT:
        return str(e.message)
    text = json.dumps(e.instance) if not isinstance(e.instance, str) else repr(e.instance)
    excerpt = text if len(text) <= EXCERPT else text[:EXCERPT - 3] + "..."
    rule = json.dumps(e.validator_value) if not isinstance(e.validator_value, (dict, list)) else \
        f"<the schema's {type(e.validator_value).__name__}>"
    rule = rule if len(rule) <= EXCERPT else rule[:EXCERPT - 3] + "..."
    return f"the value {excerpt} ({len(text):,} characters) fails the schema's {e.validator!r} rule ({rule})"


def jsonable(value: Any) -> Any:
    """``value`` with tuples as lists and numpy scalars as Python numbers (for JSON)."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if hasattr(value, "item") and callable(value.item):
        return value.item()
    return value


@dataclass(frozen=True)
class Attempt:
    """One alternative of one step, simulated: what was tried and how it went."""

    id: str
    step: int
    template: str
    alternative: str
    params: Mapping[str, Any]
    outcome: str  # "ok" | "failed"
    why: Reason | None = None  # why it failed, as data (:attr:`reason` is its sentence)
    op: str = ""
    parent: str | None = None
    #: a failed attempt's planned motion before its failed operation, in the form of the trace's ``motion``
    #: (:func:`grounding.keyframes.attempt_motion`); ``None`` if it planned none
    motion: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        if self.outcome not in ("ok", "failed"):
            raise ValueError(f"attempt outcome {self.outcome!r} must be 'ok' or 'failed'")
        if (self.outcome == "failed") != (self.why is not None):
            raise ValueError(f"attempt {self.id}: a failed attempt has a reason, a successful one none")

    @property
    def reason(self) -> str:
        """Why it failed, as a sentence rendered from :attr:`why` (``""`` if it did not)."""
        return self.why.text() if self.why is not None else ""

    @property
    def ok(self) -> bool:
        return self.outcome == "ok"

    def to_json(self) -> dict[str, Any]:
        return {"id": self.id, "step": self.step, "template": self.template, "alternative": self.alternative,
                "params": jsonable(self.params), "outcome": self.outcome,
                "reason": self.why.to_json() if self.why is not None else None, "op": self.op,
                "parent": self.parent, **({"motion": jsonable(self.motion)} if self.motion is not None else {})}


@dataclass(frozen=True)
class PlanTrace:
    """The grounding of one symbolic plan (``replan`` 0 is the first plan)."""

    replan: int
    steps: tuple[str, ...]
    result: str  # "success" | "failed"
    attempts: tuple[Attempt, ...]
    failure: Mapping[str, Any] | None = None
    backtracks: int = 0

    def to_json(self) -> dict[str, Any]:
        return {"replan": self.replan, "steps": list(self.steps), "result": self.result,
                "failure": jsonable(self.failure) if self.failure is not None else None,
                "backtracks": self.backtracks, "attempts": [a.to_json() for a in self.attempts]}

    def per_step(self) -> list[tuple[str, int, int]]:
        """Per step: its text, attempts tried, attempts that succeeded."""
        out = []
        for i, text in enumerate(self.steps):
            mine = [a for a in self.attempts if a.step == i]
            out.append((text, len(mine), sum(a.ok for a in mine)))
        return out

    def tree(self, *, final: Sequence[str] = ()) -> str:
        """The attempts as a tree: each attempt under the attempt of the previous step it continued.

        ``final`` names the attempts that were executed (marked ``*``).
        """
        children: dict[str | None, list[Attempt]] = {}
        for a in self.attempts:
            children.setdefault(a.parent, []).append(a)
        lines: list[str] = []
        chosen = set(final)

        def label(a: Attempt) -> str:
            mark = " *" if a.id in chosen else ""
            why = "ok" if a.ok else f"failed: {a.op.split('(')[0] + ': ' if a.op else ''}{a.reason}"
            return f"{a.id} [{a.alternative}{stood(a.params)}] {why}{mark}"

        def walk(parent: str | None, prefix: str) -> None:
            kids = children.get(parent, [])
            for k, a in enumerate(kids):
                last = k == len(kids) - 1
                branch = "" if parent is None else ("└─ " if last else "├─ ")
                lines.append(prefix + branch + label(a))
                walk(a.id, prefix + ("" if parent is None else ("   " if last else "│  ")))

        walk(None, "")
        return "\n".join(lines)


def stood(params: Mapping[str, Any]) -> str:
    """Where a mobile base stood for an attempt at a base pose of its own, from its ``params``, as the tree and the
    3D view show it after the alternative (``""`` where the robot stood)."""
    base = params.get("base")
    if not isinstance(base, (list, tuple)) or len(base) != 3:
        return ""
    return f", base pose {params.get('stance', '?')} at ({base[0]:.2f}, {base[1]:.2f}, {base[2]:.0f} deg)"


def plan_label(replan: int) -> str:
    """How every view names a plan: numbered from 1, the replan it came from in brackets."""
    return f"plan {replan + 1}" + (f" (replan {replan})" if replan else "")


def attempt_count(plans: Iterable[Any]) -> int:
    """The attempts of every plan of a run: what the summary, the trace, the report and the tree count."""
    return sum(len(p.attempts) for p in plans)


@dataclass(frozen=True)
class Trace:
    """A whole run: every plan tried, the outcome, times and counts, what was learned."""

    scene: str
    goal: str
    seed: int
    robot: str
    planner: str
    success: bool
    backtracks: int
    replans: int
    message: str
    times: Mapping[str, float]
    counts: Mapping[str, int]
    plans: tuple[PlanTrace, ...]
    final_facts: tuple[str, ...] = ()
    learned: tuple[Mapping[str, Any], ...] = ()
    execution: Mapping[str, Any] = field(default_factory=dict)
    settings: Mapping[str, Any] = field(default_factory=dict)
    #: the executed motion (see :func:`grounding.keyframes.motion_record`); ``None`` unless a plan was grounded
    motion: Mapping[str, Any] | None = None
    #: the scene file the run was given (:func:`grounding.trace_scene.scene_record`); ``None`` if not known
    scene_file: Mapping[str, Any] | None = None

    TIME_KEYS = ("planning", "ik", "collision", "motion", "execution", "total")
    COUNT_KEYS = ("ik", "collision", "motion", "motion_checks")

    @property
    def attempts(self) -> tuple[Attempt, ...]:
        """Every attempt of every plan, in order (:func:`attempt_count` of the plans)."""
        return tuple(a for p in self.plans for a in p.attempts)

    def final_attempts(self) -> tuple[str, ...]:
        """Ids of the attempts of the successful plan that were executed (one per step)."""
        if not self.success or not self.plans:
            return ()
        return tuple(str(x["attempt"]) for x in self.learned if "attempt" in x)

    def to_json(self) -> dict[str, Any]:
        """The trace as JSON-ready data (see the module docstring for the schema)."""
        return {
            "format": FORMAT, "version": VERSION,
            "scene": self.scene, "goal": self.goal, "seed": self.seed, "robot": self.robot,
            "planner": self.planner, "success": self.success, "backtracks": self.backtracks,
            "replans": self.replans, "message": self.message,
            "times": {k: round(float(self.times.get(k, 0.0)), 6) for k in self.TIME_KEYS},
            "counts": {k: int(self.counts.get(k, 0)) for k in self.COUNT_KEYS},
            "plans": [p.to_json() for p in self.plans],
            "final_facts": list(self.final_facts), "learned": jsonable(list(self.learned)),
            "execution": jsonable(self.execution), "settings": jsonable(self.settings),
            "motion": jsonable(self.motion) if self.motion is not None else None,
            **({"scene_file": dict(self.scene_file)} if self.scene_file is not None else {}),
        }

    def dumps(self) -> str:
        """JSON text (indented, keys in schema order)."""
        return json.dumps(self.to_json(), indent=2)

    def tree(self) -> str:
        """Every plan's attempt tree, headed by its steps (the executed attempts marked ``*``)."""
        out = []
        final = self.final_attempts()
        for p in self.plans:
            head = f"{plan_label(p.replan)}: {p.result}"
            out.append(head)
            out += [f"  {i + 1}. {s}" for i, s in enumerate(p.steps)]
            body = p.tree(final=final)
            if body:
                out.append("\n".join("  " + line for line in body.splitlines()))
            if p.failure:
                f = p.failure
                out.append(f"  -> {f.get('fact', '')}: {f.get('reason', '')}")
        return "\n".join(out)


#: bytes of a trace file pragmata reads (a long run with motion is a few MB)
MAX_TRACE_BYTES = 64 << 20
#: how deeply a trace's JSON may nest (a written trace nests about 10 levels)
MAX_TRACE_DEPTH = 64


def _no_constant(name: str) -> Any:
    raise _NotFinite(name)


class _NotFinite(ValueError):
    """``NaN`` or ``Infinity`` in a JSON text (Python's reader accepts them; JSON does not)."""


def _depth(data: Any) -> int:
    """How deeply ``data`` nests (iteratively: a tampered file cannot exhaust the stack)."""
    deepest, todo = 0, [(data, 1)]
    while todo:
        value, d = todo.pop()
        if isinstance(value, (dict, list)):
            deepest = max(deepest, d)
            if d > MAX_TRACE_DEPTH:
                return d
            todo.extend((v, d + 1) for v in (value.values() if isinstance(value, dict) else value))
    return deepest


def load_json(path: str | Path, what: str = "trace") -> Any:
    """The JSON document in ``path``, read safely: its size, UTF-8, finite numbers and nesting checked.

    :raises GroundingError: naming the file (and line and column for JSON syntax errors).
    """
    from kb import limits

    src = Path(path)
    try:
        limits.check_file(src, MAX_TRACE_BYTES, f"{what} file")
        raw = src.read_bytes()
    except ValueError as e:
        raise GroundingError(f"{src}: {e}") from None
    except OSError as e:
        raise GroundingError(f"cannot read the {what} {src}: {e.strerror or e}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise GroundingError(f"{src}: not UTF-8 text (byte {e.start}); a {what} is JSON text") from None
    try:
        data = json.loads(text, parse_constant=_no_constant)
    except json.JSONDecodeError as e:
        raise GroundingError(f"{src}:{e.lineno}:{e.colno}: not JSON: {e.msg}") from None
    except _NotFinite as e:
        raise GroundingError(f"{src}: the {what} holds {e}, which is not a JSON number (every number of a "
                             f"{what} is finite)") from None
    except RecursionError:
        raise GroundingError(f"{src}: the {what}'s JSON nests too deeply (more than {MAX_TRACE_DEPTH} levels)") from None
    if _depth(data) > MAX_TRACE_DEPTH:
        raise GroundingError(f"{src}: the {what}'s JSON nests too deeply (more than {MAX_TRACE_DEPTH} levels)")
    return data


def read_trace(path: str | Path, *, check: bool = True) -> dict[str, Any]:
    """A trace file, read safely (:func:`load_json`) and (with ``check``) validated against the trace schema.

    :raises GroundingError: naming the file (and line and column for JSON syntax errors).
    """
    src = Path(path)
    data = load_json(src)
    if not isinstance(data, dict):
        raise GroundingError(f"{src}: a trace is a JSON object, not {type(data).__name__}")
    if check:
        validate(data, source=str(src))
    return data
