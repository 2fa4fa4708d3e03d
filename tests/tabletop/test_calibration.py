"""Calibration of outcome probabilities against a probe (CONTRACT section 6d), on hand-made truth."""

from __future__ import annotations

import pytest

from kb.cells import success_rate_pairs
from kb.rules import parse_rules
from tabletop.calibration import calibration, calibration_cells, calibration_error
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
    assert calibration_error(learned, probe) == pytest.approx(expected, abs=1e-6)
    # without any p_success rule every put is believed certain
    assert calibration_error([], probe) == pytest.approx((2 / 3 + 2 / 3 + 1 / 3) / 3, abs=1e-6)
    # a KB that forbids every put believes each fails: its error is the mean probed rate
    assert calibration_error(rules("-occurs(put(X,Y),I) :- block(X), block(Y), step(I)."), probe) == \
        pytest.approx((1 / 3 + 1 / 3 + 2 / 3) / 3, abs=1e-6)


def test_cells_weigh_by_their_trials():
    probe = truth({(0, 1): 0.5, (0, 2): 0.25}, trials={(0, 1): 6, (0, 2): 2})
    learned = rules(ONTO_CYLINDER)  # 0.40 for (0,1), nothing (1.00) for (0,2)
    assert calibration_error(learned, probe) == pytest.approx((6 * 0.1 + 2 * 0.75) / 8, abs=1e-6)


def test_a_perfect_rate_scores_zero_and_no_uncertain_cell_scores_none():
    assert calibration_error(rules(ONTO_CYLINDER), truth({(0, 1): 0.4, (2, 3): 0.4})) == 0.0
    assert calibration_error(rules(ONTO_CYLINDER), truth({(0, 1): 0.0})) is None
    assert calibration_error([], {"cells": []}) is None


NOT_ONTO_CYLINDER = "-occurs(put(X,Y),I) :- block(X), block_shape(Y,cylinder), step(I)."


def test_a_forbidden_cell_is_believed_never_to_succeed():
    # physics lets a red square stay on a red cylinder 1 time in 20; the KB forbids puts onto cylinders
    probe = truth({(0, 1): 0.05, (0, 2): 0.5}, trials={(0, 1): 20, (0, 2): 4})
    forbid = rules(NOT_ONTO_CYLINDER)
    # (0,1): forbidden, believed 0: off by 0.05 (not 0.95); (0,2): no rule, believed 1.00: off by 0.5
    assert calibration_error(forbid, probe) == pytest.approx((20 * 0.05 + 4 * 0.5) / 24, abs=1e-6)
    assert calibration_cells(forbid, probe) == [[0.0, 0.05, 20], [1.0, 0.5, 4]]
    # a p_success rule for the same cell does not lift it: a forbidden put is believed at 0
    both = rules(NOT_ONTO_CYLINDER, ONTO_CYLINDER)
    assert calibration_cells(both, probe)[0] == [0.0, 0.05, 20]
    assert calibration_cells(rules(ONTO_CYLINDER), probe)[0] == [0.4, 0.05, 20]
    # the rule reads only the target's shape: a red square onto a blue square stays at 100 %
    assert calibration_cells(both, probe)[1] == [1.0, 0.5, 4]


def test_the_cells_are_the_error_before_rounding():
    probe = truth({(0, 1): 1 / 3, (0, 3): 1 / 3, (0, 2): 2 / 3, (2, 1): 1 / 7, (3, 3): 0.0},
                  trials={(0, 1): 3, (0, 3): 6, (0, 2): 3, (2, 1): 7})
    for learned in ([], rules(ONTO_CYLINDER, RED_ON_BLUE), rules(NOT_ONTO_CYLINDER, RED_ON_BLUE)):
        error, cells = calibration(learned, probe)
        assert error == calibration_error(learned, probe)
        assert cells == calibration_cells(learned, probe)
        assert len(cells) == 4 and sorted(c[1] for c in cells) == [0.1429, 0.3333, 0.3333, 0.6667]
        assert all(0 <= p <= 1 and 0 <= q <= 1 and isinstance(n, int) for p, q, n in cells)
        weighted = sum(n * abs(p - q) for p, q, n in cells) / sum(n for _, _, n in cells)
        assert error == pytest.approx(weighted, abs=1e-4)  # the cells' rates are rounded to 4 digits
    assert calibration_cells(rules(NOT_ONTO_CYLINDER, RED_ON_BLUE), probe) == [
        [0.0, 0.3333, 3], [0.2, 0.6667, 3], [0.0, 0.3333, 6], [0.0, 0.1429, 7]]


def test_no_uncertain_cell_gives_no_cells():
    assert calibration_cells(rules(ONTO_CYLINDER), truth({(0, 1): 0.0})) == []
    assert calibration([], {"cells": []}) == (None, [])


def _transitions(rows: list[tuple[list[str], str, float, int]]) -> dict:
    """A transition truth over SCENE's two blocks (b1 red square, b2 blue cylinder) plus a third, b3 (red
    cylinder): ``(state atoms, put, success_rate, trials)`` per row."""
    blocks = [{"name": "b1", "color": "red", "shape": "square", "size": "medium"},
              {"name": "b2", "color": "blue", "shape": "cylinder", "size": "medium"},
              {"name": "b3", "color": "red", "shape": "cylinder", "size": "medium"}]
    return {"block_sets": [blocks], "rows": [
        {"blocks": 0, "state": sorted(state), "action": put, "forbidden": rate < 0.5, "success_rate": rate,
         "trials": trials, "outcome": sorted(state)} for state, put, rate, trials in rows]}


ON_TABLE = ["on(b1,table)", "on(b2,table)", "on(b3,table)"]
B3_ON_B2 = ["on(b1,table)", "on(b2,table)", "on(b3,b2)"]


def test_transition_calibration_reads_each_put_in_its_state():
    from tabletop.calibration import transition_calibration

    on_a_tower = "p_success(put(X,Y),50,I) :- block(X), holds(on(Y,Z),I), block(Z), step(I)."
    probe = _transitions([(ON_TABLE, "put(b1,b2)", 0.4, 10),   # onto a cylinder on the table: believed 40
                          (B3_ON_B2, "put(b1,b3)", 0.6, 30),   # onto a cylinder on a tower: 40 (lowest) vs 50
                          (ON_TABLE, "put(b2,b1)", 1.0, 10),   # certain: not counted
                          (ON_TABLE, "put(b3,b1)", 0.8, 10)])  # nothing applies: believed 100
    error, cells = transition_calibration(rules(ONTO_CYLINDER), probe)
    assert cells == [[0.4, 0.4, 10], [0.4, 0.6, 30], [1.0, 0.8, 10]]
    assert error == pytest.approx((0 + 30 * 0.2 + 10 * 0.2) / 50, abs=1e-6)
    # a rule that reads the state: only the put onto the tower's top
    error, cells = transition_calibration(rules(on_a_tower), probe)
    assert [c[0] for c in cells] == [1.0, 0.5, 1.0]
    # a put the rules forbid is believed never to succeed
    forbid = "-occurs(put(X,Y),I) :- block(X), block_shape(Y,square), step(I)."
    assert transition_calibration(rules(forbid), probe)[1][2][0] == 0.0
    assert transition_calibration(rules(forbid), _transitions([(ON_TABLE, "put(b2,b1)", 1.0, 3)])) == (None, [])
