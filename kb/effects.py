"""What a put does beyond whether it may be made: the knowledge base's outcome and rate programs.

``OutcomeProgram`` holds the causal laws (CONTRACT section 2c) at one step with ``predict.lp``:
where a put leaves its block (``KnowledgeBase.predict``; ``free_for`` says whether the block can
rest there). ``RateProgram`` holds the outcome probabilities (CONTRACT section 2d) at step 0: the
success rate of every put they speak of in a state (``KnowledgeBase.success_rate``). Each is ground
once per rule set when first asked; the state (and the put) are switched in through externals, and
a query is one propagation-only solve.
"""

from __future__ import annotations

import clingo

from kb.program import encoding, laws_part, rates_part, scene_facts
from kb.solving import CLINGO_ARGS, Externals, external_literals, location_pairs
from kb.types import TABLE, Action, Block, Rule, State


class OutcomeProgram:
    """The causal laws at one step, ground once; the state and the put are switched through externals."""

    def __init__(self, blocks: tuple[Block, ...], laws: tuple[Rule, ...]) -> None:
        names = [b.name for b in blocks]
        text = scene_facts(blocks) + encoding("domain") + encoding("sizes") + encoding("predict") + laws_part(laws)
        self._ctl = clingo.Control(CLINGO_ARGS)
        self._ctl.add("base", [], text)
        self._ctl.ground([("base", []), ("predict", []), ("laws", [clingo.Number(1)])])
        self._state = Externals(self._ctl, external_literals(self._ctl, "init", location_pairs(names)))
        self._put = Externals(self._ctl, external_literals(self._ctl, "kb_put", location_pairs(names)))

    def landing(self, state: State, action: Action) -> list[str]:
        """Where the laws say ``action`` leaves its block, sorted (empty: no law fires)."""
        self._state.switch(state.on)
        self._put.switch([(action.block, action.target)])
        found: set[str] = set()

        def on_model(model: clingo.Model) -> None:
            for sym in model.symbols(shown=True):
                if sym.name == "kb_effect" and str(sym.arguments[0]) == action.block:
                    found.add(str(sym.arguments[1]))

        # stratified (laws read only step 0, which the externals fix): one answer set, by propagation
        self._ctl.solve(on_model=on_model)
        return sorted(found)


def free_for(state: State, block: str, location: str) -> bool:
    """Whether ``block`` can rest on ``location`` after moving: the table, or a block other than itself
    that carries nothing but ``block``."""
    if location == TABLE:
        return True
    if location == block or location not in state.blocks:
        return False
    return all(b == block for b, loc in state.on if loc == location)


class RateProgram:
    """The outcome probabilities at step 0, ground once; the state is switched through externals."""

    def __init__(self, blocks: tuple[Block, ...], rates: tuple[Rule, ...]) -> None:
        names = [b.name for b in blocks]
        text = (scene_facts(blocks) + encoding("domain") + encoding("sizes") + encoding("legal")
                + encoding("reliability") + rates_part(rates) + "#program base.\n#show kb_low/3.\n")
        self._ctl = clingo.Control(CLINGO_ARGS)
        self._ctl.add("base", [], text)
        zero = [clingo.Number(0)]
        self._ctl.ground([("base", []), ("state_externals", []), ("state", zero), ("rates", zero)])
        self._state = Externals(self._ctl, external_literals(self._ctl, "init", location_pairs(names)))

    def query(self, state: State) -> dict[tuple[str, str], int]:
        """The rate of every put some outcome probability speaks of in ``state``, by (block, location)."""
        self._state.switch(state.on)
        found: dict[tuple[str, str], int] = {}

        def on_model(model: clingo.Model) -> None:
            for sym in model.symbols(shown=True):
                if sym.name == "kb_low" and sym.arguments[0].name == "put":
                    put = sym.arguments[0].arguments
                    found[(str(put[0]), str(put[1]))] = sym.arguments[1].number

        # stratified (the rates read only step 0, which the externals fix): one answer set, by propagation
        self._ctl.solve(on_model=on_model)
        return found
