"""Calibration of outcome probabilities against a probe (CONTRACT section 6d), on hand-made truth."""

from __future__ import annotations

import pytest

from kb.cells import success_rate_pairs
from kb.rules import parse_rules
from tabletop.calibration import calibration_error
from tabletop.scenario import scene_from_dict

SCENE = scene_from_dict({
    "name": "calibration",
    "block": [{"name": "b1", "color": "red", "shape": "square"}, {"name": "b2", "color": "blue", "shape": "cylinder"}],
    "goal": {"stack_all": True},
    "space": {"colors": ["red", "blue"], "shapes": ["square", "cylinder"], "sizes": ["medium"]},
})
COMBOS = SCENE.space.combinations()  # red square, red cylinder, blue square, blue cylinder
ONTO_CYLINDER = "p_success(put(X,Y),40,I) :- block(X), block_shape(Y,cylinder), step(I)."
RED_ON_BLUE = "p_success(put(X,Y),20,I) :- block(X), block_color(X,red), block_color(Y,blue), step(I)."


def rules(*texts: str):
    return [r for t in texts for r in parse_rules(t, source="t")]


def truth(rates: dict[tuple[int, int], float], trials: dict[tuple[int, int], int] | None = None) -> dict:
    """Every pair of the space, success rate 1.0 unless ``rates`` says otherwise."""
    cells = []
    for i, moved in enumerate(COMBOS):
        for j, target in enumerate(COMBOS):
            rate = rates.get((i, j), 1.0)
            cells.append({"moved": dict(moved), "target": dict(target), "forbidden": rate < 0.5,
                          "success_rate": rate, "trials": (trials or {}).get((i, j), 3)})
    return {"cells": cells}


def test_success_rate_pairs_take_the_lowest_rate_of_the_cell_on_the_table():
    found = success_rate_pairs(rules(ONTO_CYLINDER, RED_ON_BLUE), COMBOS)
    assert found[(0, 1)] == 40 and found[(2, 3)] == 40 and found[(0, 3)] == 20 and found[(0, 2)] == 20
    assert (2, 0) not in found and (1, 0) not in found  # nothing applies: 100
    state = "p_success(put(X,Y),10,I) :- block(X), holds(on(Y,Z),I), block(Z), step(I)."
    assert success_rate_pairs(rules(state), COMBOS) == {}  # the target stands on the table
    assert success_rate_pairs(rules("-occurs(put(X,Y),I) :- block(X), block(Y), step(I)."), COMBOS) == {}


def test_the_error_is_the_trial_weighted_mean_over_the_uncertain_cells():
    # physics: onto a cylinder 1 of 3 trials holds (red square onto red or blue cylinder), red onto blue square 2 of 3
    probe = truth({(0, 1): 1 / 3, (0, 3): 1 / 3, (0, 2): 2 / 3, (1, 1): 0.0, (3, 3): 0.0})
    learned = rules(ONTO_CYLINDER, RED_ON_BLUE)
    # (0,1): |0.40 - 1/3|, (0,3): |0.20 - 1/3|, (0,2): |0.20 - 2/3|; the 0 and 1 cells are not counted
    expected = (abs(0.4 - 1 / 3) + abs(0.2 - 1 / 3) + abs(0.2 - 2 / 3)) / 3
    assert calibration_error(learned, SCENE, probe) == pytest.approx(expected, abs=1e-6)
    # without any p_success rule every put is believed certain
    assert calibration_error([], SCENE, probe) == pytest.approx((2 / 3 + 2 / 3 + 1 / 3) / 3, abs=1e-6)
    assert calibration_error(rules("-occurs(put(X,Y),I) :- block(X), block(Y), step(I)."), SCENE, probe) == \
        calibration_error([], SCENE, probe)  # executability rules are no rates


def test_cells_weigh_by_their_trials():
    probe = truth({(0, 1): 0.5, (0, 2): 0.25}, trials={(0, 1): 6, (0, 2): 2})
    learned = rules(ONTO_CYLINDER)  # 0.40 for (0,1), nothing (1.00) for (0,2)
    assert calibration_error(learned, SCENE, probe) == pytest.approx((6 * 0.1 + 2 * 0.75) / 8, abs=1e-6)


def test_a_perfect_rate_scores_zero_and_no_uncertain_cell_scores_none():
    assert calibration_error(rules(ONTO_CYLINDER), SCENE, truth({(0, 1): 0.4, (2, 3): 0.4})) == 0.0
    assert calibration_error(rules(ONTO_CYLINDER), SCENE, truth({(0, 1): 0.0})) is None
    assert calibration_error([], SCENE, {"cells": []}) is None
