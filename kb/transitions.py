"""What rules say about transitions (CONTRACT sections 6b and 6c): which puts they forbid in a
state, and where they predict a put leaves the moved block.

A *transition* is a put ``put(x,y)`` in a state. Two questions, both answered by clingo:

* ``forbidden_transitions``: does R, with the state at step 0, derive ``-occurs(put(x,y),0)``?
  The knowledge base's step-zero program answers it (``KnowledgeBase.rules_forbid``: ground
  once per block set, one propagation-only solve per state for every put in it), over the
  executability rules of R alone (its causal laws say nothing about executability);
* ``predicted_outcomes``: the causal laws of R (heads ``holds(on(X,L),I+1)``, CONTRACT 2c),
  read by their heads alone as outside checks read them: with the state at step 0 and
  ``occurs(put(x,y),0)`` as facts, the atoms ``holds(on(x,L),1)`` they derive are the
  predicted location; with none, the intended ``on(x,y)``. The predicted state is the state
  with x moved there. One ground program per block set (the state and the put are externals),
  one solve per transition. Several different locations derived for x is no single
  prediction (``None``).

The causal laws are checked here for their form (one plain rule each, head
``holds(on(_,_),_)``, body literals over atoms and comparisons: no directive reaches clingo),
then by ``kb.rules.validate_rules`` as any rule is.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from functools import cache

import clingo

from kb.program import encoding, scene_facts
from kb.types import TABLE, Action, Block, Rule, State

_Query = tuple[State, Action]


def rule_text(rule: Rule | str) -> str:
    return rule.text if isinstance(rule, Rule) else Rule(rule).text


@cache
def _head_kind(text: str) -> str:
    """``executability`` (head ``-occurs(...)``), ``causal`` (head ``holds(...)``) or ``other``."""
    from clingo import ast

    statements: list = []
    try:
        ast.parse_string(text, statements.append)
    except RuntimeError:
        return "other"
    rules = [s for s in statements if s.ast_type == ast.ASTType.Rule]
    if len(rules) != 1 or len(statements) != 2:  # the implicit '#program base.' and the rule
        return "other"
    head = rules[0].head
    if head.ast_type != ast.ASTType.Literal or head.atom.ast_type != ast.ASTType.SymbolicAtom:
        return "other"
    symbol = head.atom.symbol
    if (symbol.ast_type == ast.ASTType.UnaryOperation and symbol.operator_type == ast.UnaryOperator.Minus
            and symbol.argument.ast_type == ast.ASTType.Function and symbol.argument.name == "occurs"):
        return "executability"
    if (head.sign == ast.Sign.NoSign and symbol.ast_type == ast.ASTType.Function and symbol.name == "holds"
            and len(symbol.arguments) == 2 and symbol.arguments[0].ast_type == ast.ASTType.Function
            and symbol.arguments[0].name == "on" and len(symbol.arguments[0].arguments) == 2
            and all(_plain_literal(lit) for lit in rules[0].body)):
        return "causal"
    return "other"


def _plain_literal(literal) -> bool:
    from clingo import ast

    return (literal.ast_type == ast.ASTType.Literal
            and literal.atom.ast_type in (ast.ASTType.SymbolicAtom, ast.ASTType.Comparison))


def is_causal_law(rule: Rule | str) -> bool:
    """Whether ``rule`` is a causal law of CONTRACT 2c (head ``holds(on(X,L),I+1)``)."""
    return _head_kind(rule_text(rule)) == "causal"


def split_rules(rules: Iterable[Rule | str]) -> tuple[list[Rule], list[str]]:
    """The executability rules (as ``Rule``) and the causal laws (as text) of ``rules``. Rules with
    other heads (outcome probabilities, CONTRACT 2d) say nothing about either and are left out."""
    executability: list[Rule] = []
    causal: list[str] = []
    for rule in rules:
        text = rule_text(rule)
        kind = _head_kind(text)
        if kind == "executability":
            executability.append(rule if isinstance(rule, Rule) else Rule(text))
        elif kind == "causal":
            causal.append(text)
    return executability, causal


class TransitionJudge:
    """Which puts the executability rules of ``rules`` alone (not the domain's own conditions) forbid
    in a state: ``forbids(state, put)`` is true when they derive ``-occurs(put(x,y),0)`` with the
    state at step 0.

    One knowledge base (one ground step-zero program, built on the first question), one
    propagation-only solve per distinct state (its cache answers the other puts of the state).
    """

    def __init__(self, blocks: Sequence[Block], rules: Iterable[Rule | str]) -> None:
        self._blocks = tuple(blocks)
        self._rules = split_rules(rules)[0]
        self._kb = None

    def forbids(self, state: State, action: Action) -> bool:
        if not self._rules:
            return False
        if self._kb is None:
            from kb.knowledge_base import KnowledgeBase

            self._kb = KnowledgeBase(self._blocks, self._rules)
        return self._kb.rules_forbid(action, state)


def forbidden_transitions(blocks: Sequence[Block], rules: Iterable[Rule | str],
                          queries: Iterable[_Query]) -> list[bool]:
    """``TransitionJudge(blocks, rules).forbids`` for every ``(state, put)`` of ``queries``."""
    judge = TransitionJudge(blocks, rules)
    return [judge.forbids(state, action) for state, action in queries]


class OutcomePredictor:
    """The predicted outcome of puts among ``blocks`` under ``causal_laws`` (rule texts), CONTRACT 2c.

    Ground once; every ``predict`` switches the state and the put through externals and solves.
    """

    def __init__(self, blocks: Sequence[Block], causal_laws: Iterable[Rule | str]) -> None:
        self._blocks = tuple(blocks)
        self._names = tuple(b.name for b in self._blocks)
        self._laws = tuple(dict.fromkeys(rule_text(r) for r in causal_laws))
        for text in self._laws:
            if _head_kind(text) != "causal":
                raise ValueError(f"not a causal law (head holds(on(X,L),I+1)): {text}")
            _check_vocabulary(text)
        self._ctl: clingo.Control | None = None

    @property
    def laws(self) -> tuple[str, ...]:
        return self._laws

    def _ground(self) -> None:
        text = [scene_facts(self._blocks), encoding("sizes"), "#program base.\n",
                "loc(table). loc(B) :- block(B). step(0).\n",
                "#external kb_init(B,L) : block(B), loc(L), B != L.\n",
                "holds(on(B,L),0) :- kb_init(B,L).\n",
                "#external kb_try(B,L) : block(B), loc(L), B != L.\n",
                "occurs(put(B,L),0) :- kb_try(B,L).\n",
                "kb_landed(B,L) :- holds(on(B,L),1).\n",
                "#show kb_landed/2.\n",
                *(law + "\n" for law in self._laws)]
        self._ctl = clingo.Control(["--warn=none"])
        self._ctl.add("base", [], "".join(text))
        self._ctl.ground([("base", [])])
        self._on: set[tuple[str, str]] = set()
        self._try: tuple[str, str] | None = None

    def _external(self, name: str, block: str, loc: str, value: bool) -> None:
        assert self._ctl is not None
        self._ctl.assign_external(clingo.Function(name, [clingo.Function(block), clingo.Function(loc)]), value)

    def landing(self, state: State, action: Action) -> tuple[str, ...]:
        """The locations the laws derive for the moved block (sorted; empty: no law applies)."""
        if not self._laws:
            return ()
        if self._ctl is None:
            self._ground()
        want = set(state.on)
        for b, loc in self._on - want:
            self._external("kb_init", b, loc, False)
        for b, loc in want - self._on:
            self._external("kb_init", b, loc, True)
        self._on = want
        key = (action.block, action.target)
        if self._try != key:
            if self._try is not None:
                self._external("kb_try", *self._try, False)
            self._external("kb_try", *key, True)
            self._try = key
        found: list[str] = []

        def on_model(model: clingo.Model) -> None:
            for sym in model.symbols(shown=True):
                if str(sym.arguments[0]) == action.block:
                    found.append(str(sym.arguments[1]))

        assert self._ctl is not None
        self._ctl.solve(on_model=on_model)
        return tuple(sorted(set(found)))

    def predict(self, state: State, action: Action) -> State | None:
        """The predicted state after ``action`` in ``state``; ``None`` when the laws derive several
        locations for the moved block (no single prediction) or one that no state can hold."""
        if action.block not in self._names or (action.target != TABLE and action.target not in self._names):
            raise ValueError(f"{action}: not a put among these blocks")
        places = self.landing(state, action)
        if not places:
            return state.apply(action)
        if len(places) > 1:
            return None
        where = places[0]
        if where == action.block or (where != TABLE and where not in self._names):
            return None
        mapping = state.as_dict()
        mapping[action.block] = where
        if where != TABLE and any(b != action.block and loc == where for b, loc in mapping.items()):
            return None  # onto a block that carries another: no state
        return State.from_mapping(mapping)


def predicted_outcomes(blocks: Sequence[Block], causal_laws: Iterable[Rule | str],
                       queries: Iterable[_Query]) -> list[State | None]:
    """``OutcomePredictor(blocks, causal_laws).predict`` for every ``(state, put)`` of ``queries``."""
    predictor = OutcomePredictor(blocks, causal_laws)
    return [predictor.predict(state, action) for state, action in queries]


def _check_vocabulary(text: str) -> None:
    """``kb.rules.validate_rules``'s checks of the law, which raise its ``InputError``."""
    from kb.rules import validate_rules

    validate_rules([Rule(text, origin="learned")])
