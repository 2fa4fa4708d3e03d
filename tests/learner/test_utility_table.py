"""Algorithm 1's table (learner.utility.UtilityTable) and the physics gate of rule induction
(learner.evidence): tied states, the inclusive threshold, the scale, shared ties, half-failed cells
and suspects."""
from __future__ import annotations

from kb.types import Action, Block, State
from learner.evidence import (
    failing_cells,
    physics_evidence,
    split_evidence,
    suspect_successes,
    utility_evidence,
)
from learner.utility import Cell, UtilityTable

BLOCKS = (Block("b1", "red", "square"), Block("b2", "red", "triangle"), Block("b3", "blue", "rectangle"))
S0 = State.all_on_table(["b1", "b2", "b3"])
BAD = Cell(("blue", "rectangle", "medium"), ("red", "triangle", "medium"))
GOOD = Cell(("blue", "rectangle", "medium"), ("red", "square", "medium"))


def test_a_state_without_preference_adds_no_row_and_so_no_blocker():
    table = UtilityTable()
    table.add_policy({S0: {Action("b3", "b2"): 0.0, Action("b3", "b1"): 0.0}}, BLOCKS)
    assert dict(table.utility) == {} and dict(table.by_context) == {}
    # under rule_source = utility every row of the table onto a block blocks a rule: none here
    assert utility_evidence(table.utility, [BAD])[1] == []


def test_the_threshold_is_inclusive_at_the_largest_negative_row():
    table = UtilityTable()
    table.add_policy({S0: {Action("b3", "b2"): -1.0, Action("b3", "b1"): 0.5, Action("b1", "b3"): 0.1}}, BLOCKS)
    assert table.utility[BAD] == -1.0 and table.utility[GOOD] == 1.0
    # scale 1, threshold 1: -1 <= -1 x 1, so the worst row is a candidate
    assert table.candidates(1.0) == [BAD]


TABLE_CELL = Cell(("red", "square", "medium"), None)


def test_puts_onto_the_table_are_left_out_of_the_scale():
    """The scale is the largest |utility| of rows onto a block, not of every row."""
    table = UtilityTable()
    table.utility[TABLE_CELL] = -10.0  # undoing progress: the worst action nearly everywhere
    table.utility[BAD] = -2.0
    table.utility[GOOD] = 3.0
    assert table.candidates(0.5) == [BAD]  # -2 <= -0.5 x 3


def test_tied_best_actions_share_the_states_plus_one():
    """Tied actions share the +1 (and -1): no bias by their number."""
    table = UtilityTable()
    table.add_policy({S0: {Action("b3", "b2"): 1.0, Action("b3", "b1"): 1.0, Action("b1", "b3"): -1.0}}, BLOCKS)
    assert table.utility[BAD] == 0.5 and table.utility[GOOD] == 0.5
    assert table.utility[Cell(("red", "square", "medium"), ("blue", "rectangle", "medium"))] == -1.0


MOVED = ("red", "square", "medium")
CELL = Cell(MOVED, ("red", "triangle", "medium"))


def test_a_cell_that_failed_half_its_trials_is_not_observed_to_fail():
    assert failing_cells({CELL: 2}, {CELL: 2}) == {}
    assert failing_cells({CELL: 1}, {CELL: 2}) == {CELL: 2}
    # not a candidate even when Algorithm 1 ranks it; it is a cell observed to succeed (a blocker)
    assert split_evidence({CELL: 1}, {CELL: 1}, [CELL]) == ([], [CELL], {})
    assert physics_evidence({CELL: 1}, {CELL: 1}) == ([], [CELL], {})


def test_two_successes_against_four_candidates_are_no_suspects():
    candidates = [Cell(MOVED, (c, "triangle", "medium")) for c in ("red", "blue", "green", "yellow")]
    succeeding = [Cell(MOVED, (c, "triangle", "medium")) for c in ("purple", "white")]
    assert suspect_successes(candidates, succeeding) == set()  # 2 > max(1, 4 // 4)
    assert suspect_successes(candidates, succeeding[:1]) == {succeeding[0]}  # 1 <= 1
