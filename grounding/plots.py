"""Plots of a run: the attempt tree of geometric backtracking (the paper's Fig. 5), to PNG.

:func:`plot_attempt_tree` reads a run trace (a dict, or a JSON file holding one)::

    {"scene": "pick_and_place", "goal": "(on small_bottle tray)", "seed": 0, "robot": "justin",
     "success": true, "backtracks": 7, "replans": 0,
     "plans": [{"replan": 0,
                "steps": ["_object.pick small_bottle right_arm table", "_object.place small_bottle tray right_arm"],
                "result": "success",
                "attempts": [{"id": "pick_1", "step": 0, "template": "_object.pick",
                              "alternative": "grasp ring_180", "params": {}, "outcome": "ok",
                              "reason": null, "op": "", "parent": null}, ...]}]}

(a failed attempt's ``reason`` is the structured reason of trace v1 — its ``text`` is drawn — or, in
older traces, a sentence).

and draws one panel per plan (per replan), one column per plan step, one box
per attempt (its id, its alternative, and for a failure the reason), coloured
by outcome, with an edge from each attempt to the attempts that followed it
(their ``parent``). In a successful plan the attempts that were executed (the
last step's successful attempt and its ancestors) get a bold border and bold
edges, like the paper's ``pick_4`` → ``place_8``.

Layout: a tidy tree per panel: each attempt without followers takes the next
row; an attempt with followers sits level with the middle of them.
"""

from __future__ import annotations

import json
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

from kb.errors import GroundingError

from .trace import plan_label

__all__ = ["Attempt", "PlanTrace", "parse_trace", "plot_attempt_tree"]

OUTCOMES = ("ok", "failed")
OK_FACE, OK_EDGE = "#bfe6b5", "#2f7d32"
FAIL_FACE, FAIL_EDGE = "#f6c1ba", "#b3261e"
BOX_W, BOX_H = 1.9, 0.62  # in column / row units
COL_W, ROW_H = 2.55, 0.82
INCH_PER_COL, INCH_PER_ROW = 2.35, 0.62
HEAD_ROWS = 1.75  # rows above the first attempt: the panel title and the step headers


@dataclass(frozen=True)
class Attempt:
    """One attempt of a plan step: a grasp, a placement sample, ... and how it ended."""

    id: str
    step: int
    outcome: str
    alternative: str = ""
    reason: str = ""
    parent: str | None = None
    template: str = ""


@dataclass(frozen=True)
class PlanTrace:
    """One plan of a run (one per replan) with its steps and attempts, checked for consistency."""

    replan: int
    steps: tuple[str, ...]
    result: str
    attempts: tuple[Attempt, ...]


def _where(pi: int, replan: Any) -> str:
    return f"trace plans[{pi}] (replan {replan})"


def _parse_plan(pi: int, plan: Any) -> PlanTrace:
    if not isinstance(plan, Mapping):
        raise GroundingError(f"trace plans[{pi}] is a {type(plan).__name__}, not an object")
    replan = plan.get("replan", pi)
    where = _where(pi, replan)
    steps = plan.get("steps", [])
    if not isinstance(steps, Sequence) or isinstance(steps, str) or not all(isinstance(s, str) for s in steps):
        raise GroundingError(f"{where}: 'steps' must be a list of strings, got {steps!r:.80}")
    raw = plan.get("attempts", [])
    if not isinstance(raw, Sequence) or isinstance(raw, str):
        raise GroundingError(f"{where}: 'attempts' must be a list, got {raw!r:.80}")
    attempts: list[Attempt] = []
    seen: dict[str, Attempt] = {}
    for ai, a in enumerate(raw):
        if not isinstance(a, Mapping) or not isinstance(a.get("id"), str) or not a.get("id"):
            raise GroundingError(f"{where}: attempts[{ai}] needs a non-empty string 'id', got {a!r:.80}")
        aid = a["id"]
        if aid in seen:
            raise GroundingError(f"{where}: attempt id {aid!r} appears twice")
        step = a.get("step")
        if not isinstance(step, int) or isinstance(step, bool) or not 0 <= step < max(len(steps), 1):
            raise GroundingError(f"{where}, attempt {aid!r}: step {step!r} is not an index into the plan's "
                                 f"{len(steps)} steps")
        outcome = a.get("outcome")
        if outcome not in OUTCOMES:
            raise GroundingError(f"{where}, attempt {aid!r}: outcome {outcome!r} must be one of {', '.join(OUTCOMES)}")
        parent = a.get("parent")
        if parent is not None:
            if parent not in seen:
                known = ", ".join(seen) or "none"
                later = " (it comes later; a parent must come before its followers)" if any(
                    isinstance(b, Mapping) and b.get("id") == parent for b in raw) else ""
                raise GroundingError(f"{where}, attempt {aid!r}: parent {parent!r} does not exist{later} "
                                     f"(attempts before it: {known})")
            if seen[parent].step >= step:
                raise GroundingError(f"{where}, attempt {aid!r} (step {step}): parent {parent!r} is at step "
                                     f"{seen[parent].step}; a parent must be at an earlier step")
        reason = a.get("reason")
        text = str(reason.get("text") or reason.get("kind") or "") if isinstance(reason, Mapping) else str(reason or "")
        att = Attempt(aid, step, outcome, str(a.get("alternative") or ""), text, parent, str(a.get("template") or ""))
        seen[aid] = att
        attempts.append(att)
    return PlanTrace(int(replan), tuple(steps), str(plan.get("result", "")), tuple(attempts))


