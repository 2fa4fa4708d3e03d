from __future__ import annotations

from kb.types import Action, Block, State
from learner.induction import Literal, asp_rule, candidate_literals, induce
from learner.utility import Cell, UtilityTable

COLORS = ("red", "blue")
SHAPES = ("square", "rectangle", "triangle")


def cells(where):
    out = []
    for c1 in COLORS:
        for s1 in SHAPES:
            for c2 in COLORS:
                for s2 in SHAPES:
                    cell = Cell((c1, s1, "medium"), (c2, s2, "medium"))
                    if where(cell):
                        out.append(cell)
    return out


def test_triangle_failures_generalise_to_one_target_literal():
    failing = cells(lambda c: c.target[1] == "triangle")
    succeeding = cells(lambda c: c.target[1] != "triangle")
    induced = induce(failing, succeeding, {c: -3.0 for c in failing}, {c: 1 for c in failing})
    assert [r.literals for r in induced] == [(Literal("y", "shape", "triangle"),)]
    assert asp_rule(induced[0].literals) == "-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."


def test_relational_rule_beats_two_groundings():
    failing = cells(lambda c: c.moved[0] == c.target[0])
    succeeding = cells(lambda c: c.moved[0] != c.target[0])
    induced = induce(failing, succeeding, {}, {c: 1 for c in failing})
    assert [r.literals for r in induced] == [(Literal("same", "color"),)]
    text = asp_rule(induced[0].literals)
    assert "block_color(X,C1), block_color(Y,C2), C1 = C2" in text


def test_a_success_blocks_over_generalisation():
    # only the red triangle fails; a blue triangle was seen to carry a block
    failing = cells(lambda c: c.target == ("red", "triangle", "medium"))
    succeeding = cells(lambda c: c.target != ("red", "triangle", "medium"))
    induced = induce(failing, succeeding, {}, {})
    assert len(induced) == 1
    assert set(induced[0].literals) == {Literal("y", "color", "red"), Literal("y", "shape", "triangle")}
    for cell in succeeding:
        assert not induced[0].covers(cell)


def test_no_candidates_no_rules():
    assert induce([], cells(lambda c: True), {}, {}) == []


def test_uncoverable_candidate_is_left_alone():
    cell = Cell(("red", "square", "medium"), ("blue", "square", "medium"))
    # the very same cell is also a success: nothing may forbid it
    assert induce([cell], [cell], {}, {}) == []


def test_candidate_literals_are_ordered_target_first():
    cell = Cell(("red", "square", "medium"), ("blue", "triangle", "medium"))
    lits = candidate_literals([cell])
    assert lits[0].kind == "y"
    assert Literal("diff", "color") in lits and Literal("same", "size") in lits


def test_utility_table_best_increments_worst_decrements():
    blocks = (Block("b1", "red", "square"), Block("b2", "red", "triangle"), Block("b3", "blue", "rectangle"))
    s0 = State.all_on_table(["b1", "b2", "b3"])
    q = {s0: {Action("b3", "b2"): -1.0, Action("b3", "b1"): 0.5, Action("b1", "b3"): 0.1}}
    table = UtilityTable()
    table.add_policy(q, blocks)
    bad = Cell(("blue", "rectangle", "medium"), ("red", "triangle", "medium"))
    good = Cell(("blue", "rectangle", "medium"), ("red", "square", "medium"))
    assert table.utility[bad] == -1.0 and table.utility[good] == 1.0
    assert table.candidates(0.5) == [bad]
    assert "different color" in bad.label()
