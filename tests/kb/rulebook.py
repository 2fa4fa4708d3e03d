"""Rules used across the kb tests, each with an independent Python reading."""

from __future__ import annotations

import numpy as np
import pytest

from kb.errors import InputError
from kb.rules import parse_rules
from kb.types import SIZES, TABLE, Action, Block, Rule, State

TRIANGLE = "-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."
BIGGER_ON_SMALLER = ("-occurs(put(X,Y),I) :- block(X), block(Y), block_size(X,Z1), block_size(Y,Z2), "
                     "smaller(Z2,Z1), step(I).")
OFF_BLUE = "-occurs(put(X,Y),I) :- block(X), loc(Y), holds(on(X,Z),I), block_color(Z,blue), step(I)."
EARLY_TABLE = "-occurs(put(X,table),I) :- block(X), step(I), I < 2."
RED_OFF_TABLE = "-occurs(put(X,Y),I) :- block_color(X,red), loc(Y), not block(Y), step(I)."


def rules(*texts: str) -> list[Rule]:
    return [r for text in texts for r in parse_rules(text, source="test")]


def one(text: str) -> Rule:
    """The one rule of ``text``."""
    (rule,) = parse_rules(text, source="test")
    return rule


def refuse(text: str, **kw) -> InputError:
    """The error ``parse_rules`` refuses ``text`` with, read as the file ``f.lp``."""
    with pytest.raises(InputError) as info:
        parse_rules(text, source="f.lp", **kw)
    return info.value


def python_rule(text: str, blocks: dict[str, Block]):
    """The Python reading of one of the rules above: (action, state, step) -> forbidden?"""
    if text == TRIANGLE:
        return lambda a, s, t: a.target != TABLE and blocks[a.target].shape == "triangle"
    if text == BIGGER_ON_SMALLER:
        return lambda a, s, t: (a.target != TABLE
                                and SIZES.index(blocks[a.target].size) < SIZES.index(blocks[a.block].size))
    if text == OFF_BLUE:
        def off_blue(a: Action, s: State, t: int) -> bool:
            below = s.location(a.block)
            return below != TABLE and blocks[below].color == "blue"
        return off_blue
    if text == EARLY_TABLE:
        return lambda a, s, t: a.target == TABLE and t < 2
    if text == RED_OFF_TABLE:
        return lambda a, s, t: a.target == TABLE and blocks[a.block].color == "red"
    raise KeyError(text)


def allowed_by(texts: tuple[str, ...], blocks: list[Block]):
    by_name = {b.name: b for b in blocks}
    checks = [python_rule(text, by_name) for text in texts]
    return lambda a, s, t: not any(check(a, s, t) for check in checks)


def random_blocks(n: int, rng: np.random.Generator) -> list[Block]:
    colors, shapes = ("red", "blue", "green"), ("square", "rectangle", "triangle", "cylinder")
    return [Block(f"b{i}", str(rng.choice(colors)), str(rng.choice(shapes)), str(rng.choice(SIZES)))
            for i in range(1, n + 1)]
