"""What rules say about transitions (kb.transitions): the puts they forbid in a state (CONTRACT 6b)
and where their causal laws predict a put leaves the moved block (CONTRACT 2c, 6c)."""

from __future__ import annotations

import itertools

import pytest

from kb.cells import forbidden_pairs
from kb.transitions import (
    OutcomePredictor,
    TransitionJudge,
    forbidden_transitions,
    predicted_outcomes,
)
from kb.types import TABLE, Action, Block, Rule, State

TWO_HIGH = Rule("-occurs(put(X,Y),I) :- block(X), holds(on(Y,Z),I), block(Z), step(I).")
TRIANGLE = Rule("-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I).")
OFF_TRIANGLE = "holds(on(X,table),I+1) :- occurs(put(X,Y),I), block_shape(Y,triangle), step(I)."
WHERE_Y_STANDS = ("holds(on(X,L),I+1) :- occurs(put(X,Y),I), holds(on(Y,L),I), block_shape(Y,triangle), "
                  "step(I).")
SEED = (Block("b1", "red", "square"), Block("b2", "red", "triangle"), Block("b3", "blue", "rectangle"))


def state(**on: str) -> State:
    return State.from_mapping(on)


def test_a_rule_that_reads_the_state_forbids_by_the_state():
    blocks = (Block("a", "red", "square"), Block("b", "red", "square"), Block("c", "red", "square"))
    flat = State.all_on_table(["a", "b", "c"])
    pair = state(a=TABLE, b="a", c=TABLE)  # b stands on a
    queries = [(flat, Action("c", "b")), (pair, Action("c", "b")), (pair, Action("b", "c"))]
    assert forbidden_transitions(blocks, [TWO_HIGH], queries) == [False, True, False]
    assert forbidden_transitions(blocks, [], queries) == [False, False, False]


def test_on_the_table_the_verdicts_are_the_cells():
    """With every block on the table, a transition is forbidden exactly when its cell is (CONTRACT 6)."""
    blocks = SEED + (Block("b4", "blue", "triangle"),)
    rules = [TRIANGLE, Rule("-occurs(put(X,Y),I) :- block_color(X,red), block_color(Y,blue), step(I).")]
    flat = State.all_on_table([b.name for b in blocks])
    combos = [b.attributes() for b in blocks]
    cells = forbidden_pairs(rules, combos)
    judge = TransitionJudge(blocks, rules)
    for (i, x), (j, y) in itertools.permutations(enumerate(blocks), 2):
        assert judge.forbids(flat, Action(x.name, y.name)) is ((i, j) in cells), (x, y)


def test_a_causal_law_says_nothing_about_executability():
    flat = State.all_on_table(["b1", "b2", "b3"])
    assert forbidden_transitions(SEED, [OFF_TRIANGLE], [(flat, Action("b1", "b2"))]) == [False]


def test_a_causal_law_predicts_where_the_block_lands():
    flat = State.all_on_table(["b1", "b2", "b3"])
    onto_triangle, onto_square = Action("b3", "b2"), Action("b3", "b1")
    assert predicted_outcomes(SEED, [OFF_TRIANGLE], [(flat, onto_triangle), (flat, onto_square)]) == [
        flat, state(b1=TABLE, b2=TABLE, b3="b1")]
    # no law: the intended effect
    assert predicted_outcomes(SEED, [], [(flat, onto_triangle)]) == [state(b1=TABLE, b2=TABLE, b3="b2")]
    # a law that reads the state: x lands where y stands; from a tower, the moved block's old support is clear
    predictor = OutcomePredictor(SEED, [WHERE_Y_STANDS])
    tower = state(b1="b3", b2=TABLE, b3=TABLE)  # b1 on b3
    assert predictor.predict(tower, Action("b1", "b2")) == flat
    assert predictor.landing(tower, Action("b1", "b2")) == (TABLE,)
    assert predictor.landing(tower, Action("b1", TABLE)) == ()
    # the triangle on the square: x would land on a block that carries the triangle, no state
    assert predictor.predict(state(b1=TABLE, b2="b1", b3=TABLE), Action("b3", "b2")) is None
    # externals switch back and forth between queries
    assert predictor.predict(flat, onto_triangle) == flat
    assert predictor.predict(flat, onto_square) == state(b1=TABLE, b2=TABLE, b3="b1")


def test_two_places_are_no_single_prediction():
    laws = [OFF_TRIANGLE, ("holds(on(X,Z),I+1) :- occurs(put(X,Y),I), block_shape(Y,triangle), "
                          "block_shape(Z,square), block(Z), step(I).")]
    predictor = OutcomePredictor(SEED, laws)
    flat = State.all_on_table(["b1", "b2", "b3"])
    assert predictor.landing(flat, Action("b3", "b2")) == ("b1", TABLE)
    assert predictor.predict(flat, Action("b3", "b2")) is None


def test_what_is_not_a_causal_law_is_refused():
    with pytest.raises(ValueError, match="not a causal law"):
        OutcomePredictor(SEED, [TRIANGLE])
    with pytest.raises(ValueError, match="not a causal law"):
        OutcomePredictor(SEED, [('holds(on(X,table),I+1) :- occurs(put(X,Y),I), step(I). #script (python) '
                                'import os #end.')])


def test_a_law_without_its_put_is_refused_as_validate_rules_refuses_it():
    """A holds(...) head with no occurs(put(X,Y),I) in the body is no causal law: the predictor
    refuses it with the error kb.rules.validate_rules gives, not only the rules file reader."""
    from kb.errors import InputError
    from kb.rules import validate_rules

    law = "holds(on(X,table),I+1) :- block(X), step(I)."
    with pytest.raises(InputError) as refused:
        validate_rules([Rule(law, origin="learned")])
    with pytest.raises(InputError) as predictor:
        OutcomePredictor(SEED, [law])
    assert str(predictor.value) == str(refused.value)
    assert "without occurs(put(X,Y),I) in the body" in str(predictor.value)
