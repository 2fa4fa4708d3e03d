"""What physics showed, per cell, and what rule induction may take from it (beside ``induction``).

Pure functions over the loop's evidence, so the closed loop (``learner.loop``) only orders the steps:

* ``memory_cells``: observed successes and failures per cell in the tabular transition memory
  (the relational learner's ``OutcomeModel.cells`` answers the same question);
* ``split_evidence``: candidates, cells observed to succeed, failure counts of the cells observed
  to fail;
* ``suspect_successes``: the few successes that stand against a general rule and deserve more
  physics trials before they block it;
* ``merge_rules``: learned rules that forbid something new, beyond the known rules and each other.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from kb.cells import forbidden_pairs
from kb.types import TABLE, Attributes, Block, Cell, Rule
from learner.induction import candidate_literals
from learner.memory import TransitionMemory

Counts = dict[Cell, int]


def memory_cells(memory: TransitionMemory) -> tuple[Counts, Counts]:
    """Observed successes and failures per cell, over every physics-executed put onto a block."""
    successes: Counts = {}
    failures: Counts = {}
    for (sig, _state, action), record in memory.items():
        if action.target == TABLE:
            continue
        blocks = {name: Block(name, c, s, z) for name, c, s, z in sig}
        cell = Cell.of(action, blocks)
        successes[cell] = successes.get(cell, 0) + record.successes
        failures[cell] = failures.get(cell, 0) + record.failures
    return successes, failures


def split_evidence(successes: Mapping[Cell, int], failures: Mapping[Cell, int], ranked: Iterable[Cell],
                   sticky: Iterable[Cell] = ()) -> tuple[list[Cell], list[Cell], Counts]:
    """(candidates, cells observed to succeed, failure counts of the cells observed to fail).

    A cell is observed to fail when most of its physics trials failed, and to succeed otherwise;
    candidates are Algorithm 1's strongly negative rows (``ranked``) that are observed to fail, then
    the ``sticky`` ones: a cell once a candidate stays one while physics still sees it fail. The KB
    grows, as the paper merges learned rules into it (a put the KB forbids is no longer tried, so its
    utility stops growing, and a relative threshold would otherwise drop it once new failures rank lower).
    """
    failing = {c: n for c, n in failures.items() if n > successes.get(c, 0)}
    succeeding = [c for c, n in successes.items() if n > 0 and c not in failing]
    candidates = [c for c in dict.fromkeys([*ranked, *sorted(sticky, key=Cell.sort_key)]) if c in failing]
    return candidates, succeeding, failing


def suspect_successes(candidates: Sequence[Cell], succeeding: Sequence[Cell]) -> set[Cell]:
    """The successes worth repeating in physics: contact physics can, rarely, balance a block where it
    normally slides off. When a single literal covers several candidates and is blocked only by a few
    successes (at most a quarter as many, and at least one), those successes are suspects."""
    suspects: set[Cell] = set()
    for lit in candidate_literals(candidates):
        covered = [c for c in candidates if lit.holds(c)]
        blockers = [c for c in succeeding if lit.holds(c)]
        if len(covered) >= 2 and 0 < len(blockers) <= max(1, len(covered) // 4):
            suspects.update(blockers)
    return suspects


def merge_rules(rules: Sequence[Rule], known: Sequence[Rule], judged: Sequence[Attributes]) -> list[Rule]:
    """Drop learned rules that forbid nothing the known rules (or another kept rule) do not already,
    among the attribute combinations ``judged`` (the ``[space]`` and the scene's own blocks)."""
    combos = [a.as_dict() if isinstance(a, Attributes) else dict(zip(("color", "shape", "size"), a))
              for a in judged]
    known_cells = forbidden_pairs(list(known), combos) if known else set()
    cells = {r.text: forbidden_pairs([r], combos) for r in rules}
    kept: list[Rule] = []
    for rule in sorted(rules, key=lambda r: (-len(cells[r.text]), r.text)):
        covered = set(known_cells).union(*(cells[k.text] for k in kept)) if kept else set(known_cells)
        if cells[rule.text] <= covered:  # forbids nothing new in the space (or nothing at all)
            continue
        kept.append(rule)
    return kept