def parse_trace(trace: Mapping[str, Any] | str | Path) -> tuple[dict[str, Any], tuple[PlanTrace, ...]]:
    """Check a trace and return (its top-level fields, its plans).

    :param trace: the trace dict, or the path of a JSON file holding it.
    :raises GroundingError: for a malformed trace; the message names the plan and attempt.
    """
    if isinstance(trace, (str, Path)):
        try:
            trace = json.loads(Path(trace).read_text())
        except (OSError, ValueError) as e:
            raise GroundingError(f"{trace}: cannot read a trace ({e})") from None
    if not isinstance(trace, Mapping):
        raise GroundingError(f"a trace must be an object, got a {type(trace).__name__}")
    plans = trace.get("plans")
    if not isinstance(plans, Sequence) or isinstance(plans, str):
        raise GroundingError(f"trace has no 'plans' list (keys: {', '.join(map(str, trace)) or 'none'})")
    head = {k: v for k, v in trace.items() if k != "plans"}
    return head, tuple(_parse_plan(i, p) for i, p in enumerate(plans))


def _layout(plan: PlanTrace) -> tuple[dict[str, tuple[float, float]], int]:
    """Column and row of each attempt (tidy tree), and the number of rows."""
    children: dict[str | None, list[Attempt]] = {}
    for a in plan.attempts:
        children.setdefault(a.parent, []).append(a)
    pos: dict[str, tuple[float, float]] = {}
    next_row = 0

    def place(a: Attempt) -> float:
        nonlocal next_row
        kids = children.get(a.id, [])
        if not kids:
            row = float(next_row)
            next_row += 1
        else:
            rows = [place(k) for k in kids]
            row = (rows[0] + rows[-1]) / 2.0
        pos[a.id] = (float(a.step), row)
        return row

    for root in children.get(None, []):
        place(root)
    return pos, max(next_row, 1)


def _executed(plan: PlanTrace) -> set[str]:
    """The attempts a successful plan executed: the last step's ok attempt and its ancestors."""
    if plan.result != "success" or not plan.steps:
        return set()
    by_id = {a.id: a for a in plan.attempts}
    last = [a for a in plan.attempts if a.step == len(plan.steps) - 1 and a.outcome == "ok"]
    if not last:
        return set()
    chain: set[str] = set()
    node: Attempt | None = last[-1]
    while node is not None:
        chain.add(node.id)
        node = by_id.get(node.parent) if node.parent else None
    return chain


def _step_title(i: int, step: str) -> str:
    head, _, args = step.partition(" ")
    lines = [f"{i + 1}: {head}"] + (textwrap.wrap(args, 30) if args else [])
    return "\n".join(lines)


def _short(text: str, n: int) -> str:
    return text if len(text) <= n else text[: n - 1] + "…"


