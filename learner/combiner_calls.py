"""The learner's calls into a combiner that return values, checked where they are used.

A combiner of one's own (``feedback.Combiner`` subclassed, or any object with its methods) is
told in one line which method returned what, instead of a numpy or arithmetic error deep in the
Q-update, or a NaN that surfaces steps later as a bad action probability. The behaviour policy's
vector is checked where it is drawn from (``feedback.policies.draw_action``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from learner.protocol import call_refused, finite_number, shown

# What the learner passes to each method, by position (``start_learning`` by keyword).
_CALLS: dict[str, tuple[tuple[Any, ...], dict[str, Any]]] = {
    "target_reward": ((0.0, 0.0), {}),
    "bootstrap_values": ((np.zeros(1), np.zeros(1)), {}),
    "action_probabilities": ((np.zeros(1), np.zeros(1), np.zeros(1), 0.0, None), {}),
    "observe": ((0.0, 0.0, False), {}),
    "start_learning": ((), {"reward_scale": 1.0}),
    "end_episode": ((), {}),
}
_SHOWN = {
    "target_reward": "(env_reward, h)",
    "bootstrap_values": "(q, h)",
    "action_probabilities": "(q, h, delta, epsilon, explore)",
    "observe": "(env_reward, h, had_feedback)",
    "start_learning": "(reward_scale=...)",
    "end_episode": "()",
}


def check_signatures(combiner: Any) -> None:
    """Every method the learner calls exists and takes the arguments it is called with, else a
    ``TypeError`` naming the combiner and the method; checked once, before the first episode.
    ``explore`` is asked of ``action_probabilities`` only where the combiner uses feedback: the
    relational learner passes it once the trainer has spoken."""
    who = type(combiner).__name__
    for method, (args, kwargs) in _CALLS.items():
        call = getattr(combiner, method, None)
        if not callable(call):
            raise TypeError(f"combiner {who} has no method {method}{_SHOWN[method]}, which the learner calls")
        if method == "action_probabilities" and not getattr(combiner, "uses_feedback", True):
            args = args[:-1]
        if (why := call_refused(call, *args, **kwargs)) is not None:
            raise TypeError(f"combiner {who}.{method}{_signature(call)} cannot be called as {method}"
                            f"{_SHOWN[method]}: {why}")


def _signature(call: Any) -> str:
    import inspect

    return str(inspect.signature(call))


def checked_target(combiner: Any, env_reward: float, h: float) -> float:
    """``combiner.target_reward(env_reward, h)`` as a finite float."""
    value = combiner.target_reward(env_reward, h)
    if finite_number(value):
        return float(value)
    raise ValueError(f"combiner {type(combiner).__name__}.target_reward returned {shown(repr(value), 80)}: "
                     f"expected a finite number (the reward in the Q-learning target)")


def checked_bootstrap(combiner: Any, q: np.ndarray, h: np.ndarray) -> float:
    """The maximum of ``combiner.bootstrap_values(q, h)``: one value per next action, the largest finite
    (a NaN anywhere makes it NaN)."""
    values = combiner.bootstrap_values(q, h)
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        array = None
    if array is not None and array.shape == np.shape(q):
        best = float(array.max())
        if math.isfinite(best):
            return best
    wrong_shape = isinstance(values, np.ndarray) and array is not None and array.shape != np.shape(q)
    what = f"shape {array.shape}" if wrong_shape else shown(repr(values), 80)
    raise ValueError(f"combiner {type(combiner).__name__}.bootstrap_values returned {what}: expected "
                     f"{len(q)} values, one per action of the next state, the largest finite")
