"""The knowledge base's step-zero program: which puts are legal in a state, and which the rules forbid.

The program (``domain.lp`` part ``state(0)``, the executability rules, ``legal.lp``) is ground
once per rule set (``StepZero``); a state is switched in by assigning the ``init(B,L)``
externals that changed since the previous query, so a query is one propagation-only solve (the
program is stratified: rules derive only ``-occurs``, and their bodies read only domain
predicates). ``KnowledgeBase`` checks states in Python first (one place per block, no cycles), so
the reality checks of ``valid(0)`` with their recursive ``above`` are left out here (they tripled
the query time), and so is the state constraint, which only inertia reads (a seventh of the query
time at 14 blocks). ``legal_actions_one_shot`` is the same question with a fresh ``Control`` per
call, the baseline the benchmark compares with.
"""

from __future__ import annotations

from collections.abc import Iterable

import clingo

from kb.program import encoding, rules_part, scene_facts, validated
from kb.solving import CLINGO_ARGS, Externals, external_literals, location_pairs
from kb.types import Action, Block, Rule, State

# A step-zero answer: the legal puts (sorted), then the ranks (in StepZero.actions) of the
# legal puts and of the puts the rules alone forbid.
Answer = tuple[tuple[Action, ...], frozenset[int], frozenset[int]]


def legal_actions_one_shot(blocks: Iterable[Block], rules: Iterable[Rule], state: State) -> list[Action]:
    """``legal_actions`` with a fresh ``Control`` per call: the baseline the benchmark compares with."""
    blocks = tuple(blocks)
    rules = validated(rules)
    text = (scene_facts(blocks) + encoding("domain") + encoding("sizes") + encoding("legal")
            + rules_part(rules) + "#program base.\n"
            + "".join(f"init({b},{loc}).\n" for b, loc in state.on))
    ctl = clingo.Control(CLINGO_ARGS)
    ctl.add("base", [], text)
    zero = [clingo.Number(0)]
    ctl.ground([("base", []), ("state", zero), ("rules", zero), ("legal", zero)])
    found: list[Action] = []

    def on_model(model: clingo.Model) -> None:
        for sym in model.symbols(shown=True):
            if sym.name == "legal":
                found.append(Action(str(sym.arguments[0]), str(sym.arguments[1])))

    ctl.solve(on_model=on_model)
    return sorted(found)


class StepZero:
    """The step-zero program, ground once; states are switched through ``init/2`` externals."""

    def __init__(self, blocks: tuple[Block, ...], rules: tuple[Rule, ...]) -> None:
        names = [b.name for b in blocks]
        text = scene_facts(blocks) + encoding("domain") + encoding("sizes") + encoding("legal") + rules_part(rules)
        self._ctl = clingo.Control(CLINGO_ARGS)
        self._ctl.add("base", [], text)
        zero = [clingo.Number(0)]
        self._ctl.ground([("base", []), ("state_externals", []), ("state", zero), ("rules", zero), ("legal", zero)])
        init = external_literals(self._ctl, "init", location_pairs(names))
        self._state = Externals(self._ctl, init)
        # Every put B != L, sorted, and its rank there: answers carry ranks (ints hash in C, an
        # Action's dataclass hash runs Python code, a tenth of a query with a hundred of them).
        self.actions = sorted(Action(b, loc) for b, loc in init)
        self.rank = {action: rank for rank, action in enumerate(self.actions)}
        # The shown atoms by the integer behind each clingo Symbol (hashing a Symbol calls into
        # clingo twice per lookup, a third of a query's time): (legal, else ruled out; rank).
        self._shown: dict[int, tuple[bool, int]] = {}
        for rank, action in enumerate(self.actions):
            args = [clingo.Function(action.block), clingo.Function(action.target)]
            self._shown[_symbol_key(clingo.Function("legal", args))] = (True, rank)
            ruled = clingo.Function("kb_ruled_out", [clingo.Function("put", args), clingo.Number(0)])
            self._shown[_symbol_key(ruled)] = (False, rank)
        self._legal: list[int] = []
        self._ruled: list[int] = []

    def _on_model(self, model: clingo.Model) -> None:
        shown, legal, ruled = self._shown, self._legal, self._ruled
        for sym in model.symbols(shown=True):
            entry = shown.get(_symbol_key(sym))  # None: a rule's put(B,B), never legal anyway
            if entry is not None:
                (legal if entry[0] else ruled).append(entry[1])

    def _solve(self, state: State) -> bool:
        self._state.switch(state.on)
        self._legal, self._ruled = [], []
        # Propagation only (stratified program, one answer set at most): a plain solve is safe.
        result = self._ctl.solve(on_model=self._on_model)
        return bool(result.satisfiable)

    def consistent(self, state: State) -> bool:
        return self._solve(state)

    def query(self, state: State) -> Answer:
        if not self._solve(state):
            return (), frozenset(), frozenset()
        legal = frozenset(self._legal)
        return tuple(self.actions[rank] for rank in sorted(legal)), legal, frozenset(self._ruled)


def _symbol_key(symbol: clingo.Symbol) -> int:
    """The integer a clingo ``Symbol`` wraps (equal symbols, equal integers, within one process).

    A private attribute of clingo's Python API (``Symbol.__slots__ == ("_rep",)`` since 5.5);
    the legal-action tests compare every answer with a fresh ``Control``'s, so a change shows.
    """
    return symbol._rep
