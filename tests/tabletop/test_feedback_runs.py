"""Trainer feedback in the closed loop, in MuJoCo: it may rank and focus, never create a rule."""

from __future__ import annotations

import dataclasses

import pytest

from feedback import COMBINERS
from tabletop.closed_loop import RunOptions, run_scene
from tabletop.scenario import load_scene, resolve_scene_path

pytestmark = [pytest.mark.physics, pytest.mark.slow]

TRIANGLE_RULE = "-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."
FAST = {"episodes": 150, "variations": 6}


@pytest.fixture(scope="module")
def seed_scene():
    return load_scene(resolve_scene_path("seed-triangle"))


@pytest.mark.parametrize("combiner", COMBINERS)
def test_non_expert_with_every_combiner_learns_the_triangle_rule(seed_scene, combiner):
    run = run_scene(seed_scene, RunOptions(seed=1, trainer="non-expert", combiner=combiner, rerun="off",
                                           learning_params=FAST))
    s = run.summary
    assert [r for r in s["learned_rules"] if not r.startswith("holds(")] == [TRIANGLE_RULE]  # and its causal law
    assert s["final_plan_succeeded"] is True
    # env-only ignores feedback, so no trainer takes part and the summary says so
    assert s["trainer"] == (None if combiner == "env-only" else "non-expert") and s["combiner"] == combiner
    if combiner != "env-only":
        assert s["feedback_signals"] > 0


@pytest.mark.parametrize("combiner", ["human-only", "q-augmentation", "policy-shaping"])
def test_adversarial_trainer_cannot_create_a_rule_physics_contradicts(combiner):
    scene = load_scene(resolve_scene_path("no-hidden"))
    run = run_scene(scene, RunOptions(seed=2, trainer="adversarial", combiner=combiner, rerun="off",
                                      learning_params=FAST))
    s = run.summary
    assert s["feedback_signals"] > 0
    assert s["rule_precision"] == 1.0  # every forbidden cell of the learned rules is truly forbidden
    assert s["final_plan_succeeded"] is True


def test_feedback_is_seeded(seed_scene):
    options = RunOptions(seed=5, trainer="noisy", combiner="reward-shaping", rerun="off", learning_params=FAST)
    a, b = run_scene(seed_scene, options).summary, run_scene(seed_scene, options).summary
    other = run_scene(seed_scene, dataclasses.replace(options, seed=6)).summary
    for s in (a, b, other):
        s.pop("wall_time_s"), s.pop("probe_time_s")
    assert a == b
    assert other["learning_curve"] != a["learning_curve"]  # and the seed is used: another one learns otherwise


def test_one_resolved_settings_gives_the_same_run_twice(seed_scene):
    """A combiner keeps state across episodes (adaptive's agreement counts): each run takes its own copy,
    so the settings (and the recording id made of them) are the same after a run as before it."""
    from tabletop.settings import resolve

    settings = resolve(seed_scene, RunOptions(seed=3, trainer="noisy", combiner="adaptive", rerun="off",
                                              learning_params={"episodes": 60, "variations": 1}))
    before, spec = settings.recording_id(), repr(settings.combiner_spec)
    first, second = (run_scene(seed_scene, settings).summary for _ in range(2))
    assert repr(settings.combiner_spec) == spec  # the runs learned with copies
    timing = {"wall_time_s", "probe_time_s"}
    assert {k: v for k, v in first.items() if k not in timing} == {k: v for k, v in second.items() if k not in timing}
    assert settings.recording_id() == before and first["feedback_signals"] > 0


def test_trainer_parameters_given_to_a_combiner_that_ignores_feedback_are_said_to_take_no_part(seed_scene):
    from dataclasses import replace

    from tabletop.settings import RunOptions, resolve

    unheard = resolve(seed_scene, RunOptions(trainer_params={"consistency": 0.5, "delay": 2}, rerun="off"))
    assert unheard.trainer is None and unheard.unheard == "--trainer-param consistency, delay"
    heard = resolve(seed_scene, RunOptions(trainer_params={"consistency": 0.5}, combiner="adaptive", rerun="off"))
    assert heard.unheard is None and heard.trainer_params.consistency == 0.5
    # a scenario's own [trainer] table is no choice of this run: env-only runs of it say nothing
    table = replace(seed_scene, params={**seed_scene.params, "trainer": {"delay": 2}})
    assert resolve(table, RunOptions(rerun="off")).unheard is None
