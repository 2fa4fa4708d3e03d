"""The learner's checked calls into a combiner (``learner.combiner_calls``)."""

from __future__ import annotations

import numpy as np
import pytest

from feedback import make_combiner
from learner.combiner_calls import check_signatures, checked_bootstrap, checked_target

Base = type(make_combiner("env-only", {}))


class Returns(Base):
    def __init__(self, target=0.0, bootstrap=None):
        super().__init__()
        self.target, self.bootstrap = target, bootstrap

    def target_reward(self, env_reward, h):
        return self.target

    def bootstrap_values(self, q, h):
        return self.bootstrap


@pytest.mark.parametrize("value", [None, "1", float("nan"), float("inf"), True, np.array([1.0, 2.0]), [1.0]])
def test_a_target_that_is_not_a_finite_number_is_refused(value):
    with pytest.raises(ValueError, match=r"^combiner Returns\.target_reward returned .*: expected a finite number"):
        checked_target(Returns(target=value), -1.0, 0.0)


@pytest.mark.parametrize("value", [3, 2.5, np.float32(1.5), np.int64(-4)])
def test_a_finite_target_is_a_float(value):
    result = checked_target(Returns(target=value), -1.0, 0.0)
    assert type(result) is float and result == float(value)


Q = np.array([1.0, 5.0, -2.0])


@pytest.mark.parametrize(("value", "shown"), [
    (np.zeros(1), "shape (1,)"), (np.zeros(0), "shape (0,)"), (0.0, "0.0"), ([1.0], "[1.0]"),
    (np.array([np.nan, 1.0, 2.0]), "array([nan, 1., 2.])"), (["a", "b", "c"], "['a', 'b', 'c']"),
    (None, "None"),
])
def test_bootstrap_values_not_one_per_action_are_refused(value, shown):
    with pytest.raises(ValueError) as caught:
        checked_bootstrap(Returns(bootstrap=value), Q, np.zeros(3))
    assert str(caught.value) == (f"combiner Returns.bootstrap_values returned {shown}: expected 3 values, one per "
                                 f"action of the next state, the largest finite")


def test_bootstrap_values_give_their_maximum():
    assert checked_bootstrap(Returns(bootstrap=[1.0, 7.0, -np.inf]), Q, np.zeros(3)) == 7.0
    assert checked_bootstrap(make_combiner("q-augmentation", {}), Q, np.zeros(3)) == 5.0


def test_every_bundled_combiner_has_the_signatures_the_learner_calls():
    from feedback.combiners import COMBINERS

    for name in COMBINERS:
        check_signatures(make_combiner(name, {}))


class NoEndEpisode:
    def target_reward(self, env_reward, h):
        return env_reward

    def bootstrap_values(self, q, h):
        return q

    def action_probabilities(self, q, h, delta, epsilon, explore=None):
        return np.full(len(q), 1 / len(q))

    def observe(self, env_reward, h, had_feedback):
        pass

    def start_learning(self, reward_scale=1.0):
        pass


class FourArgProbabilities(Base):
    uses_feedback = True

    def action_probabilities(self, q, h, delta, epsilon):  # no explore: the relational learner passes it
        return super().action_probabilities(q, h, delta, epsilon)


class FourArgWithoutFeedback(FourArgProbabilities):
    uses_feedback = False  # no trainer ever speaks: explore is never passed


def test_a_missing_method_or_a_short_signature_is_named():
    with pytest.raises(TypeError, match=r"^combiner NoEndEpisode has no method end_episode\(\), which the learner "
                                        r"calls$"):
        check_signatures(NoEndEpisode())
    with pytest.raises(TypeError, match=r"^combiner FourArgProbabilities\.action_probabilities\(q, h, delta, "
                                        r"epsilon\) cannot be called as action_probabilities\(q, h, delta, "
                                        r"epsilon, explore\): too many positional arguments$"):
        check_signatures(FourArgProbabilities())
    check_signatures(FourArgWithoutFeedback())
