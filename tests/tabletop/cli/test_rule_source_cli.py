"""``--rule-source``, ``[learning] rule_source`` and the suite key, end to end through the CLI."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from kb.errors import InputError
from tabletop.bench.suite import load_suite, suite_from_dict
from tabletop.scenario import load_scene, resolve_scene_path
from tabletop.settings import RunOptions, resolve

TABLETOP = [sys.executable, "-m", "tabletop.cli"]
TRIANGLE_RULE = "-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."


def tabletop(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*TABLETOP, *args], check=False, capture_output=True, text=True, timeout=600)


def one_error_line(proc: subprocess.CompletedProcess, *named: str) -> None:
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith("error:") and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    for text in named:
        assert text in proc.stderr, proc.stderr


def test_a_bad_rule_source_flag_exits_2_naming_the_flag(tmp_path):
    out = tmp_path / "out"
    proc = tabletop("run", "seed-triangle", "--out", str(out), "--rerun", "off", "--rule-source", "paper")
    one_error_line(proc, "--rule-source", "paper", "gated, physics or utility")
    assert not out.exists() or not any(out.iterdir())


def test_a_bad_rule_source_in_a_scenario_exits_2_naming_file_and_key(tmp_path):
    scenario = tmp_path / "bad.toml"
    scenario.write_text(resolve_scene_path("seed-triangle").read_text() + '\n[learning]\nrule_source = "paper"\n')
    proc = tabletop("run", str(scenario), "--out", str(tmp_path / "out"), "--rerun", "off")
    one_error_line(proc, "bad.toml", "rule_source", "gated, physics, utility")


def test_a_bad_rule_source_in_a_suite_exits_2_naming_file_and_key(tmp_path):
    suite = tmp_path / "bad-suite.toml"
    suite.write_text('name = "bad"\nscenarios = ["seed-triangle"]\n\n[[condition]]\nname = "x"\n'
                     'rule_source = "paper"\n')
    proc = tabletop("bench", "--suite", str(suite), "--out", str(tmp_path / "out"), "--rerun", "off")
    one_error_line(proc, "bad-suite.toml", "condition[0].rule_source")
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_the_flag_wins_over_the_scenario_and_is_blamed_as_such():
    scene = load_scene(resolve_scene_path("seed-triangle"))
    settings = resolve(scene, RunOptions(rule_source="utility"))
    assert settings.config.rule_source == "utility" and settings.origin("learning.rule_source") == "--rule-source"
    assert resolve(scene, RunOptions()).config.rule_source == "gated"
    with pytest.raises(InputError) as err:
        resolve(scene, RunOptions(rule_source="paper", source="s.toml: condition c"))
    assert err.value.source == "s.toml: condition c.rule_source"


def test_a_suite_condition_or_its_grid_sets_the_rule_source(tmp_path):
    data = {"name": "ablate", "scenarios": ["seed-triangle"], "grid": {"rule_source": ["gated", "utility"]},
            "condition": [{"name": "by-table", "learning": {"rule_source": "physics"}}]}
    suite = suite_from_dict(data, "ablate.toml", base_dir=tmp_path)
    assert [(c.name, c.rule_source, dict(c.learning)) for c in suite.conditions] == [
        ("by-table", None, {"rule_source": "physics"}), ("gated", "gated", {}), ("utility", "utility", {})]
    gated, default = suite.conditions[1], suite_from_dict({"name": "d", "scenarios": ["seed-triangle"]},
                                                          "d.toml", base_dir=tmp_path).conditions[0]
    assert "rule_source" in gated.as_dict() and "rule_source" not in default.as_dict()  # old run ids stay
    ran = {spec.condition.name: resolve(load_scene(Path(spec.scenario_path)), spec.options("off")).config.rule_source
           for spec in suite.runs()}
    assert ran == {"by-table": "physics", "gated": "gated", "utility": "utility"}


@pytest.mark.parametrize("name", ["standard", "full"])
def test_the_standard_and_full_suites_hold_both_ablations(name):
    suite = load_suite(name)
    ablations = {c.name: c for c in suite.conditions if c.rule_source is not None}
    assert set(ablations) == {"rules-physics", "rules-utility"}
    for condition in ablations.values():
        assert condition.combiner == "env-only" and condition.trainer is None
    assert ablations["rules-physics"].rule_source == "physics"
    assert ablations["rules-utility"].rule_source == "utility"
    assert any(c.name == "env-only" and c.rule_source is None for c in suite.conditions)  # the gated baseline


@pytest.mark.parametrize("name", ["standard", "full"])
def test_the_standard_and_full_suites_hold_the_rules_held_condition(name):
    suite = load_suite(name)
    held = next(c for c in suite.conditions if c.name == "rules-held")
    assert held.combiner == "env-only" and held.trainer is None and held.rule_source is None
    assert dict(held.learning_params) == {"adopt_rules": "at-checkpoints"}
    spec = next(s for s in suite.runs() if s.condition.name == "rules-held")
    assert resolve(load_scene(Path(spec.scenario_path)), spec.options("off")).config.adopt_rules == "at-checkpoints"


@pytest.mark.physics
@pytest.mark.slow
@pytest.mark.parametrize("source", ["gated", "physics", "utility"])
def test_each_rule_source_on_the_seed_scene(tmp_path, source):
    out = tmp_path / source
    proc = tabletop("run", "seed-triangle", "--out", str(out), "--rerun", "off", "--rule-source", source)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["rule_source"] == source
    if source != "utility":  # the physics-gated sources; docs/learner.md gives the utility source's figures
        rules = [r for r in summary["learned_rules"] if not r.startswith("holds(")]  # without the causal laws
        assert rules == [TRIANGLE_RULE] and summary["rule_f1"] == 1.0
    learned = (out / "learned.lp").read_text()
    blocker = "row of the utility table above the threshold" if source == "utility" else "cell observed to succeed"
    assert summary["learned_rules"] == [] or f"covers no {blocker}" in learned
