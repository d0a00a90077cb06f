"""What a sweep runs: problems (a scene file with a label and settings) × robots × seeds × setting variants.

A sweep is given on the command line (``--scene``, ``--robot``, ``--seeds``,
``--set``) or as a small YAML file::

    problems:                       # or  scenes: [scenes/kitchen.yaml, ...]
      - {scene: scenes/packed.yaml, label: packed, set: {placement: packing}}
      - scenes/tower.yaml
    robots: [justin, pr2]           # omitted: each scene's own robot
    seeds: 0-19                     # or a list [0, 3, 7], or a count  20  (0 .. 19)
    settings: [{}, {motion_budget: 20000}]   # variants crossed with everything else
    run: {max_replans: 3, planner: pyperplan}
    experience: true                # every run learns from the runs before it (chains, below)
    experience_from: learned.nq     # and the first of each starts with what an earlier sweep learned

With ``experience``, the runs of one problem, robot and variant form a
*chain* ordered as the seeds are given (:meth:`Sweep.chains`): run k starts
from the scene with what run k-1 ended with in its failure and experience
graphs (docs/sweeps.md). Relative scene paths in a file are relative to the file. Every setting is
checked here (:meth:`grounding.simstate.Settings.from_dict` and the bodies'
names) before any task starts.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

import yaml

from kb.errors import PragmataError

__all__ = ["Problem", "RunSpec", "Sweep", "SweepError", "parse_seeds", "sweep_from_yaml"]


class SweepError(PragmataError):
    """A sweep that cannot start: bad seeds, settings or sweep file (``where`` says which)."""

    def __init__(self, message: str, *, where: str = "") -> None:
        super().__init__(f"{where}: {message}" if where else message)
        self.where = where


@dataclass(frozen=True)
class Problem:
    """A scene file run under a label with the settings its task script passes."""

    label: str
    scene: str
    settings: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep; everything its outcome depends on (with the installed code and ontology).

    :param learn: the run is part of a chain (the sweep's ``experience``): it returns what it learned
        (:attr:`.task.Outcome.learned`) for the next run of its chain.
    :param prior_runs: how many runs of its chain came before it (0 for the first, and without experience).
    :param start: a saved world (an earlier sweep's ``learned.nq``) whose failure facts and experience the run
        adds to the scene's world if it is the first of its chain (the later ones have them from the run before).
    :param hold: a test hook: before running, create ``HOLD.started`` (a line with the worker process's pid) and wait (bounded polls) until
        ``HOLD.release`` exists, so that a test can kill the worker while the run is in progress.
    """

    label: str
    scene: str
    robot: str | None
    seed: int
    settings: Mapping[str, Any]
    max_replans: int = 3
    planner: str = "pyperplan"
    learn: bool = False
    prior_runs: int = 0
    start: str | None = None
    hold: str | None = None

    @property
    def key(self) -> str:
        """A name unique within a sweep, usable as a file name and as the engine's task key."""
        variant = json.dumps(dict(sorted(self.settings.items())), sort_keys=True)
        digest = format(_crc(variant), "08x")
        return f"{self.label}-{self.robot or 'scene'}-{self.seed}-{digest}"

    @property
    def run_id(self) -> str:
        """The id that names what this run writes (failure and experience nodes): fixed by its key, so that
        a chain's learned graphs and the traces that name them repeat exactly, and distinct within a sweep."""
        import hashlib

        return hashlib.sha256(self.key.encode()).hexdigest()[:12]


def _crc(text: str) -> int:
    import zlib

    return zlib.crc32(text.encode())


@dataclass(frozen=True)
class Sweep:
    """Problems × robots × seeds × setting variants (:meth:`runs` in this order)."""

    problems: tuple[Problem, ...]
    robots: tuple[str | None, ...] = (None,)
    seeds: tuple[int, ...] = (0,)
    variants: tuple[Mapping[str, Any], ...] = ({},)
    max_replans: int = 3
    planner: str = "pyperplan"
    experience: bool = False
    experience_from: str | None = None

    def __post_init__(self) -> None:
        if not self.problems:
            raise SweepError("a sweep needs at least one scene")
        if not self.seeds or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in self.seeds):
            raise SweepError(f"seeds must be whole numbers >= 0, not {list(self.seeds)!r}")
        for p in self.problems:
            for v in self.variants:
                check_settings({**p.settings, **v}, where=p.scene)

    def runs(self) -> Iterator[RunSpec]:
        """Every run, robots outermost (as the TAMP table), then problems, variants and seeds."""
        for chain in self.chains():
            yield from chain

    def chains(self) -> list[tuple[RunSpec, ...]]:
        """The runs by problem, robot and variant, each group in seed order: with :attr:`experience`, a chain
        whose run k learns from run k-1 (one run each otherwise: nothing passes between runs)."""
        out: list[tuple[RunSpec, ...]] = []
        for robot in self.robots:
            for p in self.problems:
                for v in self.variants:
                    group = tuple(RunSpec(p.label, p.scene, robot, seed, {**p.settings, **v}, self.max_replans,
                                          self.planner, learn=self.experience, prior_runs=k if self.experience else 0,
                                          start=self.experience_from if k == 0 or not self.experience else None)
                                  for k, seed in enumerate(self.seeds))
                    out += [group] if self.experience else [(r,) for r in group]
        return out


