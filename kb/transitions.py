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

What kind a rule is (executability rule, causal law, outcome probability) is
``kb.rule_kinds``' answer, which validates the rule first (``kb.rules.validate_rules``: no
directive reaches clingo).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import clingo

from kb.program import encoding, scene_facts
from kb.solving import Externals
from kb.types import TABLE, Action, Block, Rule, State

_Query = tuple[State, Action]


def _as_rule(rule: Rule | str) -> Rule:
    return rule if isinstance(rule, Rule) else Rule(rule)


def rule_text(rule: Rule | str) -> str:
    return _as_rule(rule).text


def _one_statement(text: str) -> bool:
    """Whether clingo reads ``text`` as one statement at most (besides the implicit ``#program base.``):
    a law with a directive after it is no causal law. Text clingo cannot parse is left to the rule
    checks to report."""
    from clingo import ast

    statements: list = []
    try:
        ast.parse_string(text, statements.append, logger=lambda code, message: None)
    except RuntimeError:
        return True
    return len(statements) <= 2


class TransitionJudge:
    """Which puts the executability rules of ``rules`` alone (not the domain's own conditions) forbid
    in a state: ``forbids(state, put)`` is true when they derive ``-occurs(put(x,y),0)`` with the
    state at step 0.

    One knowledge base (one ground step-zero program, built on the first question), one
    propagation-only solve per distinct state (its cache answers the other puts of the state).
    """

    def __init__(self, blocks: Sequence[Block], rules: Iterable[Rule | str]) -> None:
        from kb.rule_kinds import split_rules

        self._blocks = tuple(blocks)
        self._rules = split_rules(_as_rule(r) for r in rules)[0]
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
            _check_law(text)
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
        self._state = Externals(self._ctl, _Symbols("kb_init"))
        self._put = Externals(self._ctl, _Symbols("kb_try"))

    def landing(self, state: State, action: Action) -> tuple[str, ...]:
        """The locations the laws derive for the moved block (sorted; empty: no law applies)."""
        if not self._laws:
            return ()
        if self._ctl is None:
            self._ground()
        self._state.switch(state.on)
        self._put.switch([(action.block, action.target)])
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


class _Symbols(dict):
    """The external ``name(a,b)`` of a key ``(a, b)``, as a symbol: clingo ignores one the program
    does not hold (``landing`` is asked of any put, a block onto itself too)."""

    def __init__(self, name: str) -> None:
        super().__init__()
        self._name = name

    def __missing__(self, key: tuple[str, str]) -> clingo.Symbol:
        return clingo.Function(self._name, [clingo.Function(part) for part in key])


def predicted_outcomes(blocks: Sequence[Block], causal_laws: Iterable[Rule | str],
                       queries: Iterable[_Query]) -> list[State | None]:
    """``OutcomePredictor(blocks, causal_laws).predict`` for every ``(state, put)`` of ``queries``."""
    predictor = OutcomePredictor(blocks, causal_laws)
    return [predictor.predict(state, action) for state, action in queries]


def _check_law(text: str) -> None:
    """Refuse ``text`` unless it is one causal law: ``ValueError`` for text with another head or more
    than one statement, else the ``InputError`` of ``kb.rules.validate_rules`` for a law it refuses
    (``kb.rule_kinds.is_law`` validates the rule before it reads its kind)."""
    from kb.rule_kinds import is_law

    rule = Rule(text, origin="learned")
    if not (rule.is_law and _one_statement(text) and is_law(rule)):
        raise ValueError(f"not a causal law (head holds(on(X,L),I+1)): {text}")
