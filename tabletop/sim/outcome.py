"""What one ``put`` did (``PutOutcome``) and the environment reward it earns.

Reward (the task's ``get_reward``, also ``PutOutcome.reward``), checked in this order:

* ``FAILURE_REWARD = -100`` when the put did not produce its intended effect
  (the state after it differs from ``state.apply(action)``: the block slid off,
  a hidden rule made the gripper let go off-centre, the physics faulted, or the
  action was impossible, e.g. chosen blindly through the dm_env/Gymnasium adapters),
  even when the blocks happen to end in a goal state (the paper: actions that do not
  produce the desired effect get a large negative utility; the trainer judges so too);
* ``GOAL_REWARD = +100`` when the scene's goal holds after the put;
* ``STEP_REWARD = -1`` otherwise (a step cost, so shorter plans earn more).
"""

from __future__ import annotations

from dataclasses import dataclass

from kb.types import Action, Goal, State
from learner.protocol import FAILURE_REWARD, GOAL_REWARD, STEP_REWARD

__all__ = ["FAILURE_REWARD", "GOAL_REWARD", "STEP_REWARD", "PutOutcome", "reward_for"]


def reward_for(succeeded: bool, goal_reached: bool) -> float:
    """The environment reward of one put (see the module docstring)."""
    if not succeeded:
        return FAILURE_REWARD
    if goal_reached:
        return GOAL_REWARD
    return STEP_REWARD


@dataclass(frozen=True)
class PutOutcome:
    """The observed result of ``put(B, L)``.

    ``expected`` is the causal law's intended effect (``state.apply(action)``);
    ``succeeded`` means ``state_after == expected``, read back from contacts and
    poses after settling, with the moved block resting where it was put: not a
    ``stand_in`` (``tabletop.sim.perception``: read on a block it does not rest on,
    for want of vocabulary, as one fallen beside its target onto the block below).
    ``poses`` maps each block to ``[x, y, z, qw, qx, qy, qz]`` after the put;
    ``physics_steps`` counts the MuJoCo steps of the put (0 when
    the action was refused). ``fault`` holds the reason when MuJoCo became
    unstable (the state was then restored to before the put) or when the action
    was impossible; it is ``None`` for an ordinary put.
    """

    action: Action
    expected: State
    succeeded: bool
    state_after: State
    poses: dict[str, list[float]]
    physics_steps: int
    reward: float
    goal_reached: bool
    fault: str | None = None
    stand_in: bool = False

    @classmethod
    def observed(cls, action: Action, before: State, after: State, goal: Goal,
                 poses: dict[str, list[float]], physics_steps: int, fault: str | None = None, *,
                 stand_in: bool = False) -> PutOutcome:
        """Build an outcome from the states before and after, computing success and reward.
        ``stand_in``: the moved block rests on no block that ``after`` puts it on; the put failed
        even when ``after`` reads as its intended effect."""
        expected = before.apply(action)
        succeeded = after == expected and fault is None and not stand_in
        reached = goal.satisfied(after)
        return cls(action, expected, succeeded, after, poses, physics_steps,
                   reward_for(succeeded, reached), reached, fault, stand_in)
