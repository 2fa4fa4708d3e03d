"""Rule induction: from candidate cells to general executability rules in ASP.

A rule body is a conjunction of literals over the moved block X and the target
Y: an attribute value of X or Y (``Y shape = triangle``), or a relation between
them (same/different colour, shape or size; X smaller/larger than Y); and, for
rules about the state (CONTRACT section 2b), where Y stands: on the table or on a
block, an attribute of the block Z below it, or Y's level in its tower (at least
3, ... ``MAX_LEVEL``). The learner does not know which literals matter: every
one is a candidate.

Induction is a greedy cover of candidate cells by conjunctions that cover no
*blocker* cell. What the candidates and the blockers are is the rule source's
(``learner.config.LearningConfig.rule_source``, ``learner.evidence.rule_evidence``):

* ``gated`` (the default): the candidates are Algorithm 1's candidates that physics
  confirmed (most of their physics trials failed): trainer feedback can rank and
  focus the candidates but never create one; the blockers are the cells observed to
  succeed (at least half of their trials succeeded);
* ``physics``: every cell physics observed to fail, no utility table; the same blockers;
* ``utility``: Algorithm 1 as the paper writes it: the table's strongly negative
  rows, whatever physics saw; the blockers are the table's other rows onto a block.

Repeatedly the
admissible conjunction covering most uncovered candidates is taken, preferring
fewer literals (the most general rule); ties go to the conjunction explaining
more of the observed failures (none under ``utility``), then to the larger total
negative utility, then to a fixed literal order. The result generalises across
groundings, as the paper's "nothing can be placed on a triangle".
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from itertools import combinations, pairwise

from kb.types import SIZES, Rule
from learner.utility import Cell

ATTRS = ("color", "shape", "size")
_VARS = {"color": ("C1", "C2"), "shape": ("S1", "S2"), "size": ("Z1", "Z2")}
MAX_LEVEL = 5  # the highest "Y stands at level >= k" literal (its ASP body is a chain of k-1 holds atoms)
_STATE_KINDS = ("on", "z", "level")


@dataclass(frozen=True, order=True)
class Literal:
    """One condition on a put. ``kind`` is ``x``, ``y`` (attribute = value), ``same``, ``diff``
    (relation on ``attr``) or ``smaller``/``larger`` (X's size against Y's); about where Y stands
    (CONTRACT section 2b): ``on`` (``value`` ``table`` or ``block``: what Y rests on), ``z`` (the
    block below Y has ``attr`` = ``value``) or ``level`` (Y stands at level ``value`` or higher, 3 or more;
    level 2 is ``on block``)."""

    kind: str
    attr: str
    value: str = ""

    def holds(self, cell: Cell) -> bool:
        assert cell.target is not None
        if self.kind in _STATE_KINDS:
            if self.kind == "on":
                return (cell.support == "table") == (self.value == "table")
            if self.kind == "level":
                return cell.level >= int(self.value)
            return cell.support != "table" and cell.support[ATTRS.index(self.attr)] == self.value
        i = ATTRS.index(self.attr)
        x, y = cell.moved[i], cell.target[i]
        if self.kind == "x":
            return x == self.value
        if self.kind == "y":
            return y == self.value
        if self.kind == "same":
            return x == y
        if self.kind == "diff":
            return x != y
        if self.kind == "smaller":
            return SIZES.index(x) < SIZES.index(y)
        return SIZES.index(x) > SIZES.index(y)

    @property
    def reads_state(self) -> bool:
        return self.kind in _STATE_KINDS

    def describe(self) -> str:
        if self.kind in ("x", "y"):
            return f"{'moved' if self.kind == 'x' else 'target'} {self.attr} {self.value}"
        if self.kind in ("same", "diff"):
            return f"{'same' if self.kind == 'same' else 'different'} {self.attr}"
        if self.kind == "on":
            return f"target stands on {'the table' if self.value == 'table' else 'a block'}"
        if self.kind == "z":
            return f"block under target {self.attr} {self.value}"
        if self.kind == "level":
            return f"target at level {self.value} or higher"
        return f"moved {self.kind} than target"


_RANK = {"y": 0, "x": 1, "same": 2, "diff": 3, "smaller": 4, "larger": 5, "on": 6, "z": 7, "level": 8}


def candidate_literals(cells: Iterable[Cell], *, state: bool = True) -> list[Literal]:
    """Every literal true on at least one of ``cells``, in a fixed order (target, moved, relations,
    where the target stands: left out when ``state`` is false)."""
    lits: set[Literal] = set()
    for cell in cells:
        for i, attr in enumerate(ATTRS):
            lits.add(Literal("y", attr, cell.target[i]))
            lits.add(Literal("x", attr, cell.moved[i]))
            lits.add(Literal("same" if cell.moved[i] == cell.target[i] else "diff", attr))
        order = SIZES.index(cell.moved[2]) - SIZES.index(cell.target[2])
        if order:
            lits.add(Literal("smaller" if order < 0 else "larger", "size"))
        if state:
            lits.update(state_literals(cell))
    return sorted(lits, key=_literal_order)


def state_literals(cell: Cell) -> tuple[Literal, ...]:
    """The literals about where the target of ``cell`` stands (CONTRACT section 2b)."""
    if cell.support == "table":
        return (Literal("on", "support", "table"),)
    return (Literal("on", "support", "block"),
            *(Literal("z", attr, cell.support[i]) for i, attr in enumerate(ATTRS)),
            *(Literal("level", "level", str(k)) for k in range(3, min(cell.level, MAX_LEVEL) + 1)))


def _literal_order(lit: Literal) -> tuple:
    attr = ATTRS.index(lit.attr) if lit.attr in ATTRS else 0
    value = lit.value.zfill(3) if lit.kind == "level" else lit.value
    return (_RANK[lit.kind], attr, value)


@dataclass(frozen=True)
class Induced:
    """A learned conjunction, with the evidence behind it."""

    literals: tuple[Literal, ...]
    covered: tuple[Cell, ...]          # candidate cells it covers
    utility: float                     # summed utility of those cells
    failures: int                      # observed failures among covered cells
    blocked_by: str = "cell observed to succeed"  # what it covers none of (the blockers of ``induce``)

    def covers(self, cell: Cell) -> bool:
        return all(lit.holds(cell) for lit in self.literals)

    def rule(self, *, scenes: int, round_: int) -> Rule:
        cells = cell_labels(self.covered)
        comments = (
            f"learned in round {round_}: {' and '.join(l.describe() for l in self.literals)}",
            (f"utility {self.utility:+.1f} over {len(self.covered)} candidate cells; "
             f"support {self.failures} observed failures; covers no {self.blocked_by}; scenes {scenes}"),
            f"covers: {cells}",
        )
        return Rule(asp_rule(self.literals), origin="learned", comments=comments)


LAW_SOURCE = "a causal law is learned from where the failed puts its rule forbids ended; support: those failures"
RATE_SOURCE = "a success rate is learned from trial outcomes; support: the trials above"


def provenance(rule: Rule, source: str, scenes: int) -> Rule:
    """``rule`` (a causal law or a ``p_success`` rule) with a last comment line giving the provenance
    that ``Induced.rule`` gives an executability rule (CONTRACT 4: utility, support, scenes): no
    utility, as the utility table plays no part in it, ``source`` saying what it is learned from and
    what its support is, and the scenes learning saw."""
    return replace(rule, comments=(*rule.comments, f"utility none ({source}); scenes {scenes}"))


def cell_labels(cells: Sequence[Cell], shown: int = 6) -> str:
    """The first ``shown`` cells' labels, ``; ``-separated, `` ...`` when there are more (a rule's
    ``covers:`` comment)."""
    return "; ".join(c.label() for c in cells[:shown]) + (" ..." if len(cells) > shown else "")


def asp_rule(literals: Sequence[Literal]) -> str:
    """The executability rule ``-occurs(put(X,Y),I) :- ...`` in the contract's vocabulary."""
    return f"-occurs(put(X,Y),I) :- {', '.join(rule_body(literals))}."


