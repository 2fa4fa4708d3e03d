"""TAMER's H-hat and Griffith's Delta from feedback events."""

from __future__ import annotations

import numpy as np
import pytest

from feedback.events import FeedbackEvent
from feedback.human_model import HumanModel
from kb.types import Action, State

S = State.all_on_table(("b1", "b2"))
T = State.from_mapping({"b1": "b2", "b2": "table"})
UP, DOWN = Action("b1", "b2"), Action("b1", "table")


def event(state: State, action: Action, value: float) -> FeedbackEvent:
    return FeedbackEvent(delivered_step=0, step=0, state=state, action=action, value=value)


def test_credit_weighted_mean_and_label_counts() -> None:
    model = HumanModel()
    assert (model.h(S, UP), model.delta(S, UP), model.count(S, UP)) == (0.0, 0, 0)
    model.update([event(S, UP, 1.0), event(S, UP, -0.5), event(S, UP, 0.5), event(T, DOWN, -1 / 3)])
    assert model.h(S, UP) == pytest.approx((1.0 - 0.5 + 0.5) / 2.0)
    assert model.delta(S, UP) == 1 and model.count(S, UP) == 3
    assert model.weighted_delta(S, UP) == pytest.approx(1.0)
    assert model.h(T, DOWN) == pytest.approx(-1.0)  # one weak label still says "bad"
    assert model.h(S, DOWN) == 0.0 and model.count(T, UP) == 0
    assert model.has_feedback(S) and model.has_feedback(T)
    assert not model.has_feedback(State.all_on_table(("b9",)))
    assert len(model) == 2 and model.events_used == 4


def test_prior_weight_shrinks_towards_zero() -> None:
    model = HumanModel(prior_weight=1.0)
    model.update([event(S, UP, 1.0)])
    assert model.h(S, UP) == 0.5
    model.update([event(S, UP, 1.0)])
    assert model.h(S, UP) == pytest.approx(2 / 3)
    with pytest.raises(ValueError):
        HumanModel(prior_weight=-1.0)


def test_arrays_align_with_actions() -> None:
    model = HumanModel()
    model.update([event(S, DOWN, -1.0), event(S, DOWN, -1.0), event(S, UP, 0.5)])
    h, delta = model.arrays(S, [UP, DOWN])
    np.testing.assert_allclose(h, [1.0, -1.0])
    np.testing.assert_allclose(delta, [0.5, -2])  # credit-weighted: a half-credited press is half a label
    model.update([event(S, UP, 0.0)])  # carries nothing
    assert model.count(S, UP) == 1


def test_features_generalise_h_to_puts_never_labelled() -> None:
    """Labels on puts onto triangles say something about another put onto a triangle (TAMER's
    function approximation); the table keeps them apart."""
    features = {  # the test's stand-in for the rule literals of each put
        Action("a", "t1"): {"y triangle", "x red"}, Action("b", "t1"): {"y triangle", "x blue"},
        Action("a", "s1"): {"y square", "x red"}, Action("b", "s1"): {"y square", "x blue"},
        Action("c", "t2"): {"y triangle", "x green"}, Action("c", "s2"): {"y square", "x green"},
    }
    generalising = HumanModel(features=lambda _s, a: features[a])
    table = HumanModel()
    labels = [FeedbackEvent(0, i, S, a, -1.0 if "triangle" in str(features[a]) else 1.0)
              for i, a in enumerate(list(features)[:4])]
    for model in (generalising, table):
        model.update(labels)
    unseen_triangle, unseen_square = Action("c", "t2"), Action("c", "s2")
    assert generalising.h(S, unseen_triangle) < -0.3 < 0.3 < generalising.h(S, unseen_square)
    assert table.h(S, unseen_triangle) == table.h(S, unseen_square) == 0.0
    h, delta = generalising.arrays(S, [unseen_triangle, Action("a", "t1")])
    assert h[0] < 0 and delta.tolist() == [0.0, -1.0]  # Griffith's Delta stays a count per labelled put
