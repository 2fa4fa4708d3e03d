"""What physics showed, per cell, and what rule induction may take from it (beside ``induction``).

Pure functions over the loop's evidence, so the closed loop (``learner.loop``) only orders the steps:

* ``memory_cells``: observed successes and failures per cell in the tabular transition memory
  (the relational learner's ``OutcomeModel.cells`` answers the same question);
* ``split_evidence``: candidates, cells observed to succeed, failure counts of the cells observed
  to fail;
* ``rule_evidence``: what induction covers, what it may not cover, and the failure counts it breaks
  ties with, per rule source (``learner.config.RULE_SOURCES``: ``gated``, ``physics``, ``utility``);
* ``suspect_successes``: the few successes that stand against a general rule and deserve more
  physics trials before they block it;
* ``merge_rules``: learned rules that forbid something new, beyond the known rules and each other.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from kb.cells import forbidden_cells, forbidden_pairs
from kb.types import TABLE, Attributes, Cell, Rule
from learner.config import RULE_SOURCES
from learner.induction import candidate_literals
from learner.memory import TransitionMemory, blocks_of
from learner.posterior import differ

Counts = dict[Cell, int]


def memory_cells(memory: TransitionMemory, context: bool = True, cells: dict | None = None
                 ) -> tuple[Counts, Counts]:
    """Observed successes and failures per cell, over every physics-executed put onto a block (cells
    tell where the target stood unless ``context`` is false). ``cells``, kept by the caller between
    calls, remembers the cell of each memory entry (it never changes)."""
    successes: Counts = {}
    failures: Counts = {}
    cells = {} if cells is None else cells
    for key, record in memory.items():
        sig, state, action = key
        if action.target == TABLE:
            continue
        cell = cells.get((key, context))
        if cell is None:
            blocks = {b.name: b for b in blocks_of(sig)}
            cell = cells[(key, context)] = Cell.of(action, blocks, state if context else None)
        successes[cell] = successes.get(cell, 0) + record.successes
        failures[cell] = failures.get(cell, 0) + record.failures
    return successes, failures


def context_dependent(successes: Mapping[Cell, int], failures: Mapping[Cell, int], *, noisy: bool = False) -> bool:
    """Whether physics showed a put's outcome depend on where its target stands: the same moved and
    target attributes observed to fail in one context (most trials failed) and to succeed in another;
    with ``noisy`` outcomes (success rates on), only when the two contexts' success rates differ beyond
    noise (``learner.posterior.differ``). Until then no rule needs the state's literals
    (``learner.config.LearningConfig.rule_language``)."""
    seen: dict[tuple, list[tuple[int, int]]] = {}
    for cell in {*successes, *failures}:
        if cell.target is not None:
            seen.setdefault((cell.moved, cell.target), []).append((successes.get(cell, 0), failures.get(cell, 0)))
    return any(contexts_differ(tallies, noisy=noisy) for tallies in seen.values())


def contexts_differ(tallies: Sequence[tuple[int, int]], *, noisy: bool = False) -> bool:
    """Whether some two of one put's (successes, failures) tallies in different contexts disagree: one
    mostly failed and another not; with ``noisy``, two whose success rates differ beyond noise."""
    if not noisy:
        return len({f > s for s, f in tallies}) == 2
    return any(differ(a, b) for i, a in enumerate(tallies) for b in tallies[i + 1:])


def split_evidence(successes: Mapping[Cell, int], failures: Mapping[Cell, int], ranked: Iterable[Cell],
                   sticky: Iterable[Cell] = ()) -> tuple[list[Cell], list[Cell], Counts]:
    """(candidates, cells observed to succeed, failure counts of the cells observed to fail).

    A cell is observed to fail when most of its physics trials failed, and to succeed otherwise;
    candidates are Algorithm 1's strongly negative rows (``ranked``) that are observed to fail, then
    the ``sticky`` ones: a cell once a candidate stays one while physics still sees it fail. The KB
    grows, as the paper merges learned rules into it (a put the KB forbids is no longer tried, so its
    utility stops growing, and a relative threshold would otherwise drop it once new failures rank lower).
    """
    failing = failing_cells(successes, failures)
    succeeding = [c for c, n in successes.items() if n > 0 and c not in failing]
    candidates = [c for c in dict.fromkeys([*ranked, *sorted(sticky, key=Cell.sort_key)]) if c in failing]
    return candidates, succeeding, failing


def failing_cells(successes: Mapping[Cell, int], failures: Mapping[Cell, int]) -> Counts:
    """The failure counts of the cells observed to fail: most of their physics trials failed."""
    return {c: n for c, n in failures.items() if n > successes.get(c, 0)}


def physics_evidence(successes: Mapping[Cell, int], failures: Mapping[Cell, int]
                     ) -> tuple[list[Cell], list[Cell], Counts]:
    """Rules from physics outcomes alone (no utility table): (every cell onto a block observed to fail,
    the cells observed to succeed, the failure counts of the cells observed to fail)."""
    failing = failing_cells(successes, failures)
    succeeding = [c for c, n in successes.items() if n > 0 and c not in failing]
    candidates = sorted((c for c in failing if c.target is not None), key=Cell.sort_key)
    return candidates, succeeding, failing


def utility_evidence(utility: Mapping[Cell, float], ranked: Iterable[Cell], sticky: Iterable[Cell] = ()
                     ) -> tuple[list[Cell], list[Cell], Counts]:
    """Algorithm 1 as the paper writes it (the utility table alone, no physics outcome read):
    (the strongly negative rows ``ranked``, then the ``sticky`` earlier candidates; every other row
    onto a block of the summed table, which no rule may cover; no failure counts).

    An earlier candidate stays one, as in ``split_evidence``, since the paper merges learned rules
    into the KB for good; here nothing but the table decides that it was one."""
    candidates = [c for c in dict.fromkeys([*ranked, *sorted(sticky, key=Cell.sort_key)]) if c.target is not None]
    chosen = set(candidates)
    blockers = sorted((c for c in utility if c.target is not None and c not in chosen), key=Cell.sort_key)
    return candidates, blockers, {}


# What a rule may not cover under each rule source, as the rules' comments in learned.lp say it.
BLOCKED_BY = {"gated": "cell observed to succeed", "physics": "cell observed to succeed",
              "utility": "row of the utility table above the threshold"}


def rule_evidence(source: str, successes: Mapping[Cell, int], failures: Mapping[Cell, int],
                  utility: Mapping[Cell, float], ranked: Iterable[Cell], sticky: Iterable[Cell] = ()
                  ) -> tuple[list[Cell], list[Cell], Counts]:
    """(candidates, blockers, failure counts) for ``induction.induce`` under a rule source.

    * ``gated`` (the default): ``split_evidence``: Algorithm 1's strongly negative rows that physics
      observed to fail; blockers are the cells observed to succeed;
    * ``physics``: ``physics_evidence``: every cell physics observed to fail; the same blockers;
    * ``utility``: ``utility_evidence``: the strongly negative rows alone; blockers are the table's
      other rows onto a block; no failure counts (ties go to the larger negative utility).

    ``successes`` and ``failures`` count physics trials per cell, ``utility`` is the summed table,
    ``ranked`` its strongly negative rows (``UtilityTable.candidates``), ``sticky`` earlier candidates.
    """
    if source == "gated":
        return split_evidence(successes, failures, ranked, sticky)
    if source == "physics":
        return physics_evidence(successes, failures)
    if source == "utility":
        return utility_evidence(utility, ranked, sticky)
    raise ValueError(f"unknown rule source {source!r} (known: {', '.join(RULE_SOURCES)})")


def suspect_successes(candidates: Sequence[Cell], succeeding: Sequence[Cell], state: bool = True) -> set[Cell]:
    """The successes worth repeating in physics: contact physics can, rarely, balance a block where it
    normally slides off. When a single literal covers several candidates and is blocked only by a few
    successes (at most a quarter as many, and at least one), those successes are suspects."""
    suspects: set[Cell] = set()
    for lit in candidate_literals(candidates, state=state):
        covered = [c for c in candidates if lit.holds(c)]
        blockers = [c for c in succeeding if lit.holds(c)]
        if len(covered) >= 2 and 0 < len(blockers) <= max(1, len(covered) // 4):
            suspects.update(blockers)
    return suspects


def merge_rules(rules: Sequence[Rule], known: Sequence[Rule], judged: Sequence[Attributes],
                contexts: Sequence[Cell] = ()) -> list[Rule]:
    """Drop learned rules that forbid nothing the known rules (or another kept rule) do not already,
    among the puts of the attribute combinations ``judged`` (the ``[space]`` and the scene's own blocks)
    onto a block on the table, and the puts ``contexts`` (cells whose target stands on a block, as
    physics met them: rules about the state, CONTRACT section 2b, forbid only such puts)."""
    combos = [a.as_dict() if isinstance(a, Attributes) else dict(zip(("color", "shape", "size"), a))
              for a in judged]
    contexts = [c for c in contexts if c.target is not None and not c.on_table]

    def forbids(some: Sequence[Rule]) -> set:
        if not some:
            return set()
        return ({("table", pair) for pair in forbidden_pairs(list(some), combos)}
                | {("context", i) for i in (forbidden_cells(list(some), contexts) if contexts else ())})

    known_cells = forbids(known)
    cells = {r.text: forbids([r]) for r in rules}
    kept: list[Rule] = []
    for rule in sorted(rules, key=lambda r: (-len(cells[r.text]), r.text)):
        covered = set(known_cells).union(*(cells[k.text] for k in kept)) if kept else set(known_cells)
        if cells[rule.text] <= covered:  # forbids nothing new among the judged puts (or nothing at all)
            continue
        kept.append(rule)
    return kept