def rule_body(literals: Sequence[Literal]) -> list[str]:
    """The body atoms of a rule over ``literals`` (X the moved block, Y the target, Z below Y), safe
    in clingo's sense and ending in ``step(I)``."""
    body = ["block(X)"]
    if all(lit.kind == "x" for lit in literals):  # nothing else binds Y to a block
        body.append("block(Y)")
    bound: set[str] = set()
    for lit in literals:
        if lit.kind == "x":
            body.append(f"block_{lit.attr}(X,{lit.value})")
        elif lit.kind == "y":
            body.append(f"block_{lit.attr}(Y,{lit.value})")
        elif lit.kind in _STATE_KINDS:
            continue  # written below, after what Y is
        else:
            v1, v2 = _VARS[lit.attr]
            if lit.attr not in bound:
                body += [f"block_{lit.attr}(X,{v1})", f"block_{lit.attr}(Y,{v2})"]
                bound.add(lit.attr)
            body.append({"same": f"{v1} = {v2}", "diff": f"{v1} != {v2}",
                         "smaller": f"smaller({v1},{v2})", "larger": f"smaller({v2},{v1})"}[lit.kind])
    state = [lit for lit in literals if lit.reads_state]
    if any(lit.kind == "on" and lit.value == "table" for lit in state):
        body.append("holds(on(Y,table),I)")
    elif state:
        body += ["holds(on(Y,Z),I)", "block(Z)"]
        body += [f"block_{lit.attr}(Z,{lit.value})" for lit in state if lit.kind == "z"]
        level = max((int(lit.value) for lit in state if lit.kind == "level"), default=2)
        chain = ["Z", *(f"W{k}" for k in range(1, level - 1))]
        for below, under in pairwise(chain):
            body += [f"holds(on({below},{under}),I)", f"block({under})"]
    body.append("step(I)")
    return body