def check_settings(settings: Mapping[str, Any], *, where: str = "") -> None:
    """Refuse unknown setting names and bad values, before any task starts."""
    from grounding.bodies.registry import setting_types
    from grounding.simstate import Settings

    known = setting_types()
    for name in settings:
        if name not in known:
            raise SweepError(f"unknown setting {name!r}; settings: {', '.join(sorted(known))}", where=where)
    try:
        Settings.from_dict(dict(settings))
    except PragmataError as e:
        raise SweepError(str(e), where=where) from None


def parse_seeds(text: str | int | Sequence[int], *, where: str = "--seeds") -> tuple[int, ...]:
    """``"0-4"`` → 0..4, ``"1,5,9"`` → those, ``20`` (a count) → 0..19, a list → itself."""
    if isinstance(text, bool):
        raise SweepError(f"not seeds: {text!r}", where=where)
    if isinstance(text, int):
        if text < 1:
            raise SweepError(f"a seed count must be >= 1, not {text}", where=where)
        return tuple(range(text))
    if not isinstance(text, str):
        seeds = tuple(text)
        if not seeds or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in seeds):
            raise SweepError(f"seeds must be whole numbers >= 0, not {list(seeds)!r}", where=where)
        return seeds
    out: list[int] = []
    try:
        for part in text.split(","):
            lo, sep, hi = part.strip().partition("-")
            first, last = int(lo), int(hi) if sep else int(lo)
            if first < 0 or last < first:
                raise ValueError
            out += range(first, last + 1)
    except ValueError:
        raise SweepError(f"{text!r} is not seeds (e.g. 0-4 or 1,5,9)", where=where) from None
    return tuple(out)


def sweep_from_yaml(path: Path) -> Sweep:
    """The sweep a YAML file describes (see the module docstring)."""
    where = str(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise SweepError(f"cannot read: {e.strerror or e}", where=where) from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        raise SweepError(f"not YAML: {getattr(e, 'problem', e)}",
                         where=f"{where}:{mark.line + 1}" if mark else where) from None
    if not isinstance(data, dict):
        raise SweepError("a sweep file is a mapping (problems/scenes, robots, seeds, settings, run)", where=where)
    unknown = set(data) - {"problems", "scenes", "robots", "seeds", "settings", "run", "experience",
                           "experience_from"}
    if unknown:
        raise SweepError(f"unknown keys {sorted(unknown)}; keys: problems, scenes, robots, seeds, settings, run, "
                         "experience, experience_from", where=where)
    experience = data.get("experience", False)
    if not isinstance(experience, bool):
        raise SweepError(f"experience is true or false, not {experience!r}", where=where)
    start = data.get("experience_from")
    if start is not None and not isinstance(start, str):
        raise SweepError(f"experience_from is a file (a saved world), not {start!r}", where=where)
    start = start if start is None or Path(start).is_absolute() else str((path.parent / start).absolute())
    problems = [_problem(item, path.parent, where) for item in (data.get("problems") or []) + (data.get("scenes") or [])]
    robots = tuple(data.get("robots") or (None,))
    variants = data.get("settings") or [{}]
    if isinstance(variants, dict):
        variants = [variants]
    if not all(isinstance(v, dict) for v in variants):
        raise SweepError("settings is a mapping or a list of mappings", where=where)
    run = data.get("run") or {}
    if not isinstance(run, dict) or set(run) - {"max_replans", "planner"}:
        raise SweepError("run takes max_replans and planner", where=where)
    seeds = parse_seeds(data.get("seeds", 1), where=f"{where}: seeds")
    try:
        return Sweep(tuple(problems), robots, seeds, tuple(variants), **run, experience=experience,
                     experience_from=start)
    except SweepError as e:
        raise SweepError(str(e), where=where) from None


def _problem(item: Any, base: Path, where: str) -> Problem:
    if isinstance(item, str):
        item = {"scene": item}
    if not isinstance(item, dict) or "scene" not in item or set(item) - {"scene", "label", "set"}:
        raise SweepError(f"a problem is a scene path or {{scene, label, set}}, not {item!r}", where=where)
    scene = Path(item["scene"])
    scene = scene if scene.is_absolute() else (base / scene).absolute()  # workers may run elsewhere
    return Problem(str(item.get("label") or scene.stem), str(scene), dict(item.get("set") or {}))
