"""Causal laws from the outcomes of failed puts (CONTRACT section 2c): where a put leaves the block.

An executability rule says *that* a put fails; physics also showed *how*: where the moved block
ended. ``learn_laws`` turns each learned executability rule into the causal law that predicts it,
from the failures the rule covers (every failed put physics observed that the rule forbids, judged
by the put's cell with where its target stood, ``kb.cells.forbidden_cells``):

* the failures' *roles* (``learner.outcomes.failure_role``) agree: one law with the rule's body and
  the head of that role,

  - ``table``:   ``holds(on(X,table),I+1) :- occurs(put(X,Y),I), <body>.``
  - ``support``: ``holds(on(X,L),I+1) :- occurs(put(X,Y),I), holds(on(Y,L),I), <body>.`` (X ends
    where the target stands)
  - ``origin``:  ``holds(on(X,L),I+1) :- occurs(put(X,Y),I), holds(on(X,L),I), <body>.`` (X stays);

* they disagree: each role whose failures one literal of the rule language tells apart from all the
  rule's other failures gets its own law, the rule's body plus that literal. The literals tried, in
  this order: where the target stands (``holds(on(Y,table),I)``, or on a block), then the
  attributes of Y, of X, and their relations (``learner.induction.candidate_literals``). A role no
  single literal separates gets no law, nor do failures that ended elsewhere (role None: another
  block moved, or the block ended somewhere no role names);
* no literal tells any role apart so, but one role holds more than half of the rule's failures: the
  law of that role with the rule's body, the likeliest outcome. Without a law the KB predicts the intended
  effect, which the rule says does not happen (stability: a block put on a ball ends on the table
  7 times in 11, the other 4 knock the ball off its block too; without this law, outcome accuracy
  was null on seeds 1 and 3). With no majority (an even split) there is no law.

A law needs ``min_support`` observed failures. Its ``%`` comments give the rule it explains and its
evidence, as learned executability rules have theirs. Since a law has its rule's body (plus at most
two literals), the rule forbids every put the law speaks of: the law is *dormant* for planning
(``kb.rule_kinds.dormant``), which keeps planning as fast and complete as without it, and it predicts
(``KnowledgeBase.predict``) what a forbidden put would do, which is what outcome scoring asks.

Inputs, from either learner (adapters below): ``failures_from_model`` reads the relational
learner's ``OutcomeModel`` (one example put per abstract transition, its failures by role);
``failures_from_memory`` reads the tabular ``TransitionMemory`` (every concrete put, the role of
its latest failure).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass

from kb.cells import forbidden_cells
from kb.errors import InputError
from kb.rule_kinds import executability_parts, variables_of
from kb.rules import parse_rules
from kb.types import TABLE, Action, Block, Cell, Rule, State
from learner.induction import Literal, candidate_literals
from learner.memory import TransitionMemory, blocks_of
from learner.outcomes import OutcomeModel, failure_role

ROLES = ("table", "support", "origin")
ENDING = {"table": "on the table", "support": "where the target stood", "origin": "back where the block was",
          None: "elsewhere"}


@dataclass(frozen=True)
class Failure:
    """Failed puts physics observed: one concrete put (``action`` in ``state`` among ``blocks``), where
    the moved block ended (``role``: ``table``, ``support``, ``origin``, or None for anywhere else or
    when other blocks moved too) and how many physics trials failed so."""

    blocks: tuple[Block, ...]
    state: State
    action: Action
    role: str | None
    count: int = 1


# --- adapters ---------------------------------------------------------------------------------


def failures_from_model(model: OutcomeModel) -> list[Failure]:
    """The relational learner's failures: per abstract transition with failures onto a block, its
    example put with each role's failure count (``Evidence.roles``)."""
    found: list[Failure] = []
    for features, evidence in model.items():
        if features.target is None or evidence.failures == 0 or evidence.example is None:
            continue
        blocks, state, action = evidence.example
        for role, count in sorted(evidence.roles.items(), key=lambda item: str(item[0])):
            if count > 0:
                found.append(Failure(tuple(blocks), state, action, role, count))
    return found


def failures_from_memory(memory: TransitionMemory) -> list[Failure]:
    """The tabular learner's failures: every concrete put onto a block that failed in physics, with the
    role of its latest failure (the memory keeps that one only) for all its failed trials."""
    found: list[Failure] = []
    for (sig, state, action), record in memory.items():
        if action.target == TABLE or record.failures == 0 or record.last_failure is None:
            continue
        blocks = blocks_of(sig)
        role = failure_role(state, action, record.last_failure.next_state)
        found.append(Failure(blocks, state, action, role, record.failures))
    return found


