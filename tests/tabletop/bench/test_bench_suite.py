"""Suite files: expansion into runs, stable run ids, and one precise error per mistake (no physics)."""

from __future__ import annotations

from pathlib import Path

import pytest

from feedback import COMBINERS
from kb.errors import InputError
from tabletop.bench.suite import bundled_suites, load_suite
from tabletop.scenario import bundled_scenarios

PAPER_SCENES = {"seed-triangle", "fig2-shapes", "fig3-triangles"}
HIDDEN_SCENES = {"hidden-color", "hidden-same-color", "hidden-size"}


def write(tmp_path: Path, text: str, name: str = "suite.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_bundled_suites_load_and_cover_what_the_issue_asks():
    assert {"quick", "standard", "full"} <= set(bundled_suites())
    standard = load_suite("standard")
    scenes = {name for name, _ in standard.scenarios}
    assert PAPER_SCENES | HIDDEN_SCENES <= scenes
    # the scenes of issues 15 and 16: rules about the state, a physical limit, a wrong known rule, uncertain outcomes
    assert {"towers-two-high", "stability", "wrong-known-rule", "noisy-towers"} <= scenes
    assert {"towers-two-high", "stability", "wrong-known-rule", "noisy-towers"} <= {name for name, _ in load_suite("full").scenarios}
    assert {c.combiner for c in standard.conditions} == set(COMBINERS)
    assert len(standard.seeds) == 5
    full = load_suite("full")
    assert len(full.runs()) > len(standard.runs()) > len(load_suite("quick").runs())
    assert {c.physics for c in full.conditions} == {"cached", "every-step"}


def test_grid_defaults_and_explicit_conditions(tmp_path: Path):
    path = write(tmp_path, """
name = "mine"
scenarios = ["seed-triangle", "hidden-size"]
seeds = [3, 7]

[defaults]
physics = "cached"
learning = { episodes = 40, variations = 1 }

[grid]
combiner = ["env-only", "policy-shaping"]
learning = { episodes = [20, 40] }

[[condition]]
name = "literal"
physics = "every-step"
trainer = "none"
learning = { variations = 0 }
""")
    suite = load_suite(str(path))
    names = [c.name for c in suite.conditions]
    assert names == ["literal", "combiner=env-only,episodes=20", "combiner=env-only,episodes=40",
                     "combiner=policy-shaping,episodes=20", "combiner=policy-shaping,episodes=40"]
    literal = suite.conditions[0]
    assert literal.physics == "every-step" and literal.trainer is None
    assert dict(literal.learning) == {"episodes": 40, "variations": 0}  # merged key by key over the defaults
    assert dict(suite.conditions[1].learning) == {"episodes": 20, "variations": 1}
    runs = suite.runs()
    assert len(runs) == 2 * 5 * 2
    assert [r.seed for r in runs[:2]] == [3, 7]
    assert len({r.run_id for r in runs}) == len(runs)
    assert runs[0].run_id.startswith("seed-triangle__literal__s3__")
    assert Path(runs[0].scenario_path) == bundled_scenarios()["seed-triangle"]
    assert [r.seed for r in suite.with_seed_count(1).runs()] == [0] * 10  # --seeds 1: seed 0 only


def test_run_ids_are_stable_and_follow_the_settings(tmp_path: Path):
    text = 'name = "s"\nscenarios = ["seed-triangle"]\nseeds = 1\n[[condition]]\nname = "a"\nlearning = {episodes = %d}\n'
    first = load_suite(str(write(tmp_path, text % 30, "a.toml"))).runs()[0].run_id
    again = load_suite(str(write(tmp_path, text % 30, "b.toml"))).runs()[0].run_id
    changed = load_suite(str(write(tmp_path, text % 31, "c.toml"))).runs()[0].run_id
    assert first == again
    assert changed != first and changed.rsplit("__", 1)[0] == first.rsplit("__", 1)[0]


def test_scenario_files_are_relative_to_the_suite(tmp_path: Path):
    scene = (bundled_scenarios()["seed-triangle"]).read_text(encoding="utf-8").replace(
        'name = "seed-triangle"', 'name = "my-scene"')
    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "mine.toml").write_text(scene, encoding="utf-8")
    suite = load_suite(str(write(tmp_path, 'name = "s"\nscenarios = ["scenes/mine.toml", "no-hidden"]\n')))
    assert [name for name, _ in suite.scenarios] == ["my-scene", "no-hidden"]
    assert [c.name for c in suite.conditions] == ["default"]
    assert suite.seeds == (0, 1, 2)