def _draw_plan(ax: Any, plan: PlanTrace, n_cols: int, rows: int, pos: Mapping[str, tuple[float, float]]) -> None:
    from matplotlib.patches import FancyBboxPatch

    executed = _executed(plan)
    ax.set_xlim(-0.5 * COL_W, (n_cols - 0.5) * COL_W)
    ax.set_ylim((rows - 0.5) * ROW_H, -HEAD_ROWS * ROW_H)  # row 0 at the top, headers above it
    ax.set_axis_off()
    for i, step in enumerate(plan.steps):
        ax.text(i * COL_W, -0.6 * ROW_H, _step_title(i, step), ha="center", va="bottom",
                fontsize=8.5, color="0.2", linespacing=1.15)
    label = plan_label(plan.replan)
    if plan.result:
        label += f": {plan.result}"
    ax.text(-0.5 * COL_W, -HEAD_ROWS * ROW_H, label, ha="left", va="top", fontsize=9.5, fontweight="bold",
            color=OK_EDGE if plan.result == "success" else (FAIL_EDGE if plan.result else "0.2"))
    for a in plan.attempts:  # edges first, boxes over them
        if a.parent is None:
            continue
        (c0, r0), (c1, r1) = pos[a.parent], pos[a.id]
        x0, x1 = c0 * COL_W + BOX_W / 2, c1 * COL_W - BOX_W / 2
        xm = x1 - (COL_W - BOX_W) / 2
        bold = a.id in executed and a.parent in executed
        ax.plot([x0, xm, xm, x1], [r0 * ROW_H, r0 * ROW_H, r1 * ROW_H, r1 * ROW_H],
                color="0.1" if bold else "0.55", linewidth=2.2 if bold else 1.0, solid_joinstyle="round", zorder=1)
    for a in plan.attempts:
        c, r = pos[a.id]
        ok = a.outcome == "ok"
        bold = a.id in executed
        box = FancyBboxPatch((c * COL_W - BOX_W / 2, r * ROW_H - BOX_H / 2), BOX_W, BOX_H,
                             boxstyle="round,pad=0.0,rounding_size=0.08", facecolor=OK_FACE if ok else FAIL_FACE,
                             edgecolor=OK_EDGE if ok else FAIL_EDGE, linewidth=2.4 if bold else 1.0, zorder=2)
        ax.add_patch(box)
        lines = [a.id]
        if a.alternative:
            lines.append(_short(a.alternative, 30))
        ax.text(c * COL_W, r * ROW_H - (0.1 if a.reason and not ok else 0.0) * ROW_H, "\n".join(lines),
                ha="center", va="center", fontsize=8, zorder=3, linespacing=1.15,
                fontweight="bold" if bold else "normal")
        if a.reason and not ok:
            ax.text(c * COL_W, r * ROW_H + 0.27 * ROW_H, _short(a.reason, 36), ha="center", va="center",
                    fontsize=6.5, style="italic", color=FAIL_EDGE, zorder=3)
    if not plan.attempts:
        ax.text((n_cols - 1) * COL_W / 2, 0.0, "no attempts", ha="center", va="center", fontsize=9, color="0.4")


def plot_attempt_tree(trace: Mapping[str, Any] | str | Path, path: str | Path, *, title: str | None = None,
                      dpi: int = 110) -> Path:
    """Write the attempt tree of a run as a PNG: one panel per plan, one column per step.

    :param trace: the run trace (schema in the module docstring), or a JSON file holding it.
    :param path: the PNG file to write (parent folders are created).
    :param title: heading; default built from the trace's scene, goal, robot and counts.
    :returns: the path written.
    :raises GroundingError: for a malformed trace (e.g. an attempt whose parent does not exist).
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    head, plans = parse_trace(trace)
    layouts = [_layout(p) for p in plans]
    n_cols = max([len(p.steps) for p in plans] + [1])
    panel_rows = [rows + HEAD_ROWS + 0.1 for _, rows in layouts]  # + panel title and step headers
    head_in = 0.95
    width = max(4.5, n_cols * INCH_PER_COL + 0.4)
    height = head_in + sum(r * INCH_PER_ROW for r in panel_rows) + 0.2
    fig = Figure(figsize=(width, height), dpi=dpi)

    if title is None:
        first = "  ".join(str(head[k]) for k in ("scene", "goal") if head.get(k)) or "attempt tree"
        bits = [f"robot {head['robot']}"] if head.get("robot") else []
        if "success" in head:
            bits.append("success" if head["success"] else "failed")
        bits += [f"{k} {head[k]}" for k in ("backtracks", "replans", "seed") if k in head]
        title = first + ("\n" + " · ".join(bits) if bits else "")
    fig.text(0.5, 1.0 - 0.3 / height, title, ha="center", va="center", fontsize=10, fontweight="bold",
             linespacing=1.3)
    fig.legend(handles=[Patch(facecolor=OK_FACE, edgecolor=OK_EDGE, label="ok"),
                        Patch(facecolor=FAIL_FACE, edgecolor=FAIL_EDGE, label="failed"),
                        Patch(facecolor="white", edgecolor="0.1", linewidth=2.2, label="executed")],
               loc="upper center", bbox_to_anchor=(0.5, 1.0 - 0.6 / height), ncol=3, fontsize=8, frameon=False)

    top = height - head_in
    if not plans:
        fig.text(0.5, 0.4, "no plans in this trace", ha="center", va="center", fontsize=10, color="0.4")
    for plan, (pos, rows), prow in zip(plans, layouts, panel_rows):
        h = prow * INCH_PER_ROW
        ax = fig.add_axes((0.02, (top - h) / height, 0.96, h / height))
        _draw_plan(ax, plan, n_cols, rows, pos)
        top -= h
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi, format="png", metadata={"Software": None})
    return out
