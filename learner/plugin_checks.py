"""The checks of a learner plug-in (``ClosedLoop(learn=..., make_env=...)``, docs/loop.md), before it runs
and on what it returns, so a function of one's own that breaks the loop's protocol is named where it does.

``check_learn`` and ``check_make_env`` read a function's signature against the loop's call
(``LEARN_CALL``, ``make_env(blocks)``) before anything runs; ``check_policy`` reads what a learning
function returned where the loop uses it. ``learner_name`` is what their errors call a plug-in.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from kb.types import TABLE, Action, Block, State
from learner.protocol import call_refused, finite_number, shown
from learner.qlearning import learn_policy

LEARN_CALL = "learn(initial, goal, legal, source, config, rng, *, n_blocks, combiner, human, on_episode)"
"""How the loop calls a learning function of one's own (``learn=``; docs/loop.md)."""


def learner_name(learn: Callable[..., Any]) -> str:
    """What errors call a learning function (or ``make_env``): its name, else its class's."""
    return getattr(learn, "__name__", type(learn).__name__)


def check_learn(learn: Callable[..., Any]) -> None:
    """``TypeError`` naming a learning function that cannot take the loop's call (``LEARN_CALL``), before
    anything runs; one whose signature Python cannot read (a builtin) is left to the call."""
    if learn is learn_policy:
        return
    why = call_refused(learn, *[None] * 6, n_blocks=None, combiner=None, human=None, on_episode=None)
    if why is not None:
        hint = " (on_progress is passed to learner.qlearning.learn_policy only)" if "on_progress" in why else ""
        raise TypeError(f"learner {learner_name(learn)} cannot take the loop's call {LEARN_CALL}: {why}{hint}")


def check_make_env(make_env: Callable[..., Any]) -> None:
    """``TypeError`` naming a ``make_env`` that cannot take the loop's call ``make_env(blocks)``, before
    anything runs (the environment it returns is checked when made: ``protocol.CheckedEnvironment``)."""
    if not callable(make_env):
        raise TypeError(f"make_env must be a function of the blocks, not {type(make_env).__name__}")
    if (why := call_refused(make_env, ())) is not None:
        raise TypeError(f"make_env {learner_name(make_env)} cannot take the loop's call make_env(blocks) (blocks: "
                        f"a tuple of kb.types.Block, one scene's): {why}")


def _bad_q_entry(q: dict, blocks: tuple[Block, ...]) -> str | None:
    """The first entry of a learner's ``q`` that Algorithm 1 cannot read, described; None when all can:
    a ``State`` of the scene's blocks -> a dict of ``Action``s of its blocks (onto one or the table) ->
    a finite number."""
    names = {b.name for b in blocks}
    for state, row in q.items():
        if not isinstance(state, State):
            return f"the state {shown(repr(state))} (a {type(state).__name__})"
        if set(state.blocks) != names:
            return f"the state {shown(str(state))} (not of the scene's blocks {', '.join(sorted(names))})"
        if not isinstance(row, dict):
            return f"the row {shown(repr(row))} (a {type(row).__name__}, not a dict) for the state {state}"
        for action, value in row.items():
            if not isinstance(action, Action) or action.block not in names \
                    or (action.target != TABLE and action.target not in names):
                return f"the action {shown(repr(action))} (a {type(action).__name__}) in the state {state}"
            if not finite_number(value):
                return f"the value {shown(repr(value))} for {action} in the state {state}"
    return None


def check_policy(policy: Any, learn: Callable[..., Any], blocks: tuple[Block, ...], *, calls: int) -> None:
    """``TypeError`` naming a learning function ``learn`` (``learn=``, docs/loop.md) whose ``policy``
    the loop cannot use: ``q`` a mapping of the scene's states to mappings of its puts to numbers,
    ``episodes`` a count, ``episode_rewards`` one per episode, ``episode_goals`` (if any) a boolean
    per episode, and ``calls``, how many times it called ``on_episode``, none or one per episode (with
    none, the loop takes ``episode_rewards`` as the learning curve)."""
    name = learner_name(learn)
    episodes, rewards = getattr(policy, "episodes", None), getattr(policy, "episode_rewards", None)
    if not isinstance(getattr(policy, "q", None), dict) or isinstance(episodes, bool) \
            or not isinstance(episodes, int) or episodes < 0 or not isinstance(rewards, (list, tuple)):
        raise TypeError(f"learner {name} returned {type(policy).__name__}: expected an object with q (a dict "
                        "state -> action -> value), episodes (a count) and episode_rewards (a list), as "
                        "learner.qlearning.learn_policy returns")
    if len(rewards) != episodes:
        raise TypeError(f"learner {name} returned episodes {episodes} and {len(rewards)} episode_rewards: "
                        "expected one reward per episode (episodes counts the episodes it ran)")
    if calls and calls != episodes:
        raise TypeError(f"learner {name} returned episodes {episodes} but called on_episode {calls} times: "
                        "expected one call per episode, or none (its episode_rewards are then the curve)")
    goals = getattr(policy, "episode_goals", None)
    if goals is not None and (not isinstance(goals, (list, tuple)) or len(goals) not in (0, episodes)
                              or not all(isinstance(g, (bool, np.bool_)) for g in goals)):
        raise TypeError(f"learner {name} returned episode_goals {shown(repr(goals))}: expected a list of "
                        f"{episodes} booleans (whether each episode ended in the goal), empty, or none")
    if learn is not learn_policy and (bad := _bad_q_entry(policy.q, blocks)) is not None:
        raise TypeError(f"learner {name} returned q with {bad}: expected a dict kb.types.State -> "
                        "dict kb.types.Action -> number over the scene's blocks (Algorithm 1's utility "
                        "table is built from it), as learner.qlearning.learn_policy returns")