@pytest.mark.parametrize(("body", "field"), [
    ('scenarios = ["seed-triangle"]', "name"),
    ('name = "s"', "scenarios"),
    ('name = "s"\nscenarios = ["nowhere"]', "scenarios[0]"),
    ('name = "s"\nscenarios = ["seed-triangle", "seed-triangle"]', "scenarios[1]"),
    ('name = "s"\nscenarios = ["seed-triangle"]\nseeds = 0', "seeds"),
    ('name = "s"\nscenarios = ["seed-triangle"]\nseeds = [1, 1]', "seeds"),
    ('name = "s"\nscenarios = ["seed-triangle"]\ncolour = 1', "colour"),
    ('name = "s"\nscenarios = ["seed-triangle"]\n[defaults]\nphysics = "sometimes"', "defaults.physics"),
    ('name = "s"\nscenarios = ["seed-triangle"]\n[defaults]\nlearning = { episodez = 3 }',
     "defaults.learning.episodez"),
    ('name = "s"\nscenarios = ["seed-triangle"]\n[defaults]\nlearning = { episodez = 3 }\n[[condition]]\nname = "a"',
     "defaults.learning.episodez"),
    ('name = "s"\nscenarios = ["seed-triangle"]\n[[condition]]\ncombiner = "adaptive"', "condition[0].name"),
    ('name = "s"\nscenarios = ["seed-triangle"]\n[[condition]]\nname = "a b"', "condition[0].name"),
    ('name = "s"\nscenarios = ["seed-triangle"]\n[[condition]]\nname = "a"\ntrainer = "guru"',
     "condition[0].trainer"),
    ('name = "s"\nscenarios = ["seed-triangle"]\n[[condition]]\nname = "a"\ntrainer_params = { consistency = 3 }',
     "condition[0].trainer_params.consistency"),
    ('name = "s"\nscenarios = ["seed-triangle"]\n[[condition]]\nname = "a"\ncombiner_params = { nope = 1 }',
     "condition[0].combiner_params.nope"),
    ('name = "s"\nscenarios = ["seed-triangle"]\n[[condition]]\nname = "a"\n[[condition]]\nname = "a"',
     "condition[1].name"),
    ('name = "s"\nscenarios = ["seed-triangle"]\n[grid]\ncombiner = ["env-only", "bogus"]',
     "grid[combiner=bogus].combiner"),
    ('name = "s"\nscenarios = ["seed-triangle"]\n[grid]\ncombiner = []', "grid.combiner"),
    # the value is the fault, not the condition name made of it ("-1" cannot start a folder name)
    ('name = "s"\nscenarios = ["seed-triangle"]\n[grid]\nlearning = { episodes = [50, -1] }',
     "grid[episodes=-1].learning.episodes"),
    ('name = "s"\nscenarios = ["seed-triangle"]\nname = "t"', "toml"),
    ('name = "s"\nscenarios = ["seed-triangle"]\nrun_timeout_s = 0', "run_timeout_s"),
    ('name = "s"\nscenarios = ["seed-triangle"]\nrun_timeout_s = "1h"', "run_timeout_s"),
    ('name = "s"\nscenarios = ["seed-triangle"]\nrun_timeout_s = inf', "run_timeout_s"),
    ('name = "s"\nscenarios = ["seed-triangle"]\nrun_timeout_s = 1e10', "run_timeout_s"),
])
def test_a_bad_suite_names_the_file_and_the_field(tmp_path: Path, body: str, field: str):
    path = write(tmp_path, body + "\n")
    with pytest.raises(InputError) as info:
        load_suite(str(path))
    assert info.value.source == str(path)
    assert info.value.where == field


