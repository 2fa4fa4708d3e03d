"""A learned rule is tried where it could be wrong before the KB adopts it.

Induction adopts the most general conjunction that covers the failing cells and describes no
observed success (``learner.induction``). When few puts ran in MuJoCo (the outcome model predicted
the rest, or feedback kept the robot away from them), "no observed success" is weak evidence: a
rule such as "no red block moves" stands as long as no red block was moved anywhere but onto a blue
one. So before a newly induced executability rule enters the KB, the closed loop
(``ClosedLoop._refute_learned``) executes one put that this rule forbids and no other rule does, of
a cell no physics trial has met (in the learning phase's scenes, or, for a rule about the attributes
alone, in a variation of the scene that pairs any two attribute combinations of the space:
``constructed_examples``), the least like the failures this rule explains and no other learned rule
does (``testing_order`` over the outcome model's ``likeness_to_failures``): first, the fewest
conjunctions that describe it, no observed success and one of those failures (a narrower rule that
explains them would forbid such a put too, so its failure would not tell the two apart), then the
fewest that describe it and no observed success (each is a cause, not yet learned, that could make
it fail), ties in a seeded order. Its outcome then speaks for or against this rule. A right rule
costs one failed put; a wrong one is refuted when the put succeeds (its trials settle as a known
rule's tests do, ``learner.revision.settled``), and induction runs again with that success as a
blocker.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence

import numpy as np

from kb.cells import forbidden_pairs
from kb.program import rules_state_independent
from kb.types import TABLE, Action, Attributes, Block, Cell, Rule, State
from learner.revision import Example

MAX_ROUNDS = 8  # inductions per learning phase that a refuted rule can trigger
MAX_PUTS = 10  # puts tried per rule until one runs in physics (its layout stands, MuJoCo runs it)


def plain(cell: Cell) -> Cell:
    """The cell without where the target stands (what a rule about the attributes alone reads)."""
    return Cell(cell.moved, cell.target)


def untried(examples: Mapping[Cell, list[Example]], tried: Iterable[Cell]) -> dict[Cell, list[Example]]:
    """The cells of ``examples`` that no physics trial met (a cell of a put onto a block on the table
    also counts as met by a trial of the same attributes elsewhere, which a rule about the attributes
    alone does not tell apart)."""
    tried = set(tried)
    plains = {plain(c) for c in tried}
    return {c: puts for c, puts in examples.items()
            if c not in tried and (c.support != TABLE or plain(c) not in plains)}


def constructed_examples(rule: Rule, others: Sequence[Rule], blocks: Sequence[Block],
                         combos: Sequence[Attributes]) -> dict[Cell, list[Example]]:
    """For a rule about the attributes alone: the puts onto a block on the table that it forbids and no
    rule of ``others`` about the attributes alone does, over every pair of attribute combinations of
    the space, each in a variation of the scene (its first two blocks given the pair's attributes,
    every block on the table), as Algorithm 1's variations draw them. The learning phase's scenes hold
    few of the cells a general rule forbids."""
    if not rules_state_independent([rule]) or len(blocks) < 2:
        return {}
    table = [c._asdict() for c in combos]
    plain_others = [r for r in others if not r.is_law and rules_state_independent([r])]
    pairs = forbidden_pairs([rule], table) - (forbidden_pairs(plain_others, table) if plain_others else set())
    first, second, *rest = blocks
    state = State.all_on_table([b.name for b in blocks])
    found: dict[Cell, list[Example]] = {}
    for i, j in sorted(pairs):
        moved, target = Block(first.name, *combos[i]), Block(second.name, *combos[j])
        found.setdefault(Cell(combos[i], combos[j]), []).append(((moved, target, *rest), state,
                                                                 Action(first.name, second.name)))
    return found


def testing_order(examples: Mapping[Cell, list[Example]], likeness: Callable[[Example], tuple[int, ...]],
                  rng: np.random.Generator) -> list[Cell]:
    """The cells in testing order: the least ``likeness`` to the failures seen (of a cell's first put)
    first, ties in a seeded order."""
    ordered = sorted(examples, key=Cell.sort_key)
    rank = {c: int(i) for c, i in zip(ordered, rng.permutation(len(ordered)))}
    like = {c: tuple(likeness(examples[c][0])) for c in ordered}
    return sorted(ordered, key=lambda c: (like[c], rank[c]))
