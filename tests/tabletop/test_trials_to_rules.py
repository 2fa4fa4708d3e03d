"""``trials_to_rules`` (issue 14's metric) on hand-made truth: the first trial whose rules score the final F1."""

from __future__ import annotations

from kb.rules import parse_rules
from tabletop.closed_loop import trials_to_rules
from tabletop.scenario import scene_from_dict

SCENE = scene_from_dict({
    "name": "to-rules",
    "block": [{"name": "b1", "color": "red", "shape": "square"}, {"name": "b2", "color": "blue", "shape": "triangle"}],
    "goal": {"stack_all": True},
    "space": {"colors": ["red", "blue"], "shapes": ["square", "triangle"], "sizes": ["medium"]},
})
COMBOS = SCENE.space.combinations()
ONTO_TRIANGLE = "-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."
ONTO_RED = "-occurs(put(X,Y),I) :- block(X), block_color(Y,red), step(I)."


def truth() -> dict:
    """Nothing stays on a triangle."""
    cells = [{"moved": dict(m), "target": dict(t), "forbidden": t["shape"] == "triangle"} for m in COMBOS for t in COMBOS]
    return {"cells": cells}


def texts(*rules: str) -> tuple[str, ...]:
    return tuple(sorted(r.text for t in rules for r in parse_rules(t, source="t")))


def test_the_first_trial_whose_rules_score_the_final_f1():
    history = [(0, ()), (5, texts(ONTO_RED)), (12, texts(ONTO_TRIANGLE)), (30, texts(ONTO_TRIANGLE))]
    assert trials_to_rules(history, 1.0, SCENE, truth(), known=[]) == 12
    assert trials_to_rules(history[:2], 1.0, SCENE, truth(), known=[]) is None  # never got there


def test_learning_nothing_is_never_the_best_score():
    # no rule learned: the final F1 is 0.0, which the first note already scores; that is no trial 0
    assert trials_to_rules([(0, ()), (10, ()), (50, ())], 0.0, SCENE, truth(), known=[]) is None
    # a wrong rule learned and kept: F1 no higher than the start's
    assert trials_to_rules([(0, ()), (10, texts(ONTO_RED))], 0.0, SCENE, truth(), known=[]) is None


def test_known_rules_that_already_score_one_reach_it_at_trial_zero():
    known = list(parse_rules(ONTO_TRIANGLE, source="t"))
    assert trials_to_rules([(0, ()), (10, ())], 1.0, SCENE, truth(), known=known) == 0


def test_a_run_that_only_dropped_a_wrong_known_rule_raised_the_f1():
    wrong = scene_from_dict({
        "name": "to-rules-wrong", "goal": {"stack_all": True},
        "block": [{"name": "b1", "color": "red", "shape": "square"}, {"name": "b2", "color": "blue", "shape": "triangle"}],
        "space": {"colors": ["red", "blue"], "shapes": ["square", "triangle"], "sizes": ["medium"]},
        "rules": {"known": [ONTO_TRIANGLE, ONTO_RED]},
    })
    kept = list(parse_rules(ONTO_TRIANGLE, source="t"))  # the final KB: the wrong rule revised away
    assert trials_to_rules([(0, ()), (10, ())], 1.0, wrong, truth(), known=kept) == 0
    # with both kept the F1 never rose above the start's: no trial reaches anything
    both = list(parse_rules(ONTO_TRIANGLE + "\n" + ONTO_RED, source="t"))
    assert trials_to_rules([(0, ()), (10, ())], 0.8, wrong, truth(), known=both) is None
