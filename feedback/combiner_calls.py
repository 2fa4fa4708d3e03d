"""The learner's calls into a combiner that return values, checked where they are used.

A combiner of one's own (``feedback.Combiner`` subclassed, or any object with its methods) is
told in one line which method returned what, instead of a numpy or arithmetic error deep in the
Q-update, or a NaN that surfaces steps later as a bad action probability. The behaviour policy's
vector is checked where it is drawn from (``feedback.policies.draw_action``).
"""

from __future__ import annotations

import inspect
import math
from typing import Any

import numpy as np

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
    ``TypeError`` naming the combiner and the method; checked once, before the first episode."""
    who = type(combiner).__name__
    for method, (args, kwargs) in _CALLS.items():
        call = getattr(combiner, method, None)
        if not callable(call):
            raise TypeError(f"combiner {who} has no method {method}{_SHOWN[method]}, which the learner calls")
        try:
            signature = inspect.signature(call)
        except (TypeError, ValueError):  # a builtin or C callable without a signature: called as it is
            continue
        try:
            signature.bind(*args, **kwargs)
        except TypeError as exc:
            raise TypeError(f"combiner {who}.{method}{signature} cannot be called as {method}"
                            f"{_SHOWN[method]}: {exc}") from None


def checked_target(combiner: Any, env_reward: float, h: float) -> float:
    """``combiner.target_reward(env_reward, h)`` as a finite float."""
    value = combiner.target_reward(env_reward, h)
    if (isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
            and math.isfinite(value)):
        return float(value)
    raise ValueError(f"combiner {type(combiner).__name__}.target_reward returned {_short(value)}: "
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
    shown = f"shape {array.shape}" if isinstance(values, np.ndarray) and array.shape != np.shape(q) else _short(values)
    raise ValueError(f"combiner {type(combiner).__name__}.bootstrap_values returned {shown}: expected "
                     f"{len(q)} values, one per action of the next state, the largest finite")


def _short(value: Any, limit: int = 80) -> str:
    shown = " ".join(repr(value).split())
    return shown if len(shown) <= limit else shown[:limit - 3] + "..."
