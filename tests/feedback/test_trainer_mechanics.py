"""How the trainer delivers its signals: seeding, delay and credit window, episode ends, knowledge."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from feedback.events import FeedbackEvent, Transition
from feedback.trainer import PRESETS, Trainer, TrainerParams
from kb.types import TABLE, Action, State
from tests.feedback.blocks_world import DISTANCE, GOAL, stream, transition

TABLE_ALL = State.all_on_table(("b1", "b2", "b3"))
PAIR = State.from_mapping({"b1": "b2", "b2": TABLE, "b3": TABLE})


def feed(trainer: Trainer, transitions: list[Transition], episode_length: int = 0) -> list[FeedbackEvent]:
    events: list[FeedbackEvent] = []
    for i, t in enumerate(transitions):
        events.extend(trainer.observe(t))
        if episode_length and (i + 1) % episode_length == 0:
            events.extend(trainer.end_episode())
    events.extend(trainer.end_episode())
    return events


def sample(n: int = 500, seed: int = 0) -> list[Transition]:
    return list(stream(np.random.default_rng(seed), n))


def test_same_seed_same_stream_different_seed_different_stream() -> None:
    params = PRESETS["non-expert"]
    runs = [feed(Trainer(params, GOAL, np.random.default_rng(seed), DISTANCE.get), sample(), 10)
            for seed in (3, 3, 4)]
    assert runs[0] == runs[1]
    assert runs[0] != runs[2]
    assert len(runs[0]) > 0


def test_parameters_change_signs_not_which_steps_get_attention() -> None:
    """Five uniforms per step whatever happens: paired comparisons share their random numbers."""
    honest = Trainer(TrainerParams(feedback_probability=0.5), GOAL, np.random.default_rng(9), DISTANCE.get)
    liar = Trainer(TrainerParams(feedback_probability=0.5, consistency=0.0), GOAL, np.random.default_rng(9),
                   DISTANCE.get)
    transitions = sample()
    a, b = feed(honest, transitions), feed(liar, transitions)
    assert [(e.step, e.delivered_step) for e in a] == [(e.step, e.delivered_step) for e in b]
    assert all(x.value == -y.value for x, y in zip(a, b, strict=True))


def test_a_delayed_signal_is_spread_over_the_credit_window() -> None:
    params = TrainerParams(delay_min=2, delay_max=2, credit_window=3)
    trainer = Trainer(params, GOAL, np.random.default_rng(0), DISTANCE.get)
    failed = transition(10, TABLE_ALL, Action("b1", "b2"), failed=True)  # -1
    sideways_1 = transition(11, PAIR, Action("b1", "b3"), failed=False)  # neutral
    other_pair = State.from_mapping({"b1": "b3", "b2": TABLE, "b3": TABLE})
    sideways_2 = transition(12, other_pair, Action("b1", "b2"), failed=False)  # neutral
    assert trainer.observe(failed) == []
    assert trainer.observe(sideways_1) == []
    events = trainer.observe(sideways_2)
    assert [(e.delivered_step, e.step, e.action, e.value) for e in events] == [
        (12, 10, failed.action, pytest.approx(-1 / 3)),
        (12, 11, sideways_1.action, pytest.approx(-1 / 3)),
        (12, 12, sideways_2.action, pytest.approx(-1 / 3)),
    ]
    assert sum(e.value for e in events) == pytest.approx(-1.0)
    assert trainer.signals[0].delay == 2 and trainer.signals[0].step == 10
    assert (trainer.signals_given, trainer.events_given) == (1, 3)


def test_episode_end_flushes_late_signals_over_the_steps_that_exist() -> None:
    params = TrainerParams(delay_min=3, delay_max=3, credit_window=4)
    trainer = Trainer(params, GOAL, np.random.default_rng(0), DISTANCE.get)
    closer = transition(0, TABLE_ALL, Action("b1", "b2"), failed=False)  # +1, due at step 3
    goal = transition(1, PAIR, Action("b3", "b1"), failed=False)  # +1, due at step 4
    assert trainer.observe(closer) == [] and trainer.observe(goal) == []
    flushed = trainer.end_episode()
    assert [(e.delivered_step, e.step, e.value) for e in flushed] == [
        (1, 0, 0.5), (1, 1, 0.5), (1, 0, 0.5), (1, 1, 0.5)]
    assert [s.delay for s in trainer.signals] == [1, 0]
    assert trainer.end_episode() == []
    # The next episode starts afresh: no credit reaches back into the last one.
    events = trainer.observe(transition(0, PAIR, Action("b3", "b1"), failed=False)) + trainer.end_episode()
    assert [(e.step, e.state, e.value) for e in events] == [(0, PAIR, 1.0)]


def test_every_signal_credits_exactly_its_sign() -> None:
    params = dataclasses.replace(PRESETS["lazy"], fatigue=0.0)
    trainer = Trainer(params, GOAL, np.random.default_rng(1), DISTANCE.get)
    events = feed(trainer, sample(2000, seed=1), episode_length=7)
    by_delivery: dict[int, float] = {}
    for e in events:
        assert e.step <= e.delivered_step
        by_delivery[e.delivered_step] = by_delivery.get(e.delivered_step, 0.0) + e.value
    expected: dict[int, float] = {}
    for s in trainer.signals:
        expected[s.delivered_step] = expected.get(s.delivered_step, 0.0) + s.sign
    assert by_delivery.keys() == expected.keys()
    assert all(by_delivery[k] == pytest.approx(v) for k, v in expected.items())
    assert trainer.events_given == len(events)
    assert trainer.observed == 2000


def test_known_rules_are_judged_with_certainty() -> None:
    forbidden_put = transition(0, TABLE_ALL, Action("b1", "b2"), failed=True)

    def forbids(action: Action, state: State) -> bool:
        return action.target == "b2"

    sure = Trainer(TrainerParams(consistency=0.0, bias=1.0, knowledge="all"), GOAL, np.random.default_rng(0),
                   DISTANCE.get, forbids)
    unsure = Trainer(TrainerParams(consistency=0.0, certain_of_knowledge=False, knowledge="all"), GOAL,
                     np.random.default_rng(0), DISTANCE.get, forbids)
    assert [e.value for e in sure.observe(forbidden_put)] == [-1.0]
    assert [e.value for e in unsure.observe(forbidden_put)] == [1.0]
    assert sure.signals[0].reason == "forbidden"


def test_silent_trainer_says_nothing() -> None:
    trainer = Trainer(TrainerParams(feedback_probability=0.0, bias=1.0), GOAL, np.random.default_rng(0))
    assert feed(trainer, sample(200)) == []
    assert trainer.signals_given == 0 and trainer.observed == 200


# -- advice before the act -------------------------------------------------------------------------

DOOMED = Action("b1", "b3")  # the put this test's trainer believes will fail
GOOD = Action("b1", TABLE)


def advised(params: TrainerParams, action: Action, n: int = 4000, seed: int = 5, **kwargs) -> int:
    trainer = Trainer(params, GOAL, np.random.default_rng(seed), DISTANCE.get,
                      foresee=lambda a, _s: a == DOOMED, **kwargs)
    return sum(trainer.advise(i, PAIR, action) is not None for i in range(n))


@pytest.mark.parametrize(("advice", "consistency"), [(1.0, 1.0), (0.5, 0.8), (0.5, 0.2)])
def test_advice_says_no_to_doomed_puts_at_its_rate_and_wrongly_to_good_ones(advice: float,
                                                                           consistency: float) -> None:
    params = TrainerParams(advice=advice, advice_consistency=consistency)
    n = 4000
    for action, p in ((DOOMED, advice * consistency), (GOOD, advice * (1 - consistency))):
        hits = advised(params, action, n)
        se = (p * (1 - p) / n) ** 0.5
        assert abs(hits / n - p) <= 4 * se + 1e-12, (action, hits / n, p)


def test_a_veto_is_a_minus_one_label_and_a_signal() -> None:
    params = dataclasses.replace(PRESETS["non-expert"], advice=1.0, advice_consistency=1.0)
    trainer = Trainer(params, GOAL, np.random.default_rng(2), DISTANCE.get, foresee=lambda a, _s: a == DOOMED)
    event = trainer.advise(7, PAIR, DOOMED)
    assert event == FeedbackEvent(delivered_step=7, step=7, state=PAIR, action=DOOMED, value=-1.0)
    assert trainer.vetoes == 1 and trainer.signals[-1].reason == "advice" and trainer.signals[-1].correct == -1
    assert trainer.advise(8, PAIR, GOOD) is None
    # that advice leaves the feedback stream alone: tests/feedback/test_trainer_attention.py


def test_no_advice_without_a_model_of_what_fails() -> None:
    trainer = Trainer(TrainerParams(advice=1.0), GOAL, np.random.default_rng(0), DISTANCE.get)
    assert trainer.advise(0, PAIR, DOOMED) is None and trainer.vetoes == 0


def test_a_rule_it_knows_makes_its_advice_certain() -> None:
    params = TrainerParams(advice=1.0, advice_consistency=0.0)
    assert advised(params, DOOMED, 200, forbidden=lambda a, _s: a == DOOMED) == 200
    assert advised(params, DOOMED, 200) == 0
