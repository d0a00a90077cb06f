"""Random generators per alternative: derived from the run seed and a stable key, not from the search order.

With the setting ``seeding: per_alternative`` (:class:`grounding.simstate.Settings`;
the default ``per_call`` keeps one generator per call of a step's body, see
:mod:`grounding.engine`) every random draw of grounding (a placement sample,
the IK restarts, an RRT run's seed, where a mobile base may stand) comes from
a generator made by :func:`derive` from the run seed and the *identity* of
what it is drawn for:

* a body's draws (:meth:`grounding.bodies.BodyContext.rng_for`): the step
  (template and arguments, and which occurrence of that step in the plan it
  is), the alternatives chosen at the steps before it (the path it builds on),
  and what the body names (``("sample", 2)``: the third uniform placement
  sample);
* the robot's draws for one alternative: the step and the alternative's key
  (:attr:`grounding.ops.Alternative.key`: the grasp's name, the placement's
  spot relative to its support), not the path: the same grasp from the same
  state goes the same way after any earlier choice, in any plan and in the
  next run, which is what experience relies on.

So adding, removing or reordering one alternative moves no other alternative's
geometry, and neither do the replan number or how often a step was entered.

The key is written as canonical JSON and hashed with SHA-256 into the
``spawn_key`` of a :class:`numpy.random.SeedSequence` whose entropy is the run
seed (Python's ``hash()`` of a string is salted per process and would not
repeat).
"""

from __future__ import annotations

import hashlib
import json
from typing import Union

import numpy as np

__all__ = ["SEEDINGS", "KeyPart", "derive", "key_words"]

#: the values of the setting ``seeding`` (:class:`grounding.simstate.Settings`): per call of a step's body
#: (the default), or per alternative (this module)
SEEDINGS = ("per_call", "per_alternative")

#: what a key is made of: names, numbers and nested tuples of them
KeyPart = Union[str, int, float, tuple["KeyPart", ...]]


def key_words(*key: KeyPart) -> tuple[int, ...]:
    """``key`` as eight 32-bit words: the SHA-256 digest of its canonical JSON (the same in every process)."""
    text = json.dumps(list(key), separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    digest = hashlib.sha256(text.encode("utf-8")).digest()
    return tuple(int(w) for w in np.frombuffer(digest, dtype="<u4"))


def derive(seed: int, *key: KeyPart) -> np.random.Generator:
    """The generator of ``key`` in the run seeded ``seed``: ``SeedSequence(seed, spawn_key=key_words(key))``.

    :raises ValueError: for a negative seed (a run seed is a count).
    """
    if int(seed) < 0:
        raise ValueError(f"a run seed is a whole number from 0, got {seed}")
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=key_words(*key)))
