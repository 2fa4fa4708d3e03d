"""Revising known rules (issue 15 item 5): what the robot was told, held to what physics shows.

The paper treats known rules as facts. Under ``[learning] revise_known = "physics"`` (the default)
a known rule is held to the standard a learned rule meets: no rule may forbid a put physics
observed to succeed, and no causal law may predict an outcome physics does not produce. The
closed loop (``learner.loop.ClosedLoop``) runs the physics; this module decides:

* which puts test a known executability rule (``forbidden_examples``): the puts onto a block it
  forbids that no learned rule forbids, in the learning phase's scenes, grouped by cell (where the
  target stands too, for a rule that reads the state), tested in a seeded order (``trial_order``), at
  most ``CELLS_PER_PHASE`` cells per rule and learning phase;
* when a tested cell has had trials enough (``settled``): a first trial that fails, as the rule
  says, settles it; a success is repeated up to ``verify_trials`` trials, and the majority decides;
* when a known rule is contradicted (``executability_verdict``, ``law_verdict``): a cell where most
  of its trials contradicted the rule (a tie is no contradiction: the rule stands);
* which learned rules take a revised rule's place (``replacements``): those that forbid some cell it
  forbade, or some put of its that failed in the tests, with a ``%`` comment naming the rule.

A contradicted rule leaves the KB that planning and learning use; its cells that failed in the
tests become candidates of rule induction (``ClosedLoop._split_evidence``), so a narrower rule takes
its place where physics agrees with it. docs/learner.md, "Revising known rules", states the policy.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from kb.cells import forbidden_pairs
from kb.errors import InputError
from kb.knowledge_base import KnowledgeBase
from kb.program import rules_state_independent
from kb.types import TABLE, Action, Attributes, Block, Cell, Rule, State, put_error

FORBIDDEN_SUCCEEDED = "a put it forbids succeeded"
LAW_MISPREDICTED = "physics put the block elsewhere than it predicts"
MAX_STATES = 200  # states searched per scene for the puts a rule that reads the state forbids
# Cells of one known rule tested per learning phase: a right rule costs at most this many physics trials
# (each fails, as it says); a rule about the attributes of a small [space] forbids fewer cells, and a
# rule about the state (whose cells say where the target stands) many more.
CELLS_PER_PHASE = 12

Example = tuple[tuple[Block, ...], State, Action]  # a concrete put: the blocks, the state, the put


@dataclass
class Tally:
    """Physics trials of one cell against one known rule: ``held`` trials went as the rule says (a
    put it forbids failed; a put a law speaks of ended where it predicts), ``broke`` did not."""

    held: int = 0
    broke: int = 0

    @property
    def count(self) -> int:
        return self.held + self.broke

    @property
    def contradicts(self) -> bool:
        """Most trials went against the rule (a tie does not: the rule stands)."""
        return self.broke > self.held

    def add(self, held: bool) -> None:
        if held:
            self.held += 1
        else:
            self.broke += 1


def settled(tally: Tally, verify_trials: int) -> bool:
    """Whether a tested cell needs no more trials: a first trial that went as the rule says settles it
    (what the rule predicted happened); otherwise ``verify_trials`` trials (at least one) are made,
    fewer when the majority of them is already decided. Contact physics can, rarely, balance a block
    where it normally slides off: one success does not overturn a rule."""
    k = max(1, int(verify_trials))
    if tally.count == 0:
        return False
    if tally.broke == 0:
        return True
    return tally.count >= k or 2 * tally.broke > k or 2 * tally.held >= k


@dataclass(frozen=True)
class Revision:
    """A known rule physics contradicted: why (``reason``) and on what evidence."""

    rule: Rule
    reason: str
    evidence: str

    def as_dict(self) -> dict[str, str]:
        """The ``revised_rules`` entry of ``summary.json``."""
        return {"rule": self.rule.text, "reason": self.reason, "evidence": self.evidence}

    def comment(self) -> str:
        """The ``%`` comment of a learned rule that takes this rule's place."""
        return f"replaces the known rule {self.rule.text} ({self.reason})"


def _short(cell: Cell) -> str:
    moved = " ".join(cell.moved)
    if cell.target is None:
        return f"{moved} on the table"
    where = "" if cell.support == TABLE else f" on {' '.join(cell.support)} (level {cell.level})"
    return f"{moved} on {' '.join(cell.target)}{where}"


def _listing(cells: Sequence[Cell], most: int = 3) -> str:
    shown = ", ".join(_short(c) for c in cells[:most])
    return shown + (f" and {len(cells) - most} more" if len(cells) > most else "")


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def contradicted(tallies: Mapping[Cell, Tally], verify_trials: int) -> list[Cell]:
    """The cells whose settled trials went mostly against the rule, in ``Cell.sort_key`` order."""
    return sorted((c for c, t in tallies.items() if settled(t, verify_trials) and t.contradicts),
                  key=Cell.sort_key)


def executability_verdict(rule: Rule, tallies: Mapping[Cell, Tally], verify_trials: int) -> Revision | None:
    """The revision of a known executability rule from the physics tests of the puts it forbids
    (``tallies``: per cell, ``held`` trials failed, ``broke`` succeeded); None while it stands."""
    tested = {c: t for c, t in tallies.items() if t.count}
    broken = contradicted(tested, verify_trials)
    if not broken:
        return None
    succeeded = sum(tested[c].broke for c in broken)
    trials = sum(tested[c].count for c in broken)
    evidence = (f"{len(broken)} of {_plural(len(tested), 'cell')} it forbids succeeded when tested in physics "
                f"({succeeded} of {_plural(trials, 'trial')} there): {_listing(broken)}")
    return Revision(rule, FORBIDDEN_SUCCEEDED, evidence)


