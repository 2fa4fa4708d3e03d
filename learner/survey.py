"""A survey of the attribute space (``[learning] survey_trials``): trials of puts the goal never needs.

Calibration (CONTRACT 6d) reads every uncertain cell of the space, and most of them are puts the
scene's goal never needs, so the goal's rate trials (``learner.uncertainty``) never meet them. With
``survey_trials`` above 0, each learning phase ends with up to that many physics trials (within the
physics budget; the run's ``survey_trials`` says how many ran) of two blocks standing on the table,
the cells of CONTRACT 6, chosen where the rates are least known:

1. *Screening*: the first ``min(first, cells)`` trials go to the cells the knowledge base allows, one
   per cell, in a seeded random order.
2. *Where outcomes vary*: then, ``batch`` trials at a time, the rate tree (``learner.rate_tree.grow``)
   is grown over every trial so far of the cells on the table, each allowed cell in its leaf, and a
   leaf gets trials in proportion to its cells times ``max(m (1 - m), floor)``, ``m`` its posterior
   mean (the variance of one trial's outcome; a leaf of puts that always work keeps ``floor`` so that
   a rare failure can still be found), each trial on one of its cells drawn at random.

The survey reads nothing of the probe; its trials are learning trials as every other, filed in the
memory and the outcome model, and counted in ``physics_trials`` and ``physics_failures``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from kb.types import Cell
from learner.rate_tree import grow

BATCH = 100
FIRST = 200
FLOOR = 0.02


def survey(cells: Sequence[Cell], counts: dict[Cell, tuple[int, int]], limit: int,
           attempt: Callable[[Cell], bool | None], rng: np.random.Generator, *,
           more: Callable[[], bool] = lambda: True, order: Callable[[Cell], Any] | None = None,
           state: bool = False, first: int = FIRST, batch: int = BATCH, floor: float = FLOOR) -> int:
    """Up to ``limit`` trials of ``cells`` (see the module docstring); the number made.

    ``counts`` (successes, failures per cell on the table, before the survey) is updated with every
    trial. ``attempt(cell)`` makes one: whether the put succeeded, or None when it could not be made
    (the cell is dropped for the rest of the survey). ``more()`` false stops the survey. ``order``
    sorts the trials of a batch once they are drawn (the loop groups those whose tabletops share a
    compiled model): it changes which trial runs when, not which are drawn, as long as ``more()``
    does not stop a batch midway (the loop passes a ``limit`` within its physics budget)."""
    todo = list(cells)
    alive = set(todo)
    made = 0

    def trial(cell: Cell) -> None:
        nonlocal made
        succeeded = attempt(cell)
        if succeeded is None:
            alive.discard(cell)
            return
        made += 1
        s, f = counts.get(cell, (0, 0))
        counts[cell] = (s + 1, f) if succeeded else (s, f + 1)

    screening = [todo[int(i)] for i in rng.permutation(len(todo))][:min(first, limit)]
    for cell in sorted(screening, key=order) if order is not None else screening:
        if not more():
            return made
        trial(cell)
    while made < limit and alive and more():
        leaves = []
        for leaf in grow(counts, universe=[c for c in todo if c in alive], state=state):
            members = [c for c in leaf.cells if c in alive]
            if members:
                leaves.append((members, len(members) * max(leaf.mean * (1 - leaf.mean), floor)))
        weights = np.array([w for _, w in leaves])
        picks = rng.choice(len(leaves), size=min(batch, limit - made), p=weights / weights.sum())
        drawn = []
        for pick in picks:
            members = leaves[int(pick)][0]
            drawn.append(members[int(rng.integers(len(members)))])
        for cell in sorted(drawn, key=order) if order is not None else drawn:
            if not more():
                return made
            if cell in alive:
                trial(cell)
    return made
