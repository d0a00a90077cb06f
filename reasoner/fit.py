"""Lint of a world before any simulation: objects that no hand of the robot can hold.

:func:`check_fit` asks, for every movable object of the world (an ``_object``
that is not ``pc:static``) whose class offers grasps at all, whether one of them
fits the hand of some manipulator in the world (:mod:`kb.graspsets`: the
grasps, written or generated, checked against the hand's opening, closed gap
and finger depth). An object none fits is reported at the file and line of
its shape statement, with its width, and for each hand type the opening and
the file and line where that opening is stated. It is an error when the object
is the first argument of an atom of the goal (``(on small_bottle tray)``: the
bottle must be moved), else a warning (it may not need to move), and nothing for
an object whose grasps come only from the default of ``p:_object`` (a tray the
goal does not move). A class that
offers no grasps (a table, or an empty grasp set) is not meant to be held and
is not reported here (:mod:`reasoner.requirements` warns of it).
"""

from __future__ import annotations

import re

from kb import KnowledgeBase
from kb.errors import where
from kb.graspsets import Candidates, explain, main_shape

from .templates import LintIssue

__all__ = ["check_fit"]


def _manipulators(kb: KnowledgeBase) -> dict[str, list[str]]:
    """Hand type -> the world's manipulators with that hand."""
    out: dict[str, list[str]] = {}
    if "_manipulator" not in kb.classes:
        return out
    for m in kb.world.instances():
        cls = kb.world.class_of(m)
        if cls in kb.classes and kb.is_subclass(cls, "_manipulator"):
            out.setdefault(kb.hand_of(m), []).append(m)
    return out


def _width(kb: KnowledgeBase, cls: str, found: list[Candidates]) -> float | None:
    """The object's narrowest width a hand is offered: from the grasps, else from its main shape."""
    widths = [c.grasp.width for f in found for c in f.items if c.grasp.width is not None]
    widths += [p.misfit.value for f in found for p in f.empty if p.misfit.what == "object width"]
    if widths:
        return min(widths)
    shape = main_shape(kb.get_prop(cls, "geometry", default=None))
    if shape is None:
        return None
    if shape.kind == "box":
        return min(shape.size[0], shape.size[1])
    if shape.kind in ("cylinder", "sphere"):
        return 2 * shape.radius
    if shape.bounds is not None:
        lo, hi = shape.bounds
        return min(hi[0] - lo[0], hi[1] - lo[1])
    return None


def check_fit(kb: KnowledgeBase, goal: str = "") -> list[LintIssue]:
    """Every movable object of the world that no manipulator's hand can hold (see the module docstring)."""
    hands = _manipulators(kb)
    if not hands or "_object" not in kb.classes:
        return []
    named = {m.group(1) for m in re.finditer(r"\(\s*[^\s()]+\s+([^\s()]+)", goal or "")}  # first arguments
    issues: list[LintIssue] = []
    for obj in sorted(kb.world.instances()):
        cls = kb.world.class_of(obj)
        if cls not in kb.classes or not kb.is_subclass(cls, "_object") or kb.get_prop(cls, "static", default=False):
            continue
        found: list[Candidates] = []
        fits = False
        for hand in sorted(hands):
            f = explain(kb, cls, hand)
            if f is None or (not f.items and not f.empty):
                continue
            found.append(f)
            if not f.misfits("pick"):
                fits = True
        if fits or not found:
            continue
        default_only = all(f.source.cls == "_object" for f in found)
        if default_only and obj not in named:
            continue  # only the root's default, and the goal does not move it (a tray): nothing to say
        width = _width(kb, cls, found)
        geo_src = kb.get_prop_with_source(cls, "geometry", default=None)[1]
        parts = []
        for f in found:
            misfits = f.misfits("pick")
            m, origin = misfits[0]
            _, opening_src = kb.get_prop_with_source(f.hand, "maxOpening", default=None)
            opening = kb.hand_spec(f.hand).max_opening
            at = where(opening_src.file, opening_src.line) if opening_src is not None else "(not stated)"
            parts.append(f"hand {f.hand} of {', '.join(sorted(hands[f.hand]))} opens {opening:.4f} m "
                         f"(pc:maxOpening at {at}): {m.text()} ({len(misfits)} grasp(s) or pattern(s), "
                         f"the first {origin})")
        wtext = f"width {width:.4f} m" if width is not None else "width unknown"
        shape_at = where(geo_src.file, geo_src.line) if geo_src is not None else "(no shape)"
        issues.append(LintIssue(geo_src.file if geo_src else None, geo_src.line if geo_src else None,
                                f"object {obj}",
                                f"no manipulator's hand can hold it (class {cls}, {wtext}, shape at {shape_at}): "
                                + "; ".join(parts), kind="no_grasp_fits",
                                severity="error" if obj in named else "warning"))
    return issues
