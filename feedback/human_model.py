"""The learner's model of the human's feedback per (state, action): TAMER's H-hat.

TAMER (Knox & Stone 2009) fits H-hat by regression on credit-weighted samples:
each event says "the human meant ``sign`` for this step, with credit weight ``w``".
For a table, the least-squares fit is the credit-weighted mean of the signs,
``sum(value) / sum(|value|)``, in [-1, 1]. ``prior_weight`` adds that much weight
of a 0 label, shrinking estimates built on little feedback towards 0 (0 = none).

Alongside it the model counts labels for policy shaping: Griffith et al. 2013's
Delta(s, a) is the number of positive minus the number of negative labels. A press the
trainer's credit window spreads over several steps is one label in all, so each step
gets its share (``weighted_delta``, the sum of the credit-weighted values; with a window
of 1 it is the plain count ``delta``). ``arrays`` hands the combiners the weighted one:
otherwise a press spread over w steps would count w times, and twice for a pair that
appears twice in the window, making policy shaping over-confident.

What the labels are kept by is ``key(state, action)``: the concrete pair by default (the
paper's table). With ``features(state, action)`` (a set of hashable features of the put) H-hat
generalises, as TAMER's does by linear function approximation over features (Knox & Stone 2009):
``h`` is a ridge regression (penalty ``ridge``) of the keys' label means, weighted by their label
weight, on indicator features, clipped to [-1, 1]; so a few "no"s to putting blocks on triangles
speak for every put onto a triangle. The relational learner passes the rule language's literals
of the put (``learner.relational``). Griffith's Delta stays a count of labels per key.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from feedback.events import FeedbackEvent
from kb.types import Action, State

MAX_ROWS = 20_000  # rows of ``HumanModel.arrays`` kept between two feedback updates


@dataclass
class _Stats:
    value_sum: float = 0.0
    weight_sum: float = 0.0
    positive: int = 0
    negative: int = 0


class HumanModel:
    """Running per-(state, action) estimates of the human's feedback."""

    def __init__(self, prior_weight: float = 0.0, key: Callable[[State, Action], Hashable] | None = None,
                 features: Callable[[State, Action], Iterable[Hashable]] | None = None, ridge: float = 1.0,
                 keys: Callable[[State, Sequence[Action]], Sequence[Hashable]] | None = None) -> None:
        if prior_weight < 0:
            raise ValueError(f"prior_weight must be >= 0, got {prior_weight}")
        if ridge <= 0:
            raise ValueError(f"ridge must be > 0, got {ridge}")
        self.prior_weight = prior_weight
        self.key: Callable[[State, Action], Hashable] = key or _pair
        self.keys = keys  # optional: the keys of a state's puts at once (the same as ``key`` on each)
        self.features = features
        self.ridge = ridge
        self._stats: dict[Hashable, _Stats] = {}
        self._states: set[State] = set()
        self.events_used = 0
        self._phi: dict[Hashable, frozenset] = {}   # features of each labelled key
        self._fitted: tuple[float, dict[Hashable, float]] | None = None  # (intercept, weights); None: refit
        self._h: dict[Hashable, float] = {}          # H of keys since the last fit
        self._rows: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}  # ``arrays`` by keys, since the last update
        # the same rows by the identity of a keys tuple ``keys`` hands again (the relational learner keeps one
        # per described state): found without hashing every key of it; it holds the tuples ``_rows`` holds
        self._same: dict[int, tuple[tuple, np.ndarray, np.ndarray]] = {}

    def update(self, events: Iterable[FeedbackEvent]) -> None:
        """Fold feedback events in (events with value 0 are ignored)."""
        for event in events:
            if event.value == 0:
                continue
            key = self.key(event.state, event.action)
            stats = self._stats.setdefault(key, _Stats())
            if self.features is not None and key not in self._phi:
                self._phi[key] = frozenset(self.features(event.state, event.action))
            self._fitted = None
            self._rows.clear()
            self._same.clear()
            stats.value_sum += event.value
            stats.weight_sum += abs(event.value)
            if event.value > 0:
                stats.positive += 1
            else:
                stats.negative += 1
            self._states.add(event.state)
            self.events_used += 1

    def h(self, state: State, action: Action) -> float:
        """The estimated human feedback for the pair, in [-1, 1]; 0 without feedback."""
        key = self.key(state, action)
        if self.features is not None:
            return self._generalised(key, state, action)
        stats = self._stats.get(key)
        if stats is None:
            return 0.0
        return stats.value_sum / (stats.weight_sum + self.prior_weight)

    def _generalised(self, key: Hashable, state: State, action: Action) -> float:
        if not self._stats:
            return 0.0
        if self._fitted is None:
            self._fitted, self._h = self._fit(), {}
        if key not in self._h:
            intercept, weights = self._fitted
            phi = self._phi.get(key)
            phi = phi if phi is not None else self.features(state, action)
            self._h[key] = float(np.clip(intercept + sum(weights.get(f, 0.0) for f in phi), -1.0, 1.0))
        return self._h[key]

    def _fit(self) -> tuple[float, dict[Hashable, float]]:
        """Weighted ridge regression of each key's mean label on its indicator features (and an intercept)."""
        keys = list(self._stats)
        names = sorted({f for k in keys for f in self._phi[k]}, key=repr)
        column = {f: j + 1 for j, f in enumerate(names)}
        x = np.zeros((len(keys), len(names) + 1))
        x[:, 0] = 1.0
        for i, k in enumerate(keys):
            x[i, [column[f] for f in self._phi[k]]] = 1.0
        weight = np.array([self._stats[k].weight_sum for k in keys])
        target = np.array([self._stats[k].value_sum for k in keys]) / weight
        penalty = self.ridge * np.eye(len(names) + 1)
        penalty[0, 0] = 1e-9  # the intercept (the trainer's overall lean) is not shrunk
        beta = np.linalg.solve(x.T @ (weight[:, None] * x) + penalty, x.T @ (weight * target))
        return float(beta[0]), {f: float(beta[column[f]]) for f in names}

    def delta(self, state: State, action: Action) -> int:
        """Positive minus negative labels (Griffith et al. 2013's Delta)."""
        stats = self._stats.get(self.key(state, action))
        return 0 if stats is None else stats.positive - stats.negative

    def weighted_delta(self, state: State, action: Action) -> float:
        """The credit-weighted Delta: the sum of the event values (equals ``delta`` with credit_window 1)."""
        stats = self._stats.get(self.key(state, action))
        return 0.0 if stats is None else stats.value_sum

    def count(self, state: State, action: Action) -> int:
        """Feedback events received for the pair."""
        stats = self._stats.get(self.key(state, action))
        return 0 if stats is None else stats.positive + stats.negative

    def has_feedback(self, state: State) -> bool:
        """Some action in ``state`` has received feedback."""
        return state in self._states

    def arrays(self, state: State, actions: Sequence[Action]) -> tuple[np.ndarray, np.ndarray]:
        """``(h, delta)`` aligned with ``actions``, ready for a combiner (delta credit-weighted)."""
        if not self._stats:
            return np.zeros(len(actions)), np.zeros(len(actions))
        keys = self.keys(state, actions) if self.keys is not None else [self.key(state, a) for a in actions]
        same = self._same.get(id(keys))
        if same is not None and same[0] is keys:
            return same[1].copy(), same[2].copy()
        row = tuple(keys)
        known = self._rows.get(row)  # the same keys give the same row until the next feedback
        if known is not None:
            if row is keys:
                self._remember(keys, known)
            return known[0].copy(), known[1].copy()
        h, delta = np.zeros(len(actions)), np.zeros(len(actions))
        for i, (action, key) in enumerate(zip(actions, keys)):
            stats = self._stats.get(key)
            if self.features is not None:
                h[i] = self._generalised(key, state, action)
            elif stats is not None:
                h[i] = stats.value_sum / (stats.weight_sum + self.prior_weight)
            if stats is not None:
                delta[i] = stats.value_sum
        if len(self._rows) >= MAX_ROWS:
            self._rows.clear()
            self._same.clear()
        self._rows[row] = known = (h.copy(), delta.copy())
        if row is keys:
            self._remember(keys, known)
        return h, delta

    def _remember(self, keys: tuple, row: tuple[np.ndarray, np.ndarray]) -> None:
        """Keep ``row`` by the identity of ``keys`` too (at most ``MAX_ROWS`` of them, as ``_rows``)."""
        if len(self._same) >= MAX_ROWS:
            self._same.clear()
        self._same[id(keys)] = (keys, *row)

    def __len__(self) -> int:
        """Number of keys (by default (state, action) pairs) with feedback."""
        return len(self._stats)


def _pair(state: State, action: Action) -> tuple[State, Action]:
    return state, action