# --- learning ---------------------------------------------------------------------------------


def learn_laws(failures: Iterable[Failure], rules: Iterable[Rule], *, min_support: int = 1) -> list[Rule]:
    """The causal laws (``Rule``, origin ``learned``) of the executability ``rules`` from the observed
    ``failures``, in the order of the rules (see the module docstring). Causal laws among ``rules``,
    and rules with a constant in their put, are passed over."""
    failures = [f for f in failures if f.action.target != TABLE and f.count > 0]
    min_support = max(1, int(min_support))
    judge = _Coverage(failures)
    laws: list[Rule] = []
    seen: set[str] = set()
    for rule in rules:
        parts = executability_parts(rule)
        if parts is None:
            continue
        covered = judge.covered(rule)
        for law in _laws_for(rule, parts, covered, min_support):
            if law is not None and law.text not in seen:
                seen.add(law.text)
                laws.append(law)
    return laws


class _Coverage:
    """The failed puts a rule forbids, judged by their cells with where the target stood
    (``kb.cells.forbidden_cells``: one solve per rule for every failure). A learned rule reads only
    what a cell says (the attributes of X and Y, what Y stands on, its level), so that is its verdict
    in the put's own state; tabular memories hold thousands of concrete failures."""

    def __init__(self, failures: list[Failure]) -> None:
        self.failures = failures
        cells = [Cell.of(f.action, {b.name: b for b in f.blocks}, f.state) for f in failures]
        self.cells = list(dict.fromkeys(cells))
        index = {cell: i for i, cell in enumerate(self.cells)}
        self.of = [index[c] for c in cells]

    def covered(self, rule: Rule) -> list[Failure]:
        try:
            forbidden = forbidden_cells([rule], self.cells)
        except (InputError, ValueError):  # a rule outside what cells can judge: no evidence
            return []
        return [f for f, i in zip(self.failures, self.of) if i in forbidden]


def _laws_for(rule: Rule, parts: tuple[str, str, str, tuple[str, ...]], covered: list[Failure],
              min_support: int) -> Iterator[Rule | None]:
    by_role: dict[str | None, int] = {}
    for f in covered:
        by_role[f.role] = by_role.get(f.role, 0) + f.count
    total = sum(by_role.values())
    if not covered:
        return
    if len(by_role) == 1 and None not in by_role:
        (role,) = by_role
        if total >= min_support:
            yield _law(rule, parts, role, None, covered, f"support {_failures(total)} "
                       f"({_puts(covered)}), all ending {ENDING[role]}")
        return
    fresh = _Fresh(variables_of(rule))
    found = False
    for role in ROLES:
        mine = [f for f in covered if f.role == role]
        if sum(f.count for f in mine) < min_support:
            continue
        others = [f for f in covered if f.role != role]
        literal = _separating(mine, others)
        if literal is None:
            continue
        found = True
        yield _law(rule, parts, role, (literal, fresh), mine,
                   f"support {_failures(sum(f.count for f in mine))} ({_puts(mine)}) where "
                   f"{_describe(literal)}, all ending {ENDING[role]}; the rule's other failures: {_rest(by_role, role)}")
    if found:
        return
    # no literal tells the roles apart: the role most failures ended in, when more than half did, is the
    # likeliest outcome (the intended effect, which the KB predicts without a law, is none: the rule forbids it)
    role, n = max(((r, k) for r, k in by_role.items() if r is not None), key=lambda i: (i[1], i[0]), default=(None, 0))
    if role is not None and 2 * n > total and n >= min_support:
        mine = [f for f in covered if f.role == role]
        yield _law(rule, parts, role, None, mine,
                   f"support {n} of the rule's {_failures(total)} ({_puts(mine)}), ending {ENDING[role]}; "
                   f"no literal tells them from the others: {_rest(by_role, role)}")


def _rest(by_role: dict[str | None, int], role: str) -> str:
    return ", ".join(f"{n} {ENDING[r]}" for r, n in sorted(by_role.items(), key=lambda i: str(i[0])) if r != role)


def _failures(n: int) -> str:
    return f"{n} observed failure{'s' if n != 1 else ''}"


