"""The simulated non-expert trainer: watches each executed put and may press + or -.

The trainer first judges a put as an attentive, consistent person with its
knowledge would (``feedback.judgment.judge``), then applies its irrationalities
(``TrainerParams``): it may not be paying attention (sparsity, fatigue), it may
lean to one sign (bias), it may get the sign wrong (consistency), and its signal
arrives some steps late, when the learner can only spread it over the recent
steps (TAMER's credit assignment, Knox & Stone 2009).

Advice before the act (``advise``): before a put runs, the trainer may say "no" to it, when it
believes the put will fail (``foresee``: what physics alone does and the hidden rules it knows)
and, with ``1 - advice_consistency``, wrongly. A veto is a signal the robot heeds: the put is
not made, and the learner folds the "no" into its human model like any -1.

Randomness: exactly six uniforms are drawn per observed step, whatever happens,
so two trainers with the same seed but different parameters see the same random
numbers on the same steps (common random numbers for paired comparisons). Advice
draws two per put it is asked about, from its own stream (spawned from the
trainer's generator, which that leaves untouched), and only when ``advice > 0``.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from feedback.events import FeedbackEvent, Signal, Transition
from feedback.judgment import Judgment, judge
from feedback.trainer_params import (
    ALIASES,
    DEFAULT_PRESET,
    PRESETS,
    ParamError,
    TrainerParams,
    make_trainer_params,
)
from kb.types import Action, Goal, State

__all__ = ["ALIASES", "DEFAULT_PRESET", "PRESETS", "ParamError", "Trainer", "TrainerParams",
           "make_trainer_params"]

_DRAWS_PER_STEP = 6  # attention, myopia, equal, bias, consistency, delay
_PROGRESS = ("closer", "farther")  # the judgments about progress alone, which "equal" may drop


@dataclass(frozen=True)
class _Pending:
    """A signal decided but not yet delivered."""

    position: int  # index of the judged step within the episode
    due: int  # position at which it arrives
    step: int
    sign: int
    correct: int
    reason: str
    biased: bool


class Trainer:
    """A simulated person giving sparse, possibly wrong, possibly late +/- feedback.

    ``distance(state)`` is the optimal number of puts from ``state`` to the goal under
    the true dynamics (``None`` when unreachable); ``forbidden(action, state)`` says a
    hidden rule the trainer knows (``params.knowledge``) forbids the put; ``foresee(action,
    state)`` says the trainer believes the put will fail (physics it knows, or a known rule),
    for its advice. All are built by the caller; without them the trainer judges outcomes
    only and gives no advice.
    """

    def __init__(self, params: TrainerParams, goal: Goal, rng: np.random.Generator,
                 distance: Callable[[State], int | None] | None = None,
                 forbidden: Callable[[Action, State], bool] | None = None,
                 foresee: Callable[[Action, State], bool] | None = None) -> None:
        self.params = params
        self.goal = goal
        self._rng = rng
        self._advice_rng = rng.spawn(1)[0]
        self._distance = distance
        self._forbidden = forbidden
        self._foresee = foresee
        self.vetoes = 0  # puts the trainer said "no" to before they were made
        self._recent: deque[Transition] = deque(maxlen=params.credit_window)
        self._pending: list[_Pending] = []
        self._position = 0  # observed steps in the current episode
        self._signals: list[Signal] = []
        self.observed = 0  # observed steps over the trainer's lifetime (drives fatigue)
        self.events_given = 0  # FeedbackEvents returned (one signal gives up to credit_window)

    @property
    def signals(self) -> tuple[Signal, ...]:
        """Every signal delivered so far, in order of delivery."""
        return tuple(self._signals)

    @property
    def signals_given(self) -> int:
        """Button presses so far: the human's effort."""
        return len(self._signals)

    def observe(self, transition: Transition) -> list[FeedbackEvent]:
        """Watch one executed put; return the events delivered during it (possibly about earlier steps)."""
        u_attend, u_myopic, u_equal, u_bias, u_consistent, u_delay = self._rng.random(_DRAWS_PER_STEP)
        params = self.params
        attending = u_attend < params.probability_at(self.observed)
        self.observed += 1
        position = self._position
        self._position += 1
        self._recent.append(transition)
        if attending:
            judgment = judge(transition, myopic=u_myopic < params.myopia, goal=self.goal,
                             distance=self._distance, forbidden=self._forbidden)
            if judgment.reason in _PROGRESS and u_equal < params.equal:
                judgment = Judgment(0, "equal")  # no preference: one put's progress is too small to press for
            signal = self._decide(judgment, u_bias, u_consistent)
            if signal is not None:
                sign, biased = signal
                span = params.delay_max - params.delay_min + 1
                delay = params.delay_min + min(int(u_delay * span), span - 1)
                self._pending.append(_Pending(position, position + delay, transition.step, sign,
                                              judgment.sign, judgment.reason, biased))
        return self._deliver(lambda pending: pending.due <= position)

    def advise(self, step: int, state: State, action: Action) -> FeedbackEvent | None:
        """Before ``action`` is made in ``state``: the trainer's "no" (a -1 event for the put), or None.

        With probability ``advice`` (times the attention fatigue leaves) the trainer speaks up; it
        is right with probability ``advice_consistency`` (always, about a put a rule it knows
        forbids, when ``certain_of_knowledge``): right is a "no" to a put it believes will fail and
        silence about one it believes will succeed.
        """
        params = self.params
        if params.advice <= 0 or self._foresee is None:
            return None
        u_attend, u_right = self._advice_rng.random(2)
        if u_attend >= params.advice * params.attention_at(self.observed):
            return None
        doomed = self._foresee(action, state)
        certain = params.certain_of_knowledge and self._forbidden is not None and self._forbidden(action, state)
        if doomed != (certain or u_right < params.advice_consistency):
            return None  # a doomed put it rightly stops is the case doomed == right
        self.vetoes += 1
        self._signals.append(Signal(step=step, delivered_step=step, delay=0, sign=-1, correct=-1 if doomed else 0,
                                    reason="advice", biased=False))
        return FeedbackEvent(delivered_step=step, step=step, state=state, action=action, value=-1.0)

    def end_episode(self) -> list[FeedbackEvent]:
        """Deliver every pending signal now, at the episode's last step, and start afresh."""
        events = self._deliver(lambda pending: True)
        self._recent.clear()
        self._pending.clear()
        self._position = 0
        return events

    def _decide(self, judgment: Judgment, u_bias: float, u_consistent: float) -> tuple[int, bool] | None:
        """The sign given for one attended step (and whether bias chose it), or None for silence."""
        params = self.params
        if judgment.certain and params.certain_of_knowledge:
            return judgment.sign, False
        if u_bias < abs(params.bias):
            return (1 if params.bias > 0 else -1), True
        if judgment.sign == 0:
            return None
        return (judgment.sign if u_consistent < params.consistency else -judgment.sign), False

    def _deliver(self, due: Callable[[_Pending], bool]) -> list[FeedbackEvent]:
        """Credit every due signal over the window of recent steps ending now."""
        if not self._recent:
            return []
        arrived = [p for p in self._pending if due(p)]
        if not arrived:
            return []
        self._pending = [p for p in self._pending if not due(p)]
        now = self._recent[-1]
        window = list(self._recent)  # at most credit_window steps, all of this episode
        weight = 1.0 / len(window)
        events: list[FeedbackEvent] = []
        for pending in arrived:
            self._signals.append(Signal(
                step=pending.step, delivered_step=now.step, delay=self._position - 1 - pending.position,
                sign=pending.sign, correct=pending.correct, reason=pending.reason, biased=pending.biased))
            events.extend(FeedbackEvent(delivered_step=now.step, step=t.step, state=t.state, action=t.action,
                                        value=pending.sign * weight) for t in window)
        self.events_given += len(events)
        return events
