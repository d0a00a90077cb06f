"""Planner backends behind one interface, in a name-keyed registry.

``PLANNERS`` maps a name to a :class:`Planner`; :func:`get_planner` looks one
up. Installed packages add planners through the entry-point group
``pragmata.planners`` (:mod:`kb.plugins`). ``solve(domain, problem)`` returns a :class:`PlanResult`: finding no plan
is a result (``unsolvable``), and so is a planner that fails (``error``, with
the planner's own words in ``reason``). A problem that does not fit its domain
is bad input and raises :class:`kb.errors.DomainError` before any planner runs.

- ``pyperplan``: in-process; the text from :mod:`reasoner.pddl.text` is parsed
  by pyperplan's parser from strings, grounded, and searched with greedy
  best-first search and h^FF. Negative preconditions and goals are compiled
  away first (:mod:`reasoner.pddl.negation`).
- ``fd``: Fast Downward, the binary bundled with ``up-fast-downward``, run as
  ``fast-downward.py --alias lama-first`` in a temporary directory (it writes
  ``output.sas`` into its working directory).
"""

from __future__ import annotations

import importlib.util
import logging
import subprocess
import sys
import tempfile
import time
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from kb.errors import DomainError, PlanningError
from kb.extras import install_hint
from kb.plugins import EntryPointRegistry

from .checks import check_problem
from .model import Domain, Problem
from .negation import compile_negations, complements_to_delete, conflicted_actions
from .text import format_domain, format_problem
from .validate import Step

log = logging.getLogger(__name__)


class PlanStatus(str, Enum):
    """How a planner call ended."""

    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    ERROR = "error"


@dataclass(frozen=True)
class PlanResult:
    """The outcome of one planner call.

    :param status: solved, unsolvable or error
    :param steps: the plan, as ``(action_name, args)`` (empty unless solved)
    :param time_s: wall-clock seconds of the call
    :param reason: why it is unsolvable or failed (planner output), or a note
    :param planner: the planner's registry name
    """

    status: PlanStatus
    steps: tuple[Step, ...] = ()
    time_s: float = 0.0
    reason: str = ""
    planner: str = ""

    @property
    def solved(self) -> bool:
        """Whether a plan was found."""
        return self.status is PlanStatus.SOLVED


@runtime_checkable
class Planner(Protocol):
    """A symbolic planner."""

    @property
    def name(self) -> str:
        """The registry name."""
        ...

    def solve(self, domain: Domain, problem: Problem) -> PlanResult:
        """Find a plan for ``problem`` in ``domain``."""
        ...


def _check_input(domain: Domain, problem: Problem) -> None:
    issues = check_problem(domain, problem)
    if issues:
        raise DomainError(f"problem {problem.name!r} does not fit domain {domain.name!r}: " + "; ".join(issues))


def _parse_fact(text: str) -> Step:
    words = text.strip().strip("()").split()
    return words[0], tuple(words[1:])


# --------------------------------------------------------------------------- pyperplan

@dataclass(frozen=True)
class PyperplanPlanner:
    """pyperplan in-process: greedy best-first search with h^FF."""

    name: str = "pyperplan"

    def solve(self, domain: Domain, problem: Problem) -> PlanResult:
        """Compile negations away, parse with pyperplan from strings, ground, search."""
        _check_input(domain, problem)
        start = time.perf_counter()
        try:
            steps = self._search(domain, problem)
        except Exception as exc:  # pyperplan raises ValueError, ParseError, AssertionError, ...
            log.debug("pyperplan failed", exc_info=True)
            return PlanResult(PlanStatus.ERROR, (), time.perf_counter() - start,
                              f"pyperplan failed: {type(exc).__name__}: {exc}", self.name)
        elapsed = time.perf_counter() - start
        if steps is None:
            return PlanResult(PlanStatus.UNSOLVABLE, (), elapsed, "pyperplan: search space exhausted, no plan", self.name)
        return PlanResult(PlanStatus.SOLVED, steps, elapsed, "", self.name)

    def _search(self, domain: Domain, problem: Problem) -> tuple[Step, ...] | None:
        from pyperplan.grounding import ground
        from pyperplan.heuristics.relaxation import hFFHeuristic
        from pyperplan.pddl.parser import Parser
        from pyperplan.search import greedy_best_first_search

        compiled = compile_negations(domain, problem)
        parser = Parser(None)
        parser.domInput = format_domain(compiled.domain)
        parser.probInput = format_problem(compiled.problem)
        pdomain = parser.parse_domain(read_from_file=False)
        pproblem = parser.parse_problem(pdomain, read_from_file=False)
        task = ground(pproblem)
        if compiled.complements:
            _repair(task, domain, compiled.complements)
        _canonicalize(task)
        plan = greedy_best_first_search(task, hFFHeuristic(task))
        if plan is None:
            return None
        return tuple(_parse_fact(op.name) for op in plan)


class _Fact(str):
    """A fact name whose hash does not change between processes.

    pyperplan keeps facts in (frozen)sets of strings, and Python salts string
    hashes per process (``PYTHONHASHSEED``), so set iteration order — and with
    it the successor order and h^FF's tie-breaking — would differ from run to
    run. With a stable hash the same task gives the same plan in every process.
    """

    __slots__ = ()

    def __hash__(self) -> int:
        return zlib.crc32(self.encode())


def _canonicalize(task: Any) -> None:
    """Make a grounded pyperplan task iterate the same way in every process (see :class:`_Fact`)."""
    memo: dict[str, _Fact] = {}

    def conv(facts: Any) -> frozenset[_Fact]:
        return frozenset(memo.setdefault(f, _Fact(f)) for f in sorted(facts))

    task.facts = conv(task.facts)
    task.initial_state = conv(task.initial_state)
    task.goals = conv(task.goals)
    for op in task.operators:
        op.preconditions = conv(op.preconditions)
        op.add_effects = conv(op.add_effects)
        op.del_effects = conv(op.del_effects)
    task.operators = sorted(task.operators, key=lambda op: op.name)


