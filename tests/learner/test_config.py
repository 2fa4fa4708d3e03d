"""The ``[learning]`` table: typed TOML values in, one ``InputError`` naming the key for a bad one."""

import pytest

from kb.errors import InputError
from learner.config import LearningConfig, learning_config


def test_typed_values_are_taken():
    config = learning_config({"episodes": 120, "alpha": 0.1, "gamma": 1, "physics": "every-step",
                              "max_rounds": 2.0})
    assert config == LearningConfig(episodes=120, alpha=0.1, gamma=1.0, physics="every-step", max_rounds=2)


@pytest.mark.parametrize("key, value", [
    ("episodes", "100"),        # text where TOML has numbers
    ("alpha", "0.1"),
    ("episodes", True),
    ("episodes", 10.5),
    ("physics", 5),
    ("physics", "sometimes"),
    ("episodes", -3),
    ("threshold", 1.5),
    ("alpah", 0.1),
])
def test_a_bad_value_names_its_key(key, value):
    with pytest.raises(InputError) as caught:
        learning_config({key: value}, source="s.toml: learning")
    assert caught.value.line().startswith("s.toml: learning") and key in caught.value.line()


def test_the_epsilon_schedule():
    config = LearningConfig(episodes=10, epsilon_start=1.0, epsilon_end=0.0, epsilon_decay_fraction=0.5)
    assert config.epsilon(0) == 1.0
    assert config.epsilon(1) == pytest.approx(0.8)
    assert config.epsilon(5) == 0.0 and config.epsilon(9) == 0.0
    assert config.step_cap(4) == 12 and LearningConfig(max_steps=7).step_cap(4) == 7


@pytest.mark.parametrize("kwargs, line", [
    ({"learner": "tabluar"}, 'LearningConfig: learner: "tabluar" is not one of relational, tabular'),  # ran tabular
    ({"episodes": -5}, "LearningConfig: episodes: -5 is outside [1, 1000000]"),  # was taken
    ({"rule_source": "mine"}, 'LearningConfig: rule_source: "mine" is not one of gated, physics, utility'),
    ({"episodes": 2.5}, "LearningConfig: episodes: 2.5 is not a valid int"),
    ({"verify_trials": True}, "LearningConfig: verify_trials: true is not a valid int"),
    ({"learner": "relational", "physics": "every-step"}, ("LearningConfig: physics: every-step physics is the "
     "tabular learner's mode (the relational learner keeps outcomes by features): use learner = tabular")),
])
def test_a_config_built_by_hand_is_checked_as_a_table_is(kwargs, line):
    with pytest.raises(InputError) as caught:
        LearningConfig(**kwargs)
    assert caught.value.line() == line
    assert LearningConfig(alpha=1, learner="tabular", physics="every-step").alpha == 1  # an int where a float goes
