"""``--success-rates``, ``[learning] success_rates`` / ``rate_trials`` / ``replans``: what ``auto`` resolves
to, and bad values exiting 2 with one line naming the flag or the file and key."""

from __future__ import annotations

import pytest

from kb.errors import InputError
from tabletop.scenario import load_scene, resolve_scene_path
from tabletop.settings import RunOptions, resolve
from tests.tabletop.cli.test_rule_source_cli import one_error_line, tabletop


@pytest.mark.parametrize("scenario, expected", [("noisy-towers", "on"), ("seed-triangle", "off"),
                                                ("scale-6", "off")])
def test_auto_is_on_where_the_physics_varies_outcomes(scenario, expected):
    scene = load_scene(resolve_scene_path(scenario))
    assert resolve(scene, RunOptions()).config.success_rates == expected
    assert resolve(scene, RunOptions(success_rates="off")).config.success_rates == "off"
    settings = resolve(scene, RunOptions(success_rates="on"))
    assert settings.config.success_rates == "on" and settings.origin("learning.success_rates") == "--success-rates"


def test_a_bad_success_rates_flag_exits_2_naming_the_flag(tmp_path):
    out = tmp_path / "out"
    proc = tabletop("run", "seed-triangle", "--out", str(out), "--rerun", "off", "--success-rates", "maybe")
    one_error_line(proc, "--success-rates", "maybe", "auto, on or off")
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize("line, named", [('success_rates = "always"', "auto, on, off"),
                                         ("rate_trials = -1", "rate_trials"), ("rate_std = 0.7", "rate_std"),
                                         ("replans = 1000", "replans"),
                                         ('replans = "2"', "replans"),
                                         ("survey_trials = -1", "survey_trials"),
                                         ('rate_model = "forest"', "auto, groups, tree")])
def test_bad_values_in_a_scenario_exit_2_naming_file_and_key(tmp_path, line, named):
    scenario = tmp_path / "bad.toml"
    scenario.write_text(resolve_scene_path("seed-triangle").read_text() + f"\n[learning]\n{line}\n")
    proc = tabletop("run", str(scenario), "--out", str(tmp_path / "out"), "--rerun", "off")
    one_error_line(proc, "bad.toml", line.split(" =")[0], named)


@pytest.mark.physics
def test_a_run_with_a_survey_says_how_many_of_its_trials_the_survey_made(tmp_path):
    scenario = tmp_path / "survey.toml"
    scenario.write_text(resolve_scene_path("noisy-towers").read_text()
                        + "\n[learning]\nepisodes = 30\nvariations = 1\nsurvey_trials = 60\n")
    proc = tabletop("run", str(scenario), "--out", str(tmp_path / "out"), "--rerun", "off")
    assert proc.returncode == 0, proc.stderr
    assert "failed; 60 by the survey)" in proc.stdout


def test_a_bad_value_through_the_api_names_the_flag():
    scene = load_scene(resolve_scene_path("seed-triangle"))
    with pytest.raises(InputError, match="--success-rates"):
        resolve(scene, RunOptions(success_rates="yes"))
