"""Cached replays: the majority outcome, and a fault is tried again rather than replayed as a failure."""

from __future__ import annotations

from kb.types import TABLE, Action, Block, Goal, State
from learner.memory import Observed, TransitionMemory
from learner.transitions import TransitionSource
from tests.learner.symbolic_env import FakeOutcome

BLOCKS = (Block("a", "red", "square"), Block("b", "blue", "square"))
START = State.from_mapping({"a": TABLE, "b": TABLE})
PUT = Action("a", "b")
GOAL = Goal("on", relations=(("a", "b"),))


class FaultsOnce:
    """Physics that faults on its first put and then works."""

    def __init__(self) -> None:
        self.executions = 0

    def reset(self, state: State) -> State:
        return state

    def execute(self, action: Action) -> FakeOutcome:
        self.executions += 1
        after = START.apply(action)
        if self.executions == 1:
            return FakeOutcome(action, after, False, START, -100.0, False, fault="mjWARN_BADQACC")
        return FakeOutcome(action, after, True, after, 100.0, True)


def test_a_fault_is_tried_again_in_cached_mode_and_then_replayed_as_physics_answered():
    env = FaultsOnce()
    executor = TransitionSource(env, BLOCKS, GOAL, TransitionMemory(), mode="cached")
    first = executor.step(START, PUT)
    assert first.fault == "mjWARN_BADQACC" and not first.physical
    second = executor.step(START, PUT)  # no evidence yet: physics again
    assert second.succeeded and second.reward == 100.0 and env.executions == 2
    assert executor.step(START, PUT).succeeded and env.executions == 2  # now a replay


def test_a_replay_gives_the_majority_outcome():
    memory = TransitionMemory()
    ok = Observed(START.apply(PUT), 100.0, True, True)
    slid = Observed(START, -100.0, False, False)
    for observed in (ok, ok, slid):  # verification: two successes, then one failure
        record = memory.store((), START, PUT, observed)
    assert record.observed == slid and record.replayed == ok
    record = memory.store((), START, PUT, slid)  # 2 : 2, a tie: the latest
    assert record.replayed == slid


class AdvisesWith:
    """A trainer of one's own whose advice returns ``given``."""

    signals_given = 0

    def __init__(self, given) -> None:
        self.given = given

    def observe(self, transition):
        return []

    def end_episode(self):
        return []

    def advise(self, step, state, action):
        return self.given


def test_advice_that_is_not_one_event_is_named_as_advise_s():
    import pytest

    from feedback import FeedbackEvent, HumanModel, Transition
    from learner.transitions import FeedbackHooks

    event = FeedbackEvent(delivered_step=0, step=0, state=START, action=PUT, value=-1.0)
    for given, shown in (([event], r"\[FeedbackEvent\("), (-1, "-1")):
        hooks = FeedbackHooks(AdvisesWith(given), HumanModel(), Transition)
        source = TransitionSource(FaultsOnce(), BLOCKS, GOAL, TransitionMemory(), mode="cached", feedback=hooks)
        source.start_episode(START)
        with pytest.raises(TypeError, match=rf"^trainer AdvisesWith\.advise returned {shown}.*: expected one "
                                            r"feedback\.FeedbackEvent \(.*\), or None$"):
            source.step(START, PUT)
    hooks = FeedbackHooks(AdvisesWith(event), HumanModel(), Transition)
    source = TransitionSource(FaultsOnce(), BLOCKS, GOAL, TransitionMemory(), mode="cached", feedback=hooks)
    source.start_episode(START)
    assert source.step(START, PUT).vetoed  # one event: a veto
