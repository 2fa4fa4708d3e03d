"""Combiner formulas against values computed by hand."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from feedback.combiners import (
    COMBINERS,
    ActionBiasing,
    Adaptive,
    ControlSharing,
    EnvOnly,
    HumanOnly,
    PolicyShaping,
    QAugmentation,
    RewardShaping,
    make_combiner,
)
from feedback.policies import boltzmann, draw, epsilon_greedy, feedback_optimality
from kb.errors import InputError

A = np.array


def close(actual: np.ndarray, expected: list[float]) -> None:
    np.testing.assert_allclose(actual, np.array(expected, dtype=float), rtol=0, atol=1e-12)


def test_epsilon_greedy_breaks_ties_uniformly() -> None:
    close(epsilon_greedy(A([0.0, 1.0, 1.0]), 0.3), [0.1, 0.45, 0.45])
    close(epsilon_greedy(A([2.0, 1.0]), 0.0), [1.0, 0.0])
    close(epsilon_greedy(A([0.1 + 0.2, 0.3]), 0.0), [0.5, 0.5])  # equal up to rounding
    with pytest.raises(ValueError):
        epsilon_greedy(A([1.0]), 1.5)


def test_draw_gives_the_index_rng_choice_gives_from_the_same_draw() -> None:
    """The learner's sampler repeats ``Generator.choice`` exactly: ties, exploration mixtures, skewed and
    one-hot vectors, including probabilities that sum to 1 only up to rounding."""
    source = np.random.default_rng(7)
    vectors = [np.array([1.0]), np.array([0.0, 1.0, 0.0]), greedy_probs(np.array([2.0, 5.0, 5.0, 1.0, 5.0]))]
    for n in (2, 3, 7, 30, 95):
        vectors.append(epsilon_greedy(source.integers(0, 3, n).astype(float), 0.1))
        weights = source.random(n) ** 4
        vectors.append(weights / weights.sum())
    for p in vectors:
        ours, numpys = np.random.default_rng(11), np.random.default_rng(11)
        picks = [draw(ours, p) for _ in range(400)]
        assert picks == [int(numpys.choice(len(p), p=p)) for _ in range(400)]
        assert ours.random() == numpys.random()  # one uniform per draw, as numpy uses
    for bad in ([0.5, 0.6], [-0.1, 1.1], [float("nan"), 1.0], []):
        with pytest.raises(ValueError):
            draw(np.random.default_rng(0), bad)


def greedy_probs(values: np.ndarray) -> np.ndarray:
    return epsilon_greedy(values, 0.0)


def test_boltzmann() -> None:
    close(boltzmann(A([0.0, np.log(2.0)]), 1.0), [1 / 3, 2 / 3])
    close(boltzmann(A([1000.0, 1000.0]), 0.01), [0.5, 0.5])  # no overflow


def test_policy_shaping_formula_c_08() -> None:
    # C^D / (C^D + (1-C)^D) with C = 0.8: D=2 -> .64/.68 = 16/17; D=0 -> 1/2; D=-1 -> 1.25/6.25 = 1/5.
    close(feedback_optimality(A([2, 0, -1]), 0.8), [16 / 17, 0.5, 0.2])
    close(feedback_optimality(A([3]), 0.6), [0.216 / (0.216 + 0.064)])
    close(feedback_optimality(A([500, -500]), 0.8), [1.0, 0.0])  # no overflow
    close(feedback_optimality(A([2, 0, -1]), 1.0), [1.0, 0.5, 0.0])
    close(feedback_optimality(A([2, 0, -1]), 0.0), [0.0, 0.5, 1.0])
    close(feedback_optimality(A([2, 0, -1]), 0.5), [0.5, 0.5, 0.5])


def test_policy_shaping_multiplies_and_renormalises() -> None:
    shaping = PolicyShaping(consistency=0.8)
    # Uniform Q policy (epsilon 1): proportional to 16/17, 1/2, 1/5 -> 160/279, 85/279, 34/279.
    close(shaping.action_probabilities(A([0.0, 0.0, 0.0]), A([0.0] * 3), A([2, 0, -1]), 1.0),
          [160 / 279, 85 / 279, 34 / 279])
    # epsilon-greedy Q = [.8, .1, .1] times [16/17, 1/2, 1/5].
    raw = [Fraction(8, 10) * Fraction(16, 17), Fraction(1, 10) * Fraction(1, 2),
           Fraction(1, 10) * Fraction(1, 5)]
    close(shaping.action_probabilities(A([1.0, 0.0, 0.0]), A([0.0] * 3), A([2, 0, -1]), 0.3),
          [float(x / sum(raw)) for x in raw])
    # Boltzmann Q policy [1/3, 2/3] times [0.8, 0.5] -> [4/9, 5/9].
    soft = PolicyShaping(consistency=0.8, q_policy="boltzmann", temperature=1.0)
    close(soft.action_probabilities(A([0.0, np.log(2.0)]), A([0.0, 0.0]), A([1, 0]), 0.0), [4 / 9, 5 / 9])
    # Certain feedback against every action: fall back to the Q policy instead of dividing by 0.
    certain = PolicyShaping(consistency=1.0)
    close(certain.action_probabilities(A([1.0, 0.0]), A([0.0, 0.0]), A([-1, -2]), 0.0), [1.0, 0.0])
    assert shaping.target_reward(2.0, 1.0) == 2.0
    close(shaping.bootstrap_values(A([1.0, 2.0]), A([5.0, 5.0])), [1.0, 2.0])


def test_env_only_ignores_the_human() -> None:
    env = EnvOnly()
    assert env.target_reward(-1.0, 1.0) == -1.0
    close(env.bootstrap_values(A([1.0, 2.0]), A([9.0, -9.0])), [1.0, 2.0])
    close(env.action_probabilities(A([0.0, 1.0, 1.0]), A([9.0, 0.0, 0.0]), A([5, 0, 0]), 0.3),
          [0.1, 0.45, 0.45])


def test_human_only_learns_and_acts_on_h() -> None:
    human = HumanOnly()
    assert human.target_reward(10.0, -0.5) == -0.5
    close(human.action_probabilities(A([5.0, 0.0, 0.0]), A([0.0, 0.0, 1.0]), A([0, 0, 1]), 0.3),
          [0.1, 0.1, 0.8])


def test_reward_shaping_and_its_annealing() -> None:
    shaping = RewardShaping(beta=2.0, beta_decay=0.5)
    assert shaping.target_reward(1.0, 0.5) == 2.0
    close(shaping.action_probabilities(A([1.0, 0.0]), A([0.0, 5.0]), A([0, 5]), 0.0), [1.0, 0.0])
    shaping.end_episode()
    shaping.end_episode()
    assert shaping.beta_now == 0.5
    assert shaping.target_reward(1.0, 0.5) == 1.25
    assert shaping.describe()["beta_now"] == 0.5 and shaping.describe()["episodes"] == 2


def test_q_augmentation_in_learning_and_acting() -> None:
    augmented = QAugmentation(beta=0.5, beta_decay=1.0, beta_relative=False)  # Knox & Stone's form, the default
    close(augmented.bootstrap_values(A([1.0, 2.0]), A([1.0, -1.0])), [1.5, 1.5])
    close(augmented.action_probabilities(A([1.0, 2.0]), A([1.0, -1.0]), A([1, -1]), 0.2), [0.5, 0.5])
    assert augmented.target_reward(3.0, 1.0) == 3.0
    assert not augmented.look_ahead
    # look-ahead advice: the put's own beta H leaves the target, the next put's enters it
    ahead = QAugmentation(beta=0.5, beta_decay=1.0, beta_relative=False, look_ahead=True)
    assert ahead.target_reward(3.0, 1.0) == 2.5
    close(ahead.bootstrap_values(A([1.0, 2.0]), A([1.0, -1.0])), [1.5, 1.5])


def test_action_biasing_only_in_acting() -> None:
    biasing = ActionBiasing(beta=2.0)
    close(biasing.action_probabilities(A([1.0, 0.0, 0.0]), A([0.0, 1.0, 0.0]), A([0, 1, 0]), 0.3),
          [0.1, 0.8, 0.1])
    close(biasing.bootstrap_values(A([1.0, 0.0]), A([0.0, 1.0])), [1.0, 0.0])
    assert biasing.target_reward(1.0, 1.0) == 1.0


def test_control_sharing_follows_h_with_probability_beta() -> None:
    sharing = ControlSharing(beta=0.5, beta_decay=0.5)
    # 0.5 * argmax H [0, 0, 1] + 0.5 * epsilon-greedy Q [.8, .1, .1]
    close(sharing.action_probabilities(A([1.0, 0.0, 0.0]), A([0.0, 0.0, 1.0]), A([0, 0, 1]), 0.3),
          [0.4, 0.05, 0.55])
    # No feedback in this state: plain epsilon-greedy Q.
    close(sharing.action_probabilities(A([1.0, 0.0, 0.0]), A([0.0] * 3), A([0] * 3), 0.3), [0.8, 0.1, 0.1])
    # Only a punished action: argmax H is uniform over the others.
    close(sharing.action_probabilities(A([0.0, 0.0, 1.0]), A([0.0, 0.0, -1.0]), A([0, 0, -1]), 0.0),
          [0.25, 0.25, 0.5])
    sharing.end_episode()  # beta 0.25
    close(sharing.action_probabilities(A([1.0, 0.0, 0.0]), A([0.0, 0.0, 1.0]), A([0, 0, 1]), 0.3),
          [0.6, 0.075, 0.325])


def test_adaptive_weight_follows_agreement() -> None:
    adaptive = Adaptive(beta=1.0, reward_baseline=0.0)
    q, h, d = A([0.0, 0.2]), A([1.0, 0.0]), A([1, 0])
    assert adaptive.weight == 0.0  # a = (0 + 1) / (0 + 2): chance
    close(adaptive.action_probabilities(q, h, d, 0.0), [0.0, 1.0])
    for env, feedback in ((5.0, 0.5), (-5.0, -1.0), (2.0, 1.0), (-1.0, 1.0)):  # 3 agree, 1 disagrees
        adaptive.observe(env, feedback, had_feedback=True)
    adaptive.observe(5.0, 1.0, had_feedback=False)  # no feedback: not a comparison
    adaptive.observe(5.0, 0.0, had_feedback=True)  # H says nothing
    adaptive.observe(0.0, 1.0, had_feedback=True)  # env reward at its baseline says nothing
    assert (adaptive.agreements, adaptive.comparisons) == (3, 4)
    assert adaptive.agreement == pytest.approx(4 / 6)
    assert adaptive.weight == pytest.approx(1 / 3)
    close(adaptive.action_probabilities(q, h, d, 0.0), [1.0, 0.0])  # 0 + 1/3 > 0.2
    assert adaptive.target_reward(1.0, 1.0) == 1.0
    raw = Adaptive(chance_corrected=False)
    assert raw.weight == 0.5


def test_adaptive_baseline_turns_a_step_cost_into_no_information() -> None:
    adaptive = Adaptive()  # baseline -1: the benchmark's step cost
    adaptive.observe(-1.0, -1.0, had_feedback=True)  # an ordinary step at the step cost
    adaptive.observe(-10.0, -1.0, had_feedback=True)  # a failure, punished: agree
    assert (adaptive.agreements, adaptive.comparisons) == (1, 1)


def test_adaptive_ignores_an_adversary() -> None:
    adaptive = Adaptive()
    for _ in range(50):
        adaptive.observe(10.0, -1.0, had_feedback=True)
    assert adaptive.weight == 0.0


@pytest.mark.parametrize("name", COMBINERS)
def test_every_policy_is_a_distribution(name: str) -> None:
    combiner = make_combiner(name, {})
    rng = np.random.default_rng(COMBINERS.index(name))
    for _ in range(200):
        n = int(rng.integers(1, 6))
        q, h = rng.normal(size=n), rng.choice([-1.0, 0.0, 0.5, 1.0], size=n)
        delta = rng.integers(-3, 4, size=n).astype(float)
        p = combiner.action_probabilities(q, h, delta, float(rng.random()))
        assert p.shape == (n,) and np.all(p >= 0) and p.sum() == pytest.approx(1.0, abs=1e-12)
        combiner.observe(float(rng.normal()), float(h[0]), bool(rng.random() < 0.5))
        if rng.random() < 0.1:
            combiner.end_episode()


def test_misaligned_arrays_are_refused() -> None:
    with pytest.raises(ValueError, match="aligned"):
        ActionBiasing().action_probabilities(A([1.0, 2.0]), A([1.0]), A([0, 0]), 0.1)
    with pytest.raises(ValueError, match="non-empty"):
        EnvOnly().action_probabilities(A([]), A([]), A([]), 0.1)


def test_a_scenario_combiner_table_gives_each_combiner_the_parameters_it_takes():
    from feedback.combiners import combiner_table_params

    table = {"beta": 2.0, "temperature": 0.5}
    assert combiner_table_params("env-only", table, source="s.toml: combiner") == {}
    assert combiner_table_params("reward-shaping", table, source="s.toml: combiner") == {"beta": 2.0}
    assert combiner_table_params("policy-shaping", table, source="s.toml: combiner") == {"temperature": 0.5}
    for bad, key in (({"betta": 2.0}, "betta"), ({"beta": "x"}, "beta"), ({"temperature": -1.0}, "temperature")):
        with pytest.raises(InputError) as caught:
            combiner_table_params("env-only", bad, source="s.toml: combiner")  # checked even when left out
        assert caught.value.line().startswith(f"s.toml: combiner: {key}: ")
    with pytest.raises(InputError) as caught:  # fine for reward-shaping, not for control-sharing's probability
        combiner_table_params("control-sharing", {"beta": 2.0}, source="s.toml: combiner")
    assert caught.value.line().startswith("s.toml: combiner: beta: ")


def test_a_relative_beta_weighs_h_in_the_reward_scale_the_learner_gives() -> None:
    relative, absolute = RewardShaping(beta=0.5, beta_decay=1.0), RewardShaping(beta=0.5, beta_decay=1.0,
                                                                                 beta_relative=False)
    for shaping in (relative, absolute):
        shaping.start_learning(reward_scale=100.0)
    assert relative.target_reward(1.0, 1.0) == 51.0  # H on the environment's scale: 0.5 x 100 x 1
    assert absolute.target_reward(1.0, 1.0) == 1.5  # the old absolute form
    augmented = QAugmentation(beta=0.5, beta_decay=1.0)
    augmented.start_learning(reward_scale=100.0)
    close(augmented.bootstrap_values(A([1.0, 2.0]), A([1.0, -1.0])), [51.0, -48.0])
