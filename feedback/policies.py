"""Action distributions over an array of values: the building blocks of the combiners.

All functions take 1-D arrays aligned with the legal actions and return a
probability vector that sums to 1. Ties for the best value are broken uniformly
(values within a relative 1e-9 of the maximum count as tied, so that
``Q + beta * H`` sums that differ only by rounding do not break a tie).
"""

from __future__ import annotations

import math

import numpy as np

_TIE_TOLERANCE = 1e-9
_SUM_TOLERANCE = math.sqrt(np.finfo(np.float64).eps)  # numpy's own check that probabilities sum to 1


def draw_action(rng: np.random.Generator, combiner, q: np.ndarray, *args) -> int:
    """An action drawn from ``combiner.action_probabilities(q, *args)``: one probability per action of
    ``q``, else a ``ValueError`` naming the combiner (a combiner of one's own is checked here, where its
    vector is used)."""
    p = combiner.action_probabilities(q, *args)
    try:
        if len(p) != len(q):
            raise ValueError(f"{len(p)} probabilities for {len(q)} actions")
        return draw(rng, p)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"combiner {type(combiner).__name__}.action_probabilities: {exc}") from None


def draw(rng: np.random.Generator, p) -> int:
    """An index drawn from the probability vector ``p``: the same index as ``rng.choice(len(p), p=p)``,
    from the same single uniform draw, so a run repeats exactly either way.

    ``Generator.choice`` accumulates ``p`` in order, divides by the total, draws one ``random()`` and
    takes the first index whose cumulative value exceeds it; this does the same float operations in
    order, without the array set-up that costs about 20 µs a call (the learner draws once per step).
    """
    values = p.tolist() if isinstance(p, np.ndarray) else [float(x) for x in p]
    if not values:
        raise ValueError("cannot draw from an empty probability vector")
    cumulative, total = [], 0.0
    for x in values:
        if not x >= 0.0:  # negative, or NaN
            raise ValueError(f"probabilities must be non-negative, got {x}")
        total += x
        cumulative.append(total)
    if abs(total - 1.0) > _SUM_TOLERANCE:
        raise ValueError(f"probabilities do not sum to 1 (sum {total})")
    u = rng.random()
    for i, c in enumerate(cumulative):
        if c / total > u:
            return i
    return len(values) - 1  # not reached: the last cumulative value divided by itself is 1 > u


def best_mask(values: np.ndarray) -> np.ndarray:
    """Boolean mask of the actions whose value is (within rounding) the maximum."""
    values = np.asarray(values, dtype=float)
    top = float(np.max(values))
    return values >= top - _TIE_TOLERANCE * max(1.0, abs(top))


def greedy(values: np.ndarray) -> np.ndarray:
    """Uniform over the best actions."""
    mask = best_mask(values)
    return mask / mask.sum()


def epsilon_greedy(values: np.ndarray, epsilon: float, explore: np.ndarray | None = None) -> np.ndarray:
    """With probability ``epsilon`` an exploratory action, else a best one.

    The exploratory action is uniformly random, or drawn from ``explore`` (a probability vector
    aligned with ``values``: the relational learner's explorer says where exploring is worth it).
    """
    if not 0.0 <= epsilon <= 1.0:
        raise ValueError(f"epsilon must lie in [0, 1], got {epsilon}")
    if explore is None:
        return epsilon / len(values) + (1.0 - epsilon) * greedy(values)
    return epsilon * np.asarray(explore, dtype=float) + (1.0 - epsilon) * greedy(values)


def boltzmann(values: np.ndarray, temperature: float) -> np.ndarray:
    """Softmax of ``values / temperature`` (shifted by the maximum for stability)."""
    if temperature <= 0:
        raise ValueError(f"temperature must be > 0, got {temperature}")
    z = (np.asarray(values, dtype=float) - np.max(values)) / temperature
    weights = np.exp(z)
    return weights / weights.sum()


def feedback_optimality(delta: np.ndarray, consistency: float) -> np.ndarray:
    """Griffith et al. 2013: P(a is optimal | Delta) = C^Delta / (C^Delta + (1 - C)^Delta).

    Written as the logistic ``1 / (1 + ((1 - C) / C)^Delta)`` so that large |Delta|
    does not overflow; C = 1 (or 0) gives 1/0 for positive/negative Delta and 0.5 at 0.
    """
    delta = np.asarray(delta, dtype=float)
    if not 0.0 <= consistency <= 1.0:
        raise ValueError(f"consistency must lie in [0, 1], got {consistency}")
    if consistency in (0.0, 1.0):
        sign = np.sign(delta) if consistency == 1.0 else -np.sign(delta)
        return 0.5 + 0.5 * sign
    log_odds = np.log(consistency) - np.log1p(-consistency)
    return 0.5 * (1.0 + np.tanh(0.5 * delta * log_odds))  # logistic(delta * log_odds)
