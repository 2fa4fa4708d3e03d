"""The simulated trainer's attention over time (feedback.trainer): the first step is judged rested,
fatigue tires advice as it tires feedback, and advice draws from its own random stream."""
from __future__ import annotations

import numpy as np

from feedback.trainer import Trainer, TrainerParams
from kb.types import TABLE, Action, State
from tests.feedback.blocks_world import DISTANCE, GOAL, transition

PAIR = State.from_mapping({"b1": "b2", "b2": TABLE, "b3": TABLE})
TABLE_ALL = State.all_on_table(("b1", "b2", "b3"))
DOOMED = Action("b1", "b3")
FAILED = transition(0, TABLE_ALL, Action("b1", "b2"), failed=True)  # judged -1 on its outcome


def test_the_first_step_is_judged_with_the_rested_rate():
    """probability_at(n) is the rate after n observed steps: the first step sees probability_at(0) = L."""
    params = TrainerParams(feedback_probability=1.0, fatigue=0.999)  # rested 1.0, then 0.001
    given = 0
    for seed in range(40):
        trainer = Trainer(params, GOAL, np.random.default_rng(seed), DISTANCE.get)
        trainer.observe(FAILED)
        given += trainer.signals_given
    assert given == 40


def test_fatigue_tires_advice_as_it_tires_feedback():
    params = TrainerParams(advice=1.0, advice_consistency=1.0, fatigue=0.5)
    trainer = Trainer(params, GOAL, np.random.default_rng(0), DISTANCE.get, foresee=lambda a, _s: a == DOOMED)
    for i in range(60):  # attention 0.5 ** 60: nothing left
        trainer.observe(transition(i, PAIR, Action("b1", "b3"), failed=False))
    assert sum(trainer.advise(100 + i, PAIR, DOOMED) is not None for i in range(200)) == 0


def test_advice_draws_leave_the_feedback_stream_alone():
    """The module docstring: advice draws from its own stream, so asking for advice does not change
    which steps get feedback (common random numbers)."""
    params = TrainerParams(feedback_probability=0.5, advice=0.5)
    steps = [transition(i, TABLE_ALL, Action("b1", "b2"), failed=True) for i in range(200)]
    plain = Trainer(params, GOAL, np.random.default_rng(3), DISTANCE.get, foresee=lambda a, _s: a == DOOMED)
    asked = Trainer(params, GOAL, np.random.default_rng(3), DISTANCE.get, foresee=lambda a, _s: a == DOOMED)
    for t in steps:
        plain.observe(t)
        asked.advise(t.step, PAIR, DOOMED)
        asked.observe(t)
    fed = [s for s in asked.signals if s.reason != "advice"]
    assert [s.step for s in plain.signals] == [s.step for s in fed]
