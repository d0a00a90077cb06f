"""A filter pass that passed, kept: the same alternative simulated again from the same state continues from it.

The look-ahead (:mod:`grounding.lookahead`) checks the next step's alternatives at their goals only
(:meth:`grounding.robot.Robot.simulate` with ``goals_only``, which parks another arm in the way and checks
again). When one passes, the engine then simulates that alternative in full from the same state with the
same generator: its goals passes would be the same work again. :class:`Goals` holds each pass: a failed one's
failure (the full simulation takes it over: a failed goals pass is where it stops too), or what the motion
pass continues from (each operation's goal memo and generator as the goals pass left them, and the parked
arms' generators); :func:`copied` copies those so that a pass continuing from them leaves them as they were.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from .ops import Op
from .simstate import SimState

if TYPE_CHECKING:  # pragma: no cover
    from .robot import Simulation

__all__ = ["Goals", "copied", "same_ops"]


def same_ops(a: tuple[object, ...], b: tuple[object, ...]) -> bool:
    """Whether two alternatives' operations are equal (an argument that cannot say so, an array: not equal)."""
    try:
        return bool(a == b)
    except ValueError:
        return False


@dataclass(frozen=True, eq=False)
class Goals:
    """A filter pass (``goals_only``) kept so that the same alternative's full simulation from the same state
    does not check its goals again: what the motion pass continues from, or the failure (``failed``) with the
    world objects its failed checks named (``touched``)."""

    state: SimState
    ops: tuple[Op, ...]
    seeds: tuple[int, ...]
    parks: tuple[tuple[int, str, tuple[float, float, float] | None], ...]
    grasp: str
    removes: tuple[str, ...]
    memos: tuple[dict[str, np.ndarray], ...]
    rngs: tuple[np.random.Generator, ...]
    park_rngs: dict[tuple[int, str], np.random.Generator]
    end: SimState
    failed: "Simulation | None" = None
    touched: frozenset[str] = frozenset()

    def fits(self, state: SimState, ops: Sequence[Op], seeds: np.ndarray, parks: Sequence[tuple[int, str, tuple[
            float, float, float] | None]], grasp: str, removes: Sequence[str]) -> bool:
        """Whether a simulation of ``ops`` from ``state`` (equal in value) with these draws, parked arms, grasp and
        removed objects is the one whose goals pass this is."""
        return (state is self.state or state == self.state) and same_ops(self.ops, tuple(ops)) and \
            self.seeds == tuple(int(x) for x in seeds) and self.parks == tuple(parks) and self.grasp == grasp and \
            self.removes == tuple(removes)


def copied(memos: Sequence[Mapping[str, np.ndarray]], rngs: Sequence[np.random.Generator],
           park_rngs: Mapping[tuple[int, str], np.random.Generator]) -> tuple[
                list[dict[str, np.ndarray]], list[np.random.Generator], dict[tuple[int, str], np.random.Generator]]:
    """Copies of a simulation's goal memos and generators (a pass that continues from them leaves these as
    they were)."""
    return ([{n: v.copy() for n, v in mm.items()} for mm in memos], [copy.deepcopy(r) for r in rngs],
            {key: copy.deepcopy(r) for key, r in park_rngs.items()})
