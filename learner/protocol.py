"""The learner's view of the world: small protocols, no MuJoCo, no Rerun.

The closed loop reaches the physics only through ``Environment`` (reset into a
symbolic configuration, execute one put, count physics trials), and reports
what it does to an ``Observer`` (the Rerun telemetry implements it; the
``NullObserver`` ignores everything).
"""

from __future__ import annotations

import inspect
import math
import numbers
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np

from kb.types import Action, Block, Goal, State

# The environment's rewards (one definition: ``tabletop.sim.outcome`` computes them from physics,
# the learner uses ``FAILURE_REWARD`` for a refused put that never reaches physics).
GOAL_REWARD = 100.0
FAILURE_REWARD = -100.0  # a put without its intended effect, whatever state it ends in
STEP_REWARD = -1.0  # a step cost, so shorter plans earn more
REWARD_SCALE = max(abs(GOAL_REWARD), abs(FAILURE_REWARD))  # what a relative beta is measured in (feedback.combiners)


def finite_number(value: Any) -> bool:
    """Whether a plug-in's value is a finite real number: an int, a float, a numpy integer or float, or
    a 0-d array of one (a bool, a text or a complex number is not)."""
    if isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind in "iuf":
        value = value.item()
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)) and math.isfinite(value)


def shown(text: str, limit: int = 60) -> str:
    """``text`` (a plug-in's value, as ``repr`` gives it) on one line, cut short to fit a message."""
    text = " ".join(text.split())
    return text if len(text) <= limit else text[:limit - 4] + " ..."


def call_refused(function: Callable[..., Any], *args: Any, **kwargs: Any) -> str | None:
    """Why ``function(*args, **kwargs)`` cannot be made, by its signature (``inspect``'s reason), else
    None; a callable whose signature Python cannot read (a builtin) is left to the call. A plug-in is
    checked this way before anything runs, so a ``TypeError`` inside a right one's code stays its own."""
    try:
        signature = inspect.signature(function)
    except (TypeError, ValueError):
        return None
    try:
        signature.bind(*args, **kwargs)
    except TypeError as exc:
        return str(exc)
    return None


def count_of(owner: Any, name: str, what: str) -> int:
    """``owner.name`` as a count (a whole number >= 0, numpy's included), or ``TypeError`` naming
    ``what`` owns it: the counts of an environment or trainer of one's own reach ``summary.json``."""
    value = getattr(owner, name, None)
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
        raise TypeError(f"{what} {type(owner).__name__}: {name} must be a count (a whole number >= 0), "
                        f"got {value!r}")
    return int(value)


class Outcome(Protocol):
    """What one executed put produced (``tabletop.sim.outcome.PutOutcome`` has these fields)."""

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
    and sizes unchanged (``tabletop.sim.simulator.Simulator`` does). The survey then keeps one tabletop per
    shapes and sizes instead of one per colouring (``learner.tabletops``).
    """

    physics_trials: int

    def reset(self, state: State | None = None) -> State: ...

    def execute(self, action: Action) -> Outcome: ...


ENVIRONMENT = ("an environment (what make_env(blocks) returns) has reset(state) -> kb.types.State, "
               "execute(action) -> an outcome and physics_trials; learner/protocol.py, docs/loop.md")
OUTCOME = "learner.protocol.Outcome: expected, state_after, succeeded, goal_reached, reward and fault"


def outcome_error(outcome: Any) -> str | None:
    """What is wrong with what an environment's ``execute`` returned, as the rest of a sentence
    ("returned ..."), or None for an outcome the loop can read (the fields of ``Outcome`` it reads)."""
    fields = ("expected", "state_after", "succeeded", "goal_reached", "reward", "fault")
    missing = [f for f in fields if not hasattr(outcome, f)]
    if missing:
        return (f"a {type(outcome).__name__}, {shown(repr(outcome))}, with no {', '.join(missing)}: expected an "
                f"outcome ({OUTCOME}; a dataclass will do)")
    for name in ("expected", "state_after"):
        if not isinstance(value := getattr(outcome, name), State):
            return f"an outcome whose {name} is {shown(repr(value))}: expected a kb.types.State ({OUTCOME})"
    for name in ("succeeded", "goal_reached"):
        if not isinstance(value := getattr(outcome, name), (bool, np.bool_)):
            return f"an outcome whose {name} is {shown(repr(value))}: expected a bool ({OUTCOME})"
    reward = outcome.reward
    if not finite_number(reward):
        return f"an outcome whose reward is {shown(repr(reward))}: expected a finite number ({OUTCOME})"
    if outcome.fault is not None and not isinstance(outcome.fault, str):
        return f"an outcome whose fault is {shown(repr(outcome.fault))}: expected None or a text ({OUTCOME})"
    return None


class CheckedEnvironment:
    """An environment as the loop uses it (``learner.loop.ClosedLoop`` wraps what ``make_env`` returns):
    checked when made (``reset``, ``execute``, ``physics_trials`` a count) and at each step, cheaply (what
    ``reset`` and ``execute`` return), so an environment of one's own that breaks the protocol is named
    where it does, not deep in the learner. Everything else is the environment's own.

    ``observer``: told of every put of this environment that fails (``log_failure``), whatever ran
    it (a plan, a learning trial, a rule's trial); the loop passes its observer for the scenario's
    own scene, the one a recording shows."""

    def __init__(self, environment: Any, observer: Any = None) -> None:
        self.environment = environment
        self.observer = observer
        self.name = type(environment).__name__
        missing = [m for m in ("reset", "execute") if not callable(getattr(environment, m, None))]
        if not hasattr(environment, "physics_trials"):
            missing.append("physics_trials")
        if missing:
            raise TypeError(f"environment {self.name}: has no {', '.join(missing)} ({ENVIRONMENT})")
        count_of(environment, "physics_trials", "environment")

    def reset(self, state: State | None = None) -> State:
        after = self.environment.reset(state)
        if not isinstance(after, State):
            raise TypeError(f"environment {self.name}: reset({state}) returned {shown(repr(after))}: expected the "
                            "kb.types.State the blocks then stand in")
        return after

    def execute(self, action: Action) -> Outcome:
        outcome = self.environment.execute(action)
        if (error := outcome_error(outcome)) is not None:
            raise TypeError(f"environment {self.name}: execute({action}) returned {error}")
        if self.observer is not None and not outcome.succeeded:
            self.observer.log_failure(str(action), outcome.expected.atoms(), outcome.state_after.atoms(),
                                      action.block)
        return outcome

    @property
    def physics_trials(self) -> int:
        return count_of(self.environment, "physics_trials", "environment")

    def __getattr__(self, name: str) -> Any:
        if name in ("environment", "observer"):  # not set yet (a failed __init__, a copy): no recursion
            raise AttributeError(name)
        return getattr(self.environment, name)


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
