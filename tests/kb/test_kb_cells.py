"""Cells forbidden by rules (kb.cells.forbidden_pairs, CONTRACT section 6)."""

from __future__ import annotations

import itertools

import pytest

from kb.cells import forbidden_pairs
from kb.types import COLORS, SHAPES, SIZES
from tests.kb.rulebook import BIGGER_ON_SMALLER, TRIANGLE, rules

ALL = [{"color": c, "shape": s, "size": z} for c in COLORS for s in SHAPES for z in SIZES]
SAME_COLOR = "-occurs(put(X,Y),I) :- block(X), block(Y), block_color(X,C), block_color(Y,C), step(I)."
RED_LARGE_MOVED = "-occurs(put(X,Y),I) :- block_color(X,red), block_size(X,large), loc(Y), step(I)."


def brute_force(checks, combos):
    return {(i, j) for (i, a), (j, b) in itertools.product(enumerate(combos), repeat=2) if any(c(a, b) for c in checks)}


def test_all_120_combinations_against_a_python_reading():
    checks = [lambda a, b: b["shape"] == "triangle",
              lambda a, b: SIZES.index(b["size"]) < SIZES.index(a["size"]),
              lambda a, b: a["color"] == b["color"]]
    assert len(ALL) == 120
    got = forbidden_pairs(rules(TRIANGLE, BIGGER_ON_SMALLER, SAME_COLOR), ALL)
    assert got == brute_force(checks, ALL)


def test_equal_combinations_are_two_distinct_blocks():
    combos = [{"color": "red", "shape": "square", "size": "medium"},
              {"color": "blue", "shape": "triangle", "size": "medium"}]
    assert forbidden_pairs(rules(SAME_COLOR), combos) == {(0, 0), (1, 1)}
    assert forbidden_pairs(rules(TRIANGLE), combos) == {(0, 1), (1, 1)}


def test_only_the_listed_facts_count():
    combos = ALL[:6]
    # both blocks stand on the table: a rule about something resting on the target never fires ...
    assert forbidden_pairs(rules("-occurs(put(X,Y),I) :- block(X), holds(on(Z,Y),I), block(Z), step(I)."),
                           combos) == set()
    # ... one about the moved block standing on the table always does, for all 36 pairs, also a
    # block onto one of the same attributes (two blocks, not one onto itself)
    assert len(forbidden_pairs(rules("-occurs(put(X,Y),I) :- block(Y), holds(on(X,table),I), step(I)."),
                               combos)) == 36


def test_rules_on_the_moved_block_and_an_empty_space():
    combos = [{"color": c, "shape": "square", "size": z} for c in ("red", "blue") for z in ("medium", "large")]
    got = forbidden_pairs(rules(RED_LARGE_MOVED), combos)
    assert got == {(1, j) for j in range(4)}
    assert forbidden_pairs(rules(RED_LARGE_MOVED), []) == set()


def test_bad_combinations_are_refused():
    with pytest.raises(ValueError, match="shape"):
        forbidden_pairs(rules(TRIANGLE), [{"color": "red", "size": "small"}])
