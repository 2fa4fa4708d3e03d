"""Where the learner's transitions come from (``TransitionSource``): MuJoCo, or the transition memory.

``every-step`` runs every put in physics (the paper as written). ``cached``
runs only transitions the memory has never seen. After each physics-executed
put the trainer (if any) watches and may give feedback; its events go to the
human-reward model.

Before a put would run in MuJoCo, a trainer that gives advice (``Trainer.advise``) may say
"no": the robot heeds it, the put is not made (no physics trial, no memory, no evidence) and the
step returns a ``vetoed`` observation; the "no" goes to the human-reward model as a -1. The robot
remembers it for the episode: choosing the same put in the same layout again returns the veto
without asking (a "no" is one press); the next episode may ask again, so a wrong "no" does not
close a way to the goal for good.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from kb.types import Action, Block, Goal, State, put_error
from learner.memory import Observed, Signature, TransitionMemory, signature
from learner.protocol import FAILURE_REWARD, Environment, NullObserver, Observer, count_of

if TYPE_CHECKING:
    from feedback import HumanModel, Trainer, Transition

UNATTEMPTED_RETRIES = 1  # cached mode: re-executions of a put whose outcome was no evidence


class BudgetSpent(Exception):
    """Learning wanted a MuJoCo put after the physics budget was spent. A learner catches it and returns
    what it has learned (``learner.qlearning.learn_policy`` does); uncaught, it ends the run."""

    def __init__(self, message: str = "the physics budget is spent: a learner catches "
                                      "learner.transitions.BudgetSpent and returns what it has learned so far "
                                      "(learner.qlearning.learn_policy does)") -> None:
        super().__init__(message)


@dataclass
class PhysicsBudget:
    """MuJoCo puts learning may spend (``limit`` 0: no limit); plan executions are not counted."""

    limit: int = 0
    spent: int = 0

    @property
    def reached(self) -> bool:
        return bool(self.limit) and self.spent >= self.limit


@dataclass
class FeedbackHooks:
    """The trainer and the human-reward model of one scene (both from ``feedback``)."""

    trainer: Trainer
    human: HumanModel
    transition_type: type[Transition]  # the event the trainer judges (passed in: one owner of its fields)

    def __post_init__(self) -> None:
        """A trainer of one's own is checked when it is made, not when the run is over (docs/loop.md)."""
        missing = [m for m in ("observe", "end_episode") if not callable(getattr(self.trainer, m, None))]
        if not hasattr(self.trainer, "signals_given"):
            missing.append("signals_given")
        advise = getattr(self.trainer, "advise", None)
        if advise is not None and not callable(advise):
            missing.append("advise (callable, or absent)")
        if missing:
            raise TypeError(f"trainer {type(self.trainer).__name__}: has no {', '.join(missing)} "
                            "(a trainer has observe(transition), end_episode(), signals_given and optionally "
                            "advise(step, state, action); docs/loop.md)")
        self.signals_given()

    def signals_given(self) -> int:
        """The trainer's ``signals_given``, checked to be a count."""
        return count_of(self.trainer, "signals_given", "trainer")


