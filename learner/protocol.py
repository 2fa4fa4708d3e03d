"""The learner's view of the world: small protocols, no MuJoCo, no Rerun.

The closed loop reaches the physics only through ``Environment`` (reset into a
symbolic configuration, execute one put, count physics trials), and reports
what it does to an ``Observer`` (the Rerun telemetry implements it; the
``NullObserver`` ignores everything).
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import Any, Protocol

from kb.types import Action, Block, Goal, State

# The environment's rewards (one definition: ``tabletop.sim.outcome`` computes them from physics,
# the learner uses ``FAILURE_REWARD`` for a refused put that never reaches physics).
GOAL_REWARD = 100.0
FAILURE_REWARD = -100.0  # a put without its intended effect, whatever state it ends in
STEP_REWARD = -1.0  # a step cost, so shorter plans earn more
REWARD_SCALE = max(abs(GOAL_REWARD), abs(FAILURE_REWARD))  # what a relative beta is measured in (feedback.combiners)


def count_of(owner: Any, name: str, what: str) -> int:
    """``owner.name`` as a count (a whole number >= 0, numpy's included), or ``TypeError`` naming
    ``what`` owns it: the counts of an environment or trainer of one's own reach ``summary.json``."""
    value = getattr(owner, name, None)
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
        raise TypeError(f"{what} {type(owner).__name__}: {name} must be a count (a whole number >= 0), "
                        f"got {value!r}")
    return int(value)


class Outcome(Protocol):
    """What one executed put produced (``tabletop.sim.PutOutcome`` has these fields)."""

    action: Action
    expected: State
    succeeded: bool
    state_after: State
    reward: float
    goal_reached: bool
    fault: str | None


class Environment(Protocol):
    """A physical tabletop for one assignment of block attributes.

    It may also offer ``recolour(blocks)``: the same blocks in other colours, their names, shapes
    and sizes unchanged (``tabletop.sim.Simulator`` does). The survey then keeps one tabletop per
    shapes and sizes instead of one per colouring (``learner.tabletops``).
    """

    physics_trials: int

    def reset(self, state: State | None = None) -> State: ...

    def execute(self, action: Action) -> Outcome: ...


class SpaceLike(Protocol):
    colors: tuple[str, ...]
    shapes: tuple[str, ...]
    sizes: tuple[str, ...]


class SceneLike(Protocol):
    """The parts of ``tabletop.scenario.Scene`` the learner reads."""

    name: str
    blocks: tuple[Block, ...]
    initial: State
    goal: Goal
    space: SpaceLike
    first_plan: tuple[Action, ...] | None


class Observer(Protocol):
    """Receives what the loop does; must not change it."""

    def set_time(self, *, episode: int | None = None, step: int | None = None,
                 sim_time: float | None = None) -> None: ...
    def log_plan(self, plan: Sequence[str], *, horizon: int, reachable: bool, label: str = "") -> None: ...
    def log_legal_actions(self, state: Sequence[str], actions: Sequence[str]) -> None: ...
    def log_rules(self, rules_text: str) -> None: ...
    def log_failure(self, action: str, expected: Sequence[str], observed: Sequence[str], block: str) -> None: ...
    def log_utility_table(self, rows: Sequence[tuple[str, float]]) -> None: ...
    def log_scalar(self, path: str, value: float) -> None: ...
    def log_series(self, path: str, episodes: Sequence[int], values: Sequence[float]) -> None: ...
    def log_feedback(self, value: float, action: str) -> None: ...
    def capture(self, env: Environment, label: str) -> None: ...


class NullObserver:
    """An observer that records nothing."""

    enabled = False

    def __getattr__(self, name: str):
        return lambda *args, **kwargs: None
