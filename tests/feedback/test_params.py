"""Building trainer parameters and combiners from presets, CLI strings and TOML values."""

from __future__ import annotations

import pytest

from feedback.combiners import COMBINER_CLASSES, COMBINERS, make_combiner
from feedback.trainer import DEFAULT_PRESET, PRESETS, TrainerParams, make_trainer_params
from kb.errors import InputError


def test_required_presets_exist_and_adversarial_is_mostly_wrong() -> None:
    for name in ("oracle", "non-expert", "sparse", "noisy", "lazy", "biased", "adversarial"):
        assert isinstance(PRESETS[name], TrainerParams)
    assert DEFAULT_PRESET == "non-expert"
    assert PRESETS["adversarial"].consistency < 0.5 - 0.2
    oracle = PRESETS["oracle"]
    assert (oracle.feedback_probability, oracle.consistency) == (1.0, 1.0)
    assert (oracle.bias, oracle.myopia, oracle.delay_max) == (0.0, 0.0, 0)


def test_default_preset_and_string_overrides() -> None:
    assert make_trainer_params(None, {}) == PRESETS["non-expert"]
    params = make_trainer_params("noisy", {"consistency": "0.7", "myopia": "true", "knowledge": "[2, 0]",
                                           "delay": "2", "credit_window": "3", "certain_of_knowledge": "no"})
    assert params.consistency == 0.7 and params.myopia == 1.0 and params.knowledge == (0, 2)
    assert (params.delay_min, params.delay_max, params.credit_window) == (2, 2, 3)
    assert params.certain_of_knowledge is False
    assert params.feedback_probability == PRESETS["noisy"].feedback_probability


def test_typed_toml_overrides() -> None:
    params = make_trainer_params("oracle", {"C": 0.9, "L": 1, "knowledge": [1, 1, 0], "myopia": False,
                                            "delay_max": 2.0})
    assert (params.consistency, params.feedback_probability, params.knowledge) == (0.9, 1.0, (0, 1))
    assert params.delay_max == 2 and params.myopia == 0.0
    assert make_trainer_params("sparse", {"knowledge": "all"}).knowledge == "all"
    assert make_trainer_params("oracle", {"knowledge": "none"}).knowledge == ()


@pytest.mark.parametrize(("preset", "overrides", "source", "where", "fragment"), [
    ("expert", {}, "--trainer", "expert", "unknown trainer preset"),
    (None, {"patience": "3"}, "--trainer-param", "patience", "unknown trainer parameter"),
    (None, {"consistency": "high"}, "--trainer-param", "consistency", "expected a number"),
    (None, {"consistency": "1.5"}, "--trainer-param", "consistency", "[0, 1]"),
    (None, {"consistency": True}, "--trainer-param", "consistency", "expected a number"),
    (None, {"feedback_probability": "nan"}, "--trainer-param", "feedback_probability", "finite"),
    (None, {"credit_window": "2.5"}, "--trainer-param", "credit_window", "integer"),
    (None, {"credit_window": "0"}, "--trainer-param", "credit_window", ">= 1"),
    (None, {"delay_min": "3"}, "--trainer-param", "delay_max", ">= delay_min"),
    (None, {"delay": "-1"}, "--trainer-param", "delay", ">= 0"),
    (None, {"bias": "-2"}, "--trainer-param", "bias", "[-1, 1]"),
    (None, {"fatigue": "1"}, "--trainer-param", "fatigue", "[0, 1)"),
    (None, {"knowledge": "[0,x]"}, "--trainer-param", "knowledge", "rule indices"),
    (None, {"knowledge": "-1"}, "--trainer-param", "knowledge", ">= 0"),
    (None, {"certain_of_knowledge": "maybe"}, "--trainer-param", "certain_of_knowledge", "true or false"),
    (None, {"advice": "1.5"}, "--trainer-param", "advice", "[0, 1]"),
    (None, {"advice_consistency": "-0.1"}, "--trainer-param", "advice_consistency", "[0, 1]"),
    (None, {"equal": "often"}, "--trainer-param", "equal", "expected a number"),
    (None, {"skip": "1.5"}, "--trainer-param", "skip", "[0, 1]"),
    (None, {"mistake": "nan"}, "--trainer-param", "mistake", "finite"),
])
def test_bad_trainer_input_is_an_input_error(preset: str | None, overrides: dict, source: str, where: str,
                                             fragment: str) -> None:
    with pytest.raises(InputError) as info:
        make_trainer_params(preset, overrides)
    assert (info.value.source, info.value.where) == (source, where)
    assert fragment in info.value.message
    assert info.value.line().startswith(f"{source}: {where}: ")


def test_error_source_can_name_the_scenario_file() -> None:
    with pytest.raises(InputError) as info:
        make_trainer_params("oracle", {"consistency": 2}, source="seed.toml [trainer]")
    assert info.value.line() == "seed.toml [trainer]: consistency: must lie in [0, 1], got 2.0"


def test_known_rules_resolve_against_the_scenario() -> None:
    assert PRESETS["oracle"].known_rules(3) == (0, 1, 2)
    assert PRESETS["non-expert"].known_rules(3) == ()
    assert TrainerParams(knowledge=(1,)).known_rules(2) == (1,)
    with pytest.raises(InputError, match="out of range"):
        TrainerParams(knowledge=(0, 2)).known_rules(2)