def test_a_broken_scenario_in_a_suite_names_the_scenario_file(tmp_path: Path):
    (tmp_path / "broken.toml").write_text('name = "broken"\n[[block]]\nname = "b1"\ncolor = "mauve"\n'
                                          'shape = "square"\n[goal]\nstack_all = true\n', encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_suite(str(write(tmp_path, 'name = "s"\nscenarios = ["broken.toml"]\n')))
    assert info.value.source == str(tmp_path / "broken.toml")
    assert info.value.where == "block[0].color"


def test_a_suite_time_limit_is_read_and_kept_by_seed_overrides(tmp_path: Path):
    suite = load_suite(str(write(tmp_path, 'name = "s"\nscenarios = ["seed-triangle"]\nrun_timeout_s = 90\n')))
    assert suite.run_timeout_s == 90.0 and suite.with_seed_count(4).run_timeout_s == 90.0
    assert load_suite("quick").run_timeout_s == 600.0  # the bundled suites stop a hung run


def test_unknown_suite_name():
    with pytest.raises(InputError) as info:
        load_suite("no-such-suite")
    assert info.value.source == "--suite" and "quick" in info.value.message


def test_a_condition_that_sets_no_physics_or_learn_mode_leaves_the_scenarios_own(tmp_path: Path):
    from tabletop.scenario import load_scene
    from tabletop.settings import resolve

    scene_file = tmp_path / "every.toml"
    seed = (Path(__file__).parents[3] / "tabletop" / "scenarios" / "seed-triangle.toml").read_text(encoding="utf-8")
    scene_file.write_text(seed.replace('name = "seed-triangle"', 'name = "every"')
                          + '\n[learning]\nphysics = "every-step"\nlearn = "after-failure"\n', encoding="utf-8")
    suite = load_suite(str(write(tmp_path, 'name = "s"\nscenarios = ["every.toml"]\nseeds = 1\n')))
    (spec,) = suite.runs()
    options = spec.options("off")
    assert options.physics is None and options.learn is None
    settings = resolve(load_scene(spec.scenario_path), options)
    assert (settings.config.physics, settings.config.learn) == ("every-step", "after-failure")
    assert settings.origin("learning.physics") == f"{scene_file}: learning"
    assert settings.origin("learning.episodes") == "default"


def test_a_failed_record_says_what_would_have_run_as_an_ok_one_does(tmp_path: Path):
    from tabletop.bench.results import failed_record
    from tabletop.scenario import load_scene
    from tabletop.settings import resolve

    suite = load_suite(str(write(tmp_path, 'name = "s"\nscenarios = ["seed-triangle"]\nseeds = 1\n'
                                           '[[condition]]\nname = "quiet"\ntrainer = "oracle"\n')))
    (spec,) = suite.runs()
    assert spec.condition.physics is None and spec.condition.trainer == "oracle"
    settings = resolve(load_scene(spec.scenario_path), spec.options("off"))
    record = failed_record(spec, "RuntimeError: boom", "runs/x", what_ran=settings.what_ran())
    assert (record["physics"], record["trainer"], record["combiner"]) == ("cached", None, "env-only")


def test_a_trainer_crossed_with_a_feedback_blind_combiner_is_warned_about(tmp_path: Path, capsys):
    from tabletop.bench.runner import _resolve_runs

    path = tmp_path / "cross.toml"
    path.write_text('name = "cross"\nscenarios = ["seed-triangle"]\nseeds = [0]\n'
                    '[grid]\ncombiner = ["env-only", "adaptive"]\ntrainer = ["noisy"]\n', encoding="utf-8")
    _resolve_runs(load_suite(str(path)).runs(), "off")
    warned = capsys.readouterr().err.strip().splitlines()
    assert len(warned) == 1 and warned[0].startswith("warning: condition ")
    assert "trainer noisy takes no part: combiner env-only ignores feedback" in warned[0]


def test_a_condition_s_bad_or_unheard_trainer_parameters_are_named_by_file_scenario_and_condition(
        tmp_path: Path, capsys):
    from tabletop.bench.runner import _resolve_runs

    path = tmp_path / "params.toml"
    path.write_text('name = "params"\nscenarios = ["seed-triangle"]\nseeds = [0]\n'
                    '[defaults]\ntrainer_params = { knowledge = [0] }\n', encoding="utf-8")
    with pytest.raises(InputError) as info:  # seed-triangle has no hidden rule to know
        _resolve_runs(load_suite(str(path)).runs(), "off")
    assert info.value.source == f"{path}: scenario seed-triangle: condition default.trainer_params"
    path.write_text('name = "params"\nscenarios = ["seed-triangle"]\nseeds = [0]\n'
                    '[defaults]\ntrainer_params = { consistency = 0.5 }\n', encoding="utf-8")
    _resolve_runs(load_suite(str(path)).runs(), "off")
    assert capsys.readouterr().err.strip().splitlines() == [
        ("warning: condition default: trainer_params consistency takes no part: combiner env-only ignores feedback, "
         "so its runs repeat those without a trainer")]