class TransitionSource:
    def __init__(self, env: Environment, blocks: tuple[Block, ...], goal: Goal, memory: TransitionMemory,
                 *, mode: str = "cached", feedback: FeedbackHooks | None = None,
                 observer: Observer | None = None, budget: PhysicsBudget | None = None) -> None:
        if mode not in ("cached", "every-step"):
            raise ValueError(f"physics mode must be cached or every-step, not {mode!r}")
        self.env = env
        self.sig: Signature = signature(blocks)
        self.goal = goal
        self.memory = memory
        self.mode = mode
        self.feedback = feedback
        self.observer = observer or NullObserver()
        self.budget = budget if budget is not None else PhysicsBudget()
        self.faults: list[str] = []
        self.physics_state: State | None = None   # where the physical blocks stand now
        # Configurations physics cannot hold (a block once balanced where it normally
        # slides off): laying them out yields another state, used in their place.
        self._realised: dict[State, State] = {}
        self._step = 0
        self.replayed = False  # whether the last step was a replay from memory (no trainer watched it)
        self.vetoes = 0  # puts the trainer's advice stopped
        self._vetoed: set[tuple[State, Action]] = set()  # ... in this episode, so the trainer is asked once

    def start_episode(self, initial: State) -> None:
        self._vetoed.clear()
        if self.mode == "every-step":
            self.physics_state = self.env.reset(initial)

    def end_episode(self) -> None:
        if self.feedback is not None:
            self._deliver(self.feedback.trainer.end_episode(), "end_episode")
            self.feedback.signals_given()  # a trainer of one's own that miscounts is named after one episode

    def step(self, state: State, action: Action) -> Observed:
        state = self._realised.get(state, state)
        if self.mode == "cached":
            record = self.memory.get(self.sig, state, action)
            # replay what physics answered; an outcome that is no evidence (a MuJoCo fault) is
            # tried again, UNATTEMPTED_RETRIES times at most (an impossible layout stays impossible)
            if record is not None and (record.count > 0 or record.unattempted > UNATTEMPTED_RETRIES):
                self.replayed = True
                return record.replayed
        self.replayed = False
        if self.feedback is not None and put_error(state, action) is None \
                and (veto := self._advice(state, action)) is not None:
            return veto  # decided before any physics: a vetoed put costs no reset either
        # cached: every memorised transition is observed from the same clean layout of its state
        # (after a failure a block may lie toppled, which the symbolic state does not show);
        # every-step: physics goes on from wherever the last put left the blocks, as in the paper.
        if self.mode == "cached" or self.physics_state != state:
            self.physics_state = self.env.reset(state)
            if self.physics_state != state:  # the layout itself did not hold: act from what is there
                self._realised[state] = self.physics_state
                return self.step(self.physics_state, action)
        if self.budget.reached:
            raise BudgetSpent
        if put_error(state, action) is not None:  # impossible from the configuration physics really holds
            observed = Observed(state, FAILURE_REWARD, False, False, None, physical=False)
            self.memory.store(self.sig, state, action, observed)
            return observed
        outcome = self.env.execute(action)
        self.budget.spent += 1
        self.physics_state = outcome.state_after
        observed = Observed.from_outcome(outcome)
        if outcome.fault:
            self.faults.append(f"{action} in {state}: {outcome.fault}")
        self.memory.store(self.sig, state, action, observed)
        if self.feedback is not None:
            transition = self.feedback.transition_type(
                step=self._step, state=state, action=action, expected=outcome.expected,
                next_state=outcome.state_after, succeeded=observed.succeeded, goal_reached=observed.goal_reached)
            self._deliver(self.feedback.trainer.observe(transition), "observe")
        self._step += 1
        return observed

    def _advice(self, state: State, action: Action) -> Observed | None:
        """The trainer's "no" before the put, as a vetoed observation (None: go ahead)."""
        if (state, action) not in self._vetoed:
            advise = getattr(self.feedback.trainer, "advise", None)  # a plug-in trainer need not advise
            event = advise(self._step, state, action) if advise is not None else None
            if event is None:
                return None
            if not _good_event(event):
                raise TypeError(f"trainer {type(self.feedback.trainer).__name__}.advise returned {event!r}: "
                                f"expected one feedback.FeedbackEvent ({_EVENT}), or None")
            self._deliver([event], "advise")
            if not self._heeds(state, action):  # heard (H learns from it), and physics tries the put
                return None
            self._vetoed.add((state, action))
            self.vetoes += 1
        self.replayed = True  # no physics ran and nobody watched an act
        return Observed(state, 0.0, False, False, None, physical=False, vetoed=True)

    def _heeds(self, state: State, action: Action) -> bool:
        """Whether the trainer's "no" to this put stops it (the tabular learner: always)."""
        return True

    def _deliver(self, events: list, method: str) -> None:
        """The trainer's events to H and the telemetry; what is no list of ``FeedbackEvent`` with a finite
        value in [-1, 1] is refused, naming the trainer's method that returned it."""
        if not events:
            return
        items = list(events) if isinstance(events, (list, tuple)) else None
        if items is None or not all(_good_event(e) for e in items):
            what = repr(events) if items is None else \
                f"a list holding {next(e for e in items if not _good_event(e))!r}"  # which of its items
            raise TypeError(f"trainer {type(self.feedback.trainer).__name__}.{method} returned {what}: "
                            f"expected a list of feedback.FeedbackEvent ({_EVENT}), or nothing")
        self.feedback.human.update(items)
        for event in items:
            self.observer.log_feedback(event.value, str(event.action))


_EVENT = "a value in [-1, 1], a kb.types.State and Action"


def _good_event(event: object) -> bool:
    """Whether a trainer's event is one H can learn from: a finite value in [-1, 1] (a signal's sign
    times its credit weight) for a put in a state."""
    value = getattr(event, "value", None)
    return (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
            and -1.0 <= value <= 1.0 and isinstance(getattr(event, "state", None), State)
            and isinstance(getattr(event, "action", None), Action))