def test_every_combiner_by_name() -> None:
    assert tuple(COMBINER_CLASSES) == COMBINERS
    for name in COMBINERS:
        combiner = make_combiner(name, {})
        assert combiner.name == name and combiner.describe()["name"] == name
    assert not make_combiner("env-only", {}).uses_feedback
    assert all(make_combiner(n, {}).uses_feedback for n in COMBINERS if n != "env-only")


def test_combiner_parameters_from_strings_and_values() -> None:
    shaping = make_combiner("policy-shaping",
                            {"consistency": "0.9", "q_policy": "boltzmann", "temperature": 2})
    assert shaping.describe() == {"name": "policy-shaping", "consistency": 0.9, "q_policy": "boltzmann",
                                  "temperature": 2.0, "episodes": 0}
    adaptive = make_combiner("adaptive", {"chance_corrected": "false", "reward_baseline": "-1", "beta": "2"})
    assert (adaptive.chance_corrected, adaptive.reward_baseline, adaptive.beta) == (False, -1.0, 2.0)


@pytest.mark.parametrize(("name", "params", "source", "where", "fragment"), [
    ("tamer", {}, "--combiner", "tamer", "unknown combiner"),
    ("env-only", {"beta": "1"}, "--combiner-param", "beta", "known: none"),
    ("reward-shaping", {"consistency": "0.8"}, "--combiner-param", "consistency", "unknown parameter"),
    ("reward-shaping", {"episodes": "3"}, "--combiner-param", "episodes", "unknown parameter"),
    ("reward-shaping", {"beta": "lots"}, "--combiner-param", "beta", "expected a number"),
    ("reward-shaping", {"beta": "-1"}, "--combiner-param", "beta", "[0, 10,000]"),
    ("action-biasing", {"beta": "1e5"}, "--combiner-param", "beta", "[0, 10,000]"),
    ("q-augmentation", {"beta_decay": "0"}, "--combiner-param", "beta_decay", "(0, 1]"),
    ("control-sharing", {"beta": "1.5"}, "--combiner-param", "beta", "probability"),
    ("policy-shaping", {"consistency": "1.2"}, "--combiner-param", "consistency", "[0, 1]"),
    ("policy-shaping", {"q_policy": "softmax"}, "--combiner-param", "q_policy", "epsilon-greedy or"),
    ("policy-shaping", {"temperature": "0"}, "--combiner-param", "temperature", "> 0"),
    ("adaptive", {"prior": "0"}, "--combiner-param", "prior", "(0, 1,000,000]"),
    ("adaptive", {"chance_corrected": "sometimes"}, "--combiner-param", "chance_corrected", "true or false"),
    ("action-biasing", {"beta_relative": "perhaps"}, "--combiner-param", "beta_relative", "true or false"),
    ("control-sharing", {"beta_relative": "true"}, "--combiner-param", "beta_relative", "unknown parameter"),
    ("q-augmentation", {"look_ahead": "maybe"}, "--combiner-param", "look_ahead", "true or false"),
    ("action-biasing", {"look_ahead": "true"}, "--combiner-param", "look_ahead", "unknown parameter"),
])
def test_bad_combiner_input_is_an_input_error(name: str, params: dict, source: str, where: str,
                                              fragment: str) -> None:
    with pytest.raises(InputError) as info:
        make_combiner(name, params)
    assert (info.value.source, info.value.where) == (source, where)
    assert fragment in info.value.message


def test_b_pref_rates_set_the_complements_of_feedback_probability_and_consistency() -> None:
    params = make_trainer_params("oracle", {"skip": "0.3", "mistake": 0.1, "equal": "0.2"})
    assert params.feedback_probability == pytest.approx(0.7) and params.consistency == pytest.approx(0.9)
    assert params.equal == 0.2
    assert PRESETS["cederborg"].feedback_probability == pytest.approx(0.7)
    assert (PRESETS["skip"].feedback_probability, PRESETS["mistake"].consistency, PRESETS["equal"].equal) == \
        (0.9, 0.9, 0.1)


def test_two_names_for_one_field_are_refused_and_a_run_overrides_a_table_field_by_field() -> None:
    from feedback.trainer_params import merged_overrides

    for overrides, second in (({"L": "0.3", "feedback_probability": "0.9"}, "feedback_probability"),
                              ({"skip": "0.1", "L": "0.3"}, "L"), ({"delay": "1", "delay_max": "2"}, "delay_max")):
        with pytest.raises(InputError, match=f"^--trainer-param: {second}: sets .* as .* does; give one of them"):
            make_trainer_params(None, overrides)
    merged = merged_overrides({"L": 0.3, "delay": 1, "consistency": 0.6}, {"feedback_probability": 0.9, "delay_min": 0})
    assert merged == {"delay_max": 1, "consistency": 0.6, "feedback_probability": 0.9, "delay_min": 0}
    params = make_trainer_params(None, merged)
    assert (params.feedback_probability, params.delay_min, params.delay_max, params.consistency) == (0.9, 0, 1, 0.6)
