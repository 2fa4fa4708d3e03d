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
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from feedback.events import FeedbackEvent
from kb.types import Action, State


@dataclass
class _Stats:
    value_sum: float = 0.0
    weight_sum: float = 0.0
    positive: int = 0
    negative: int = 0


class HumanModel:
    """Running per-(state, action) estimates of the human's feedback."""

    def __init__(self, prior_weight: float = 0.0) -> None:
        if prior_weight < 0:
            raise ValueError(f"prior_weight must be >= 0, got {prior_weight}")
        self.prior_weight = prior_weight
        self._stats: dict[tuple[State, Action], _Stats] = {}
        self._states: set[State] = set()
        self.events_used = 0

    def update(self, events: Iterable[FeedbackEvent]) -> None:
        """Fold feedback events in (events with value 0 are ignored)."""
        for event in events:
            if event.value == 0:
                continue
            stats = self._stats.setdefault((event.state, event.action), _Stats())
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
        stats = self._stats.get((state, action))
        if stats is None:
            return 0.0
        return stats.value_sum / (stats.weight_sum + self.prior_weight)

    def delta(self, state: State, action: Action) -> int:
        """Positive minus negative labels (Griffith et al. 2013's Delta)."""
        stats = self._stats.get((state, action))
        return 0 if stats is None else stats.positive - stats.negative

    def weighted_delta(self, state: State, action: Action) -> float:
        """The credit-weighted Delta: the sum of the event values (equals ``delta`` with credit_window 1)."""
        stats = self._stats.get((state, action))
        return 0.0 if stats is None else stats.value_sum

    def count(self, state: State, action: Action) -> int:
        """Feedback events received for the pair."""
        stats = self._stats.get((state, action))
        return 0 if stats is None else stats.positive + stats.negative

    def has_feedback(self, state: State) -> bool:
        """Some action in ``state`` has received feedback."""
        return state in self._states

    def arrays(self, state: State, actions: Sequence[Action]) -> tuple[np.ndarray, np.ndarray]:
        """``(h, delta)`` aligned with ``actions``, ready for a combiner (delta credit-weighted)."""
        h = np.array([self.h(state, a) for a in actions], dtype=float)
        delta = np.array([self.weighted_delta(state, a) for a in actions], dtype=float)
        return h, delta

    def __len__(self) -> int:
        """Number of (state, action) pairs with feedback."""
        return len(self._stats)