def induce(candidates: Sequence[Cell], succeeded: Iterable[Cell], utility: Mapping[Cell, float],
           failures: Mapping[Cell, int], *, max_literals: int = 3,
           blocked_by: str = "cell observed to succeed", state: bool = True) -> list[Induced]:
    """Greedy cover of ``candidates`` by the most general conjunctions that cover no ``succeeded`` cell.

    ``succeeded`` are the blockers: the cells observed to succeed, or under the ``utility`` rule
    source the utility table's rows that are no candidates; ``blocked_by`` names them in the rules'
    comments; ``state`` false keeps to the attribute language (no literal about where Y stands).
    ``failures`` counts observed failures per cell (every cell physics saw fail,
    not only the candidates): between conjunctions that cover the same candidates
    with as few literals, the one that explains more observed failures wins, so
    "target is a triangle" beats "target is red" when blue triangles failed too.
    """
    failing = [c for c, n in failures.items() if n > 0 and c.target is not None]
    succeeded = [c for c in succeeded if c.target is not None]
    todo = [c for c in candidates if c.target is not None]
    if not todo:
        return []
    literals = candidate_literals(todo, state=state)
    # the succeeded cells each literal holds on: a conjunction covers a success iff their sets meet
    holds_on = {lit: frozenset(i for i, s in enumerate(succeeded) if lit.holds(s)) for lit in literals}
    options: list[tuple[Literal, ...]] = []
    for n in range(1, max_literals + 1):
        for combo in combinations(literals, n):
            if contradictory(combo):
                continue
            if frozenset.intersection(*(holds_on[lit] for lit in combo)):
                continue
            options.append(combo)

    # bit masks: the candidates (and observed failures) each conjunction holds on, computed once
    cells = list(dict.fromkeys(todo))
    bit = {c: 1 << i for i, c in enumerate(cells)}
    on_cells = {lit: sum(bit[c] for c in cells if lit.holds(c)) for lit in literals}
    on_failing = {lit: frozenset(i for i, c in enumerate(failing) if lit.holds(c)) for lit in literals}
    masks = []
    for combo in options:
        mask = on_cells[combo[0]]
        for lit in combo[1:]:
            mask &= on_cells[lit]
        if mask:
            masks.append((combo, mask, len(frozenset.intersection(*(on_failing[lit] for lit in combo)))))

    chosen: list[Induced] = []
    uncovered = set(todo)
    left = sum(bit.values())
    while uncovered:
        best_key, best = None, None
        for combo, mask, explained in masks:
            n = (mask & left).bit_count()
            if not n:
                continue
            head = (n, -len(combo), explained)
            if best_key is not None and head < best_key[:3]:
                continue
            # the utility sum in the order of ``uncovered``, as the key always summed it
            key = (*head, -sum(utility.get(c, 0.0) for c in uncovered if bit[c] & mask))
            if best_key is None or key > best_key:
                best_key, best = key, combo
        if best is None:
            break  # the rest cannot be covered without contradicting an observed success
        covered = tuple(sorted((c for c in todo if all(l.holds(c) for l in best)), key=Cell.sort_key))
        chosen.append(Induced(best, covered, sum(utility.get(c, 0.0) for c in covered),
                              sum(failures.get(c, 0) for c in covered), blocked_by))
        uncovered -= set(covered)
        left &= ~sum(bit[c] for c in set(covered))
    return _drop_subsumed(chosen)


def contradictory(combo: Sequence[Literal]) -> bool:
    """True when the conjunction can hold on no cell (or repeats itself through a relation)."""
    state = [l for l in combo if l.reads_state]
    if len(state) > 1:
        kinds = {l.kind for l in state}
        if "on" in kinds or sum(l.kind == "level" for l in state) > 1:
            return True  # on table against anything else below Y; on block is implied by the others
        if len({l.attr for l in state if l.kind == "z"}) < sum(l.kind == "z" for l in state):
            return True  # two values of one attribute of Z
    for attr in ATTRS:
        xs = {l.value for l in combo if l.kind == "x" and l.attr == attr}
        ys = {l.value for l in combo if l.kind == "y" and l.attr == attr}
        rel = {l.kind for l in combo if l.attr == attr and l.kind not in ("x", "y") and not l.reads_state}
        if len(xs) > 1 or len(ys) > 1:
            return True
        if "same" in rel and (rel - {"same"}):
            return True
        if rel and xs and ys:
            return True  # the relation is implied by (or contradicts) the two values: not more general
        if "smaller" in rel and "larger" in rel:
            return True
    return False


def _drop_subsumed(rules: list[Induced]) -> list[Induced]:
    """Drop a rule whose literals include all of another rule's literals (it is less general)."""
    kept = []
    for rule in rules:
        if any(other is not rule and set(other.literals) <= set(rule.literals) for other in rules):
            continue
        kept.append(rule)
    return kept