def _puts(failures: Sequence[Failure]) -> str:
    n = len({(tuple(sorted(f.blocks)), f.state, f.action) for f in failures})
    return f"{n} put{'s' if n != 1 else ''}"


# A literal that tells failures apart: one of learner.induction's, or where the target stands.
Split = Literal | tuple[str, str]
SUPPORT_TABLE, SUPPORT_BLOCK = ("support", "table"), ("support", "block")


def _cell(f: Failure) -> Cell:
    attrs = {b.name: b.attrs for b in f.blocks}
    return Cell(attrs[f.action.block], attrs[f.action.target])


def _support(f: Failure) -> tuple[str, str]:
    return SUPPORT_TABLE if f.state.location(f.action.target) == TABLE else SUPPORT_BLOCK


def _holds(literal: Split, f: Failure) -> bool:
    if isinstance(literal, Literal):
        return literal.holds(_cell(f))
    return _support(f) == literal


def _separating(mine: list[Failure], others: list[Failure]) -> Split | None:
    """The first literal true of every failure in ``mine`` and of none in ``others``."""
    options: list[Split] = [SUPPORT_TABLE, SUPPORT_BLOCK, *candidate_literals([_cell(f) for f in mine])]
    for literal in options:
        if all(_holds(literal, f) for f in mine) and not any(_holds(literal, f) for f in others):
            return literal
    return None


def _describe(literal: Split) -> str:
    if isinstance(literal, Literal):
        return literal.describe()
    return "the target stands on the table" if literal == SUPPORT_TABLE else "the target stands on a block"


class _Fresh:
    """Variable names the rule does not use."""

    def __init__(self, used: Iterable[str]) -> None:
        self._used = set(used)

    def __call__(self, stem: str) -> str:
        name, n = stem, 0
        while name in self._used:
            n += 1
            name = f"{stem}{n}"
        self._used.add(name)
        return name


def _literal_text(literal: Split, x: str, y: str, i: str, fresh: _Fresh) -> str:
    if not isinstance(literal, Literal):
        if literal == SUPPORT_TABLE:
            return f"holds(on({y},table),{i})"
        below = fresh("B")
        return f"holds(on({y},{below}),{i}), block({below})"
    if literal.kind in ("x", "y"):
        return f"block_{literal.attr}({x if literal.kind == 'x' else y},{literal.value})"
    v1, v2 = fresh("V"), fresh("V")
    test = {"same": f"{v1} = {v2}", "diff": f"{v1} != {v2}", "smaller": f"smaller({v1},{v2})",
            "larger": f"smaller({v2},{v1})"}[literal.kind]
    return f"block_{literal.attr}({x},{v1}), block_{literal.attr}({y},{v2}), {test}"


def law_text(parts: tuple[str, str, str, tuple[str, ...]], role: str, extra: str = "",
             used: Iterable[str] = ()) -> str:
    """The causal law of ``role`` over an executability rule's parts (``kb.rule_kinds.executability_parts``),
    with ``extra`` body literals placed before the rule's body."""
    x, y, i, body = parts
    head, bind = "table", ""
    if role != "table":
        where = _Fresh([*used, x, y, i])("L")
        head = where
        bind = f"holds(on({y if role == 'support' else x},{where}),{i}), "
    extra = f"{extra}, " if extra else ""
    return f"holds(on({x},{head}),{i}+1) :- occurs(put({x},{y}),{i}), {bind}{extra}{', '.join(body)}."


def _law(rule: Rule, parts, role: str, split: tuple[Split, _Fresh] | None, covered: Sequence[Failure],
         evidence: str) -> Rule | None:
    """The law, or None when its text is no valid law (a rule body that reads the state at a step
    other than its put's: a law may not)."""
    x, y, i, _body = parts
    used = set(variables_of(rule))
    extra = ""
    if split is not None:
        literal, fresh = split
        extra = _literal_text(literal, x, y, i, fresh)
        used |= fresh._used
    text = law_text(parts, role, extra, used)
    try:
        (law,) = parse_rules(text, source="learned", origin="learned")  # validated as any rule file's laws
    except InputError:
        return None
    examples = "; ".join(sorted({f"{f.action} in {f.state}" for f in covered})[:2])
    comments = (f"causal law: where a put ends that this rule forbids: {rule.text}",
                evidence,
                f"e.g. {examples}")
    return Rule(law.text, origin="learned", comments=comments)
