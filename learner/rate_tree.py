"""Success rates by a tree over the put's literals (``[learning] rate_model = "tree"``).

``learner.success_rates`` groups the *uncertain cells* (each with at least 5 trials) by rate and
covers each group. Cells with one or two trials each, as a survey of the attribute space gives
(``learner.survey``), never become uncertain there, so they teach it nothing. This model pools them
instead, as a regression tree over the trials pools them:

1. *Splits.* The root holds every observed cell's trials. A node is split by one *partition* of the
   cells: an attribute of X or of Y (``Y shape = cylinder`` / ``= square`` / ...), a relation (same or
   different colour or shape; X smaller than, as large as or larger than Y) or, with ``state``, what Y
   stands on (the table or a block) and then an attribute of the block below it. Each part is one
   literal of the rule language (``learner.induction.Literal``), so every leaf is a conjunction of
   literals, which is a rule body. The split taken is the one whose binomial log-likelihood gain is
   largest once the BIC penalty is taken off: ``(parts with trials - 1) / 2 * ln(trials in the
   node)``. A node is not split when no partition gains more than its penalty, or at ``depth``
   literals (default 5: a geometry pair, the two blocks' shapes and sizes, is four attribute
   literals, and a path that takes a relation on its way, ``X larger than Y`` first, needs a fifth
   to fix the pair; the tree's own bound, not ``LearningConfig.max_literals``).
2. *Rules.* A leaf with at least ``min_trials`` trials and a failure among them, whose posterior
   ``Beta(1+s, 1+f)`` has its central ``level`` interval below ``reliable`` (0.99) and not wholly
   below ``low`` (0.1: a put that always fails is an executability rule's), gives
   ``p_success(put(X,Y),P,I) :- body.``, with P its posterior mean in whole percent. Leaves are
   disjoint, so at most one rate applies to a put.

Colour that does not change the outcome is pooled away because splitting on it gains nothing, and
colour that does is kept because splitting gains: the model does not assume either. The trials of
cells a learned executability rule forbids are left out, as in ``learner.success_rates``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

from kb.types import SIZES, Cell, Rule
from learner.induction import ATTRS, Literal
from learner.posterior import LEVEL, LOW, MIN_TRIALS, posterior
from learner.success_rates import Trials, cells_text, pooled, rate_rule

DEPTH = 5  # see the module docstring; docs/learner.md gives the measurements behind it
PENALTY = 1.0  # BIC
RELIABLE = 0.99

Counts = Mapping[Cell, tuple[int, int]]
Partition = Callable[[Cell], Literal]


@dataclass(frozen=True)
class Leaf:
    """A part of the cells: its literals (all hold on its cells) and their pooled trials."""

    literals: tuple[Literal, ...]
    cells: tuple[Cell, ...]
    successes: int
    failures: int

    @property
    def trials(self) -> int:
        return self.successes + self.failures

    @property
    def mean(self) -> float:
        """The posterior mean of its rate, ``(1+s) / (2+s+f)``: 0.5 without trials."""
        return (1 + self.successes) / (2 + self.trials)


def _attribute(side: str, attr: str) -> Partition:
    i = ATTRS.index(attr)
    return lambda cell: Literal(side, attr, (cell.moved if side == "x" else cell.target)[i])


def _relation(attr: str) -> Partition:
    i = ATTRS.index(attr)
    return lambda cell: Literal("same" if cell.moved[i] == cell.target[i] else "diff", attr)


def _size_order(cell: Cell) -> Literal:
    order = SIZES.index(cell.moved[2]) - SIZES.index(cell.target[2])
    return Literal("same", "size") if order == 0 else Literal("smaller" if order < 0 else "larger", "size")


def _support(cell: Cell) -> Literal:
    return Literal("on", "support", "table" if cell.support == "table" else "block")


def _below(attr: str) -> Partition:
    i = ATTRS.index(attr)
    return lambda cell: Literal("z", attr, cell.support[i])


PARTITIONS: dict[str, Partition] = {
    **{f"{side}.{attr}": _attribute(side, attr) for side in ("x", "y") for attr in ATTRS},
    "same-color": _relation("color"), "same-shape": _relation("shape"), "size-order": _size_order,
}
"""The partitions every node may split by (those on the path already are not offered again)."""
STATE_PARTITIONS: dict[str, Partition] = {"support": _support}
BELOW_PARTITIONS: dict[str, Partition] = {f"z.{attr}": _below(attr) for attr in ATTRS}
"""Offered below a ``Y on a block`` literal: an attribute of the block under Y."""


def _loglik(s: int, f: int) -> float:
    n = s + f
    return sum(k * math.log(k / n) for k in (s, f) if k)


def _offered(path: tuple[Literal, ...], used: frozenset[str], state: bool) -> dict[str, Partition]:
    offered = dict(PARTITIONS)
    if state:
        offered.update(STATE_PARTITIONS)
        if Literal("on", "support", "block") in path:
            offered.update(BELOW_PARTITIONS)
    return {name: part for name, part in offered.items() if name not in used}


def grow(counts: Counts, *, universe: Iterable[Cell] = (), depth: int = DEPTH, penalty: float = PENALTY,
         state: bool = True) -> list[Leaf]:
    """The tree's leaves over ``counts`` (successes, failures per cell onto a block), in a fixed order;
    cells of ``universe`` without trials go to the leaf their literals fall in (a part only they reach
    is a leaf without trials). With ``state`` false no partition reads where Y stands (the caller
    pools the contexts: ``learner.success_rates.pooled``)."""
    tally = {cell: (int(s), int(f)) for cell, (s, f) in counts.items() if cell.target is not None}
    for cell in universe:
        if cell.target is not None:
            tally.setdefault(cell, (0, 0))
    leaves: list[Leaf] = []
    _split(sorted(tally, key=Cell.sort_key), tally, (), frozenset(), depth, penalty, state, leaves)
    return leaves


def _split(cells: list[Cell], tally: Counts, path: tuple[Literal, ...], used: frozenset[str], depth: int,
           penalty: float, state: bool, leaves: list[Leaf]) -> None:
    s = sum(tally[c][0] for c in cells)
    f = sum(tally[c][1] for c in cells)
    best: tuple[float, str, dict[Literal, list[Cell]]] | None = None
    if depth > 0 and s + f > 0:
        base = _loglik(s, f)
        for name, part in _offered(path, used, state).items():
            parts: dict[Literal, list[Cell]] = {}
            for cell in cells:
                parts.setdefault(part(cell), []).append(cell)
            if len(parts) < 2:
                continue
            sums = [(sum(tally[c][0] for c in p), sum(tally[c][1] for c in p)) for p in parts.values()]
            observed = sum(1 for a, b in sums if a + b)
            score = sum(_loglik(a, b) for a, b in sums) - base - penalty * (observed - 1) / 2 * math.log(s + f)
            if score > 1e-9 and (best is None or score > best[0]):
                best = (score, name, parts)
    if best is None:
        leaves.append(Leaf(path, tuple(cells), s, f))
        return
    _, name, parts = best
    for literal in sorted(parts):
        _split(parts[literal], tally, (*path, literal), used | {name}, depth - 1, penalty, state, leaves)


def learn_rate_tree(trials: Iterable[Trials], *, min_trials: int = MIN_TRIALS, level: float = LEVEL,
                    low: float = LOW, reliable: float = RELIABLE, depth: int = DEPTH, penalty: float = PENALTY,
                    state: bool = True, forbidden: Callable[[Cell], bool] | None = None) -> list[Rule]:
    """The outcome probabilities (``Rule``, origin ``learned``) of the tree's uncertain leaves, lowest
    rate first (see the module docstring)."""
    if forbidden is not None:
        trials = [t for t in trials if not forbidden(t.cell)]
    rules = []
    for leaf in grow(pooled(trials, state=state), depth=depth, penalty=penalty, state=state):
        rule = leaf_rule(leaf, min_trials=min_trials, level=level, low=low, reliable=reliable)
        if rule is not None:
            rules.append((leaf.mean, rule))
    return [rule for _, rule in sorted(rules, key=lambda r: r[0])]


def leaf_rule(leaf: Leaf, *, min_trials: int = MIN_TRIALS, level: float = LEVEL, low: float = LOW,
              reliable: float = RELIABLE) -> Rule | None:
    """The ``p_success`` rule of a leaf, or None when its trials show no uncertain rate."""
    p = posterior(leaf.successes, leaf.failures, level)
    if p.trials < min_trials or not p.failures or p.high >= reliable or p.high < low:
        return None
    evidence = (f"leaf of the rate tree over {cells_text(len(leaf.cells), 'observed cell')}: {p.describe()} "
                f"({round(100 * level)} %, Beta(1+s,1+f))")
    return rate_rule(leaf.literals, min(99, max(1, round(100 * p.mean))), leaf.cells, evidence)