def _repair(task: Any, domain: Domain, complements: Mapping[str, str]) -> None:
    """Fix grounded operators that add and delete the same complemented fact.

    ``domain`` is the original domain (see :func:`complements_to_delete`).
    """
    actions = conflicted_actions(domain, complements)
    if not actions:
        return
    for op in task.operators:
        step = _parse_fact(op.name)
        if step[0] not in actions:
            continue
        facts = frozenset(str(a) for a in complements_to_delete(domain, step, complements))
        if facts:
            op.add_effects = op.add_effects - facts
            op.del_effects = op.del_effects | facts


# --------------------------------------------------------------------------- Fast Downward

UNSOLVABLE_CODES = frozenset({10, 11, 12, 13})
PLAN_CODES = frozenset({0, 1, 2, 3})


def fast_downward_script() -> Path | None:
    """Path of ``fast-downward.py`` bundled with ``up-fast-downward``, or ``None``.

    Located with :func:`importlib.util.find_spec` (importing ``up_fast_downward``
    needs ``unified-planning``).
    """
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or spec.origin is None:
        return None
    script = Path(spec.origin).parent / "downward" / "fast-downward.py"
    return script if script.is_file() else None


def _tail(text: str, lines: int = 12) -> str:
    return "\n".join(text.strip().splitlines()[-lines:])


@dataclass(frozen=True)
class FastDownwardPlanner:
    """Fast Downward (``--alias lama-first``) as a subprocess in a temporary directory.

    :param alias: the Fast Downward alias
    :param timeout_s: wall-clock limit for the subprocess, ``None`` for none
    """

    name: str = "fd"
    alias: str = "lama-first"
    timeout_s: float | None = None
    extra_args: tuple[str, ...] = field(default=())

    def solve(self, domain: Domain, problem: Problem) -> PlanResult:
        """Write the PDDL, run Fast Downward, map its exit code and read the plan."""
        _check_input(domain, problem)
        start = time.perf_counter()
        script = fast_downward_script()
        if script is None:
            return PlanResult(PlanStatus.ERROR, (), 0.0, "fd: Fast Downward (up-fast-downward) is not installed"
                              f"{install_hint('up_fast_downward')}", self.name)
        with tempfile.TemporaryDirectory(prefix="pragmata-fd-") as tmp:
            work = Path(tmp)
            (work / "domain.pddl").write_text(format_domain(domain))
            (work / "problem.pddl").write_text(format_problem(problem))
            cmd = [sys.executable, str(script), "--plan-file", "plan.txt", *self.extra_args,
                   "--alias", self.alias, "domain.pddl", "problem.pddl"]
            try:
                proc = subprocess.run(cmd, cwd=work, capture_output=True, text=True, timeout=self.timeout_s)
            except subprocess.TimeoutExpired:
                return PlanResult(PlanStatus.ERROR, (), time.perf_counter() - start,
                                  f"fd: no answer within {self.timeout_s} s", self.name)
            plan_file = work / "plan.txt"
            steps = _read_plan(plan_file) if plan_file.is_file() else None
        elapsed = time.perf_counter() - start
        code = proc.returncode
        output = _tail(proc.stdout + "\n" + proc.stderr)
        if code in PLAN_CODES and steps is not None:
            note = "" if code == 0 else f"fd: plan found, exit code {code} (out of time or memory later)"
            return PlanResult(PlanStatus.SOLVED, steps, elapsed, note, self.name)
        if code in UNSOLVABLE_CODES:
            return PlanResult(PlanStatus.UNSOLVABLE, (), elapsed, f"fd: exit code {code}: unsolvable", self.name)
        kind = "input error" if 30 <= code < 40 else "out of time or memory" if 20 <= code < 30 else "failed"
        return PlanResult(PlanStatus.ERROR, (), elapsed, f"fd: exit code {code} ({kind}):\n{output}", self.name)


def _read_plan(path: Path) -> tuple[Step, ...]:
    steps = []
    for line in path.read_text().splitlines():
        line = line.strip()
        if line and not line.startswith(";"):
            steps.append(_parse_fact(line))
    return tuple(steps)


# --------------------------------------------------------------------------- registry

def _adapt(name: str, loaded: object) -> Planner:
    """An entry point names a planner class (instantiated without arguments) or a planner object."""
    planner = loaded() if isinstance(loaded, type) else loaded
    if not isinstance(planner, Planner):
        raise TypeError(f"{loaded!r} has no name and solve(domain, problem): not a planner")
    if planner.name != name:
        raise ValueError(f"the planner calls itself {planner.name!r}, not {name!r}")
    return planner


#: the planners: built-in ones and those of the entry-point group ``pragmata.planners`` (:mod:`kb.plugins`)
PLANNERS: EntryPointRegistry[Planner] = EntryPointRegistry("pragmata.planners", _adapt)
PLANNERS.add("pyperplan", PyperplanPlanner())
PLANNERS.add("fd", FastDownwardPlanner())


def get_planner(name: str) -> Planner:
    """The registered planner called ``name``.

    :raises PlanningError: for an unknown name, listing the valid ones
    """
    found = PLANNERS.get(name)
    if found is None:
        raise PlanningError(f"unknown planner {name!r}; valid planners: {', '.join(sorted(PLANNERS))}")
    return found


def solve(domain: Domain, problem: Problem, *, planner: str = "fd") -> PlanResult:
    """Solve with the planner registered as ``planner``."""
    return get_planner(planner).solve(domain, problem)

