"""The planner's first horizon (``kb.bounds``): never above the optimum, and tighter than "each
misplaced block moves once" when blocks deadlock."""

from __future__ import annotations

import numpy as np
import pytest

from kb.bounds import moves_lower_bound, must_move
from kb.types import TABLE, Goal, State
from tests.kb.blocksworld import random_state, shortest_horizon


def bound(start: State, goal: dict[str, str]) -> int:
    return moves_lower_bound(start, tuple(goal.items()), False)


def test_two_blocks_each_waiting_for_the_other_make_one_move_twice():
    # a on b, c on d; goal a on d, c on b: whichever moves first must go to the table first
    start = State.from_mapping({"a": "b", "b": TABLE, "c": "d", "d": TABLE})
    goal = {"a": "d", "c": "b", "b": TABLE, "d": TABLE}
    assert len(must_move(start, goal)) == 2
    assert bound(start, goal) == 3 == shortest_horizon(start, Goal("on", relations=tuple(goal.items())), 6)


def test_a_block_that_must_come_back_to_its_own_support_moves_twice():
    # b on a; a must go onto c, b must end on a again: b leaves, a moves, b returns
    start = State.from_mapping({"a": TABLE, "b": "a", "c": TABLE})
    goal = {"a": "c", "b": "a", "c": TABLE}
    assert bound(start, goal) == 3 == shortest_horizon(start, Goal("on", relations=tuple(goal.items())), 6)


def test_a_plain_reversal_needs_no_extra_move():
    start = State.from_mapping({"a": "b", "b": "c", "c": TABLE})
    goal = {"c": "b", "b": "a", "a": TABLE}
    assert bound(start, goal) == 3 == shortest_horizon(start, Goal("on", relations=tuple(goal.items())), 6)


@pytest.mark.parametrize("partial", [False, True], ids=["complete-goals", "partial-goals"])
def test_the_bound_never_exceeds_the_breadth_first_optimum(partial):
    rng = np.random.default_rng(7)
    tighter = tight = checked = 0
    for n in (2, 3, 4, 5, 6):
        names = [f"b{i}" for i in range(1, n + 1)]
        for _ in range(40):
            start, target = random_state(names, rng), random_state(names, rng)
            pairs = [p for p in target.on if not partial or rng.random() < 0.5] or [target.on[0]]
            goal = dict(pairs)
            best = shortest_horizon(start, Goal("on", relations=tuple(pairs)), 2 * n)
            assert best is not None
            assert bound(start, goal) <= best, (start, goal)
            tighter += bound(start, goal) > len(must_move(start, goal))
            tight += bound(start, goal) == best
            checked += 1
    # deadlocks occur and are counted; with this seed the bound is the optimum in 191 (complete
    # goals) and 197 (partial) of 200 instances, against 142 and 177 for the misplaced count alone
    assert checked == 200 and tighter > 0 and tight >= 0.95 * checked
