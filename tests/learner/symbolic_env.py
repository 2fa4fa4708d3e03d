"""A symbolic stand-in for the physics, for fast learner tests that never import MuJoCo.

``fails(moved, target)`` decides, from the two blocks' attributes, whether a put
onto a block falls off (the block then lands on the table). The real benchmark
uses MuJoCo; this double only exists so the learner's logic can be tested in
milliseconds with dynamics the test chooses.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from kb.types import TABLE, Action, Block, Goal, State, check_put


@dataclass(frozen=True)
class FakeOutcome:
    action: Action
    expected: State
    succeeded: bool
    state_after: State
    reward: float
    goal_reached: bool
    fault: str | None = None


class SymbolicEnv:
    def __init__(self, blocks: tuple[Block, ...], goal: Goal, fails: Callable[[Block, Block], bool]) -> None:
        self.blocks = {b.name: b for b in blocks}
        self.goal = goal
        self.fails = fails
        self.physics_trials = 0
        self.state = State.all_on_table(self.blocks)

    def reset(self, state: State | None = None) -> State:
        self.state = state or State.all_on_table(self.blocks)
        return self.state

    def execute(self, action: Action) -> FakeOutcome:
        check_put(self.state, action)  # refuses what the simulator refuses, with its words
        self.physics_trials += 1
        expected = self.state.apply(action)
        falls = action.target != TABLE and self.fails(self.blocks[action.block], self.blocks[action.target])
        after = self.state.apply(Action(action.block, TABLE)) if falls else expected
        self.state = after
        goal = self.goal.satisfied(after)
        reward = -100.0 if after != expected else (100.0 if goal else -1.0)  # as tabletop.sim.outcome
        return FakeOutcome(action, expected, after == expected, after, reward, goal)