def law_verdict(rule: Rule, tallies: Mapping[Cell, Tally], verify_trials: int) -> Revision | None:
    """The revision of a known causal law from the physics trials of the puts it speaks of (``held``:
    the block ended where the law predicts; ``broke``: elsewhere); None while it stands."""
    tested = {c: t for c, t in tallies.items() if t.count}
    broken = contradicted(tested, verify_trials)
    if not broken:
        return None
    elsewhere = sum(tested[c].broke for c in broken)
    trials = sum(tested[c].count for c in broken)
    evidence = (f"in {len(broken)} of {_plural(len(tested), 'cell')} it speaks of, the block ended elsewhere "
                f"than it predicts ({elsewhere} of {_plural(trials, 'trial')} there): {_listing(broken)}")
    return Revision(rule, LAW_MISPREDICTED, evidence)


def trial_order(cells: Iterable[Cell], rng: np.random.Generator) -> list[Cell]:
    """The cells in a seeded order (what a physics budget leaves untested is then a seeded choice)."""
    ordered = sorted(set(cells), key=Cell.sort_key)
    return [ordered[int(i)] for i in rng.permutation(len(ordered))]


def _puts_onto_blocks(state: State) -> list[Action]:
    names = state.blocks
    return [Action(b, t) for b in names for t in names if b != t and put_error(state, Action(b, t)) is None]


def _states(names: Sequence[str], initial: State | None, depth: int) -> list[State]:
    """Every block on the table, the initial state, and (``depth`` > 0) the states within ``depth`` puts
    of them onto a block: at most ``MAX_STATES``, in breadth-first order."""
    seen = dict.fromkeys([State.all_on_table(names)] + ([initial] if initial is not None else []))
    frontier = list(seen)
    for _ in range(depth):
        following = []
        for state in frontier:
            for action in _puts_onto_blocks(state):
                after = state.apply(action)
                if after not in seen and len(seen) < MAX_STATES:
                    seen[after] = None
                    following.append(after)
        frontier = following
    return list(seen)


def forbidden_examples(rule: Rule, others: Sequence[Rule], scenes: Iterable[tuple[Block, ...]],
                       initial: State | None = None) -> dict[Cell, list[Example]]:
    """The puts onto a block that ``rule`` forbids and none of ``others`` (the learned rules) does, by
    cell, in the ``scenes`` (each a tuple of blocks).

    A rule about the attributes alone (``kb.program.rules_state_independent``) is judged with every
    block on the table, and its cells are those of rule scoring (CONTRACT 6); a rule that reads the
    state is judged in the initial state, with every block on the table, and in the states up to two
    puts from them, and its cells say where the target stands (CONTRACT 2b)."""
    state_rule = not rules_state_independent([rule])
    found: dict[Cell, list[Example]] = {}
    for blocks in dict.fromkeys(tuple(s) for s in scenes):
        names = [b.name for b in blocks]
        by_name = {b.name: b for b in blocks}
        try:
            judge = KnowledgeBase(blocks, [rule])
            other = KnowledgeBase(blocks, list(others)) if others else None
        except (InputError, ValueError):  # a rule too large for the scene: nothing to test there
            continue
        start = initial if state_rule and initial is not None and set(initial.blocks) == set(names) else None
        for state in _states(names, start, 2 if state_rule else 0):
            for action in _puts_onto_blocks(state):
                if judge.rules_forbid(action, state) and not (other is not None and other.rules_forbid(action, state)):
                    cell = Cell.of(action, by_name, state if state_rule else None)
                    found.setdefault(cell, []).append((blocks, state, action))
    return found


def replacements(learned: Sequence[Rule], revisions: Iterable[Revision],
                 failed: Mapping[str, Sequence[Example]], combos: Sequence[Attributes] = (),
                 forbids: Callable[[Rule, Example], bool] | None = None) -> list[Rule]:
    """The learned rules, each that takes a revised rule's place with a ``%`` comment naming it: a learned
    executability rule that forbids a cell the revised one forbade among the attribute combinations
    ``combos`` (CONTRACT 6), or a put of the revised rule's that failed in its tests (``failed``: by the
    revised rule's text)."""
    forbids = forbids or _forbids
    revisions = [r for r in revisions if not r.rule.is_law]
    table = [c.as_dict() for c in combos]
    pairs = _pairs(table)
    marked: list[Rule] = []
    for rule in learned:
        notes = tuple(r.comment() for r in revisions if not rule.is_law and (
            pairs(r.rule) & pairs(rule) or any(forbids(rule, ex) for ex in failed.get(r.rule.text, ()))))
        marked.append(Rule(rule.text, origin=rule.origin, comments=(*rule.comments, *notes)) if notes else rule)
    return marked


def _pairs(combos: list[dict[str, str]]) -> Callable[[Rule], set[tuple[int, int]]]:
    """A rule's forbidden cells among ``combos`` (``kb.cells.forbidden_pairs``), remembered per rule."""
    seen: dict[str, set[tuple[int, int]]] = {}

    def pairs(rule: Rule) -> set[tuple[int, int]]:
        if rule.text not in seen:
            seen[rule.text] = forbidden_pairs([rule], combos) if combos else set()
        return seen[rule.text]

    return pairs


def _forbids(rule: Rule, example: Example) -> bool:
    blocks, state, action = example
    try:
        return KnowledgeBase(blocks, [rule]).rules_forbid(action, state)
    except (InputError, ValueError):
        return False
