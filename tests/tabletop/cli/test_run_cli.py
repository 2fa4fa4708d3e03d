"""End to end through the CLI: the closed loop on the bundled scenarios, in MuJoCo physics."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from kb.cells import forbidden_pairs
from kb.rules import load_rule_file
from tabletop.scenario import load_scene, resolve_scene_path

pytestmark = [pytest.mark.physics, pytest.mark.slow]

TABLETOP = [sys.executable, "-m", "tabletop.cli"]


def tabletop(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*TABLETOP, *args], check=False, capture_output=True, text=True, timeout=600)


def run_scenario(tmp_path_factory, name: str, *extra: str) -> tuple[dict, Path]:
    out = tmp_path_factory.mktemp(name)
    proc = tabletop("run", name, "--out", str(out), "--seed", "0", *extra)
    assert proc.returncode == 0, proc.stderr
    return json.loads((out / "summary.json").read_text()), out


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    proc = tabletop("demo", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    return json.loads((out / "summary.json").read_text()), out


def test_demo_first_plan_fails_in_physics(demo):
    summary, _ = demo
    assert summary["first_plan"] == ["put(b3,b2)", "put(b1,b3)"]
    assert summary["first_plan_succeeded"] is False
    assert summary["failures"][0]["action"] == "put(b3,b2)"
    assert "on(b3,b2)" in summary["failures"][0]["expected"]
    assert "on(b3,b2)" not in summary["failures"][0]["observed"]


def test_demo_learns_exactly_the_triangle_cells(demo):
    summary, out = demo
    scene = load_scene(resolve_scene_path("seed-triangle"))
    combos = scene.space.combinations()
    rules = load_rule_file(out / "learned.lp")
    assert [r.text for r in rules] == summary["learned_rules"]
    forbidden = forbidden_pairs(rules, combos)
    expected = {(i, j) for i in range(len(combos)) for j, t in enumerate(combos) if t["shape"] == "triangle"}
    assert forbidden == expected
    assert summary["rule_f1"] == 1.0
    assert (out / "learned.lp").read_text().count("% ") >= 1  # provenance comments


def test_demo_final_plan_puts_the_triangle_on_top_and_succeeds(demo):
    summary, out = demo
    assert summary["final_plan_succeeded"] is True
    assert summary["goal_reachable"] is True
    assert summary["final_plan"][-1].startswith("put(b2,")
    for name in ("summary.json", "learned.lp", "run.rrd", "learning_curve.png"):
        assert (out / name).exists(), name
    assert summary["physics_trials"] > 0 and summary["episodes"] > 0


def test_demo_summary_has_every_contract_field(demo):
    summary, _ = demo
    for key in ("scenario", "seed", "physics", "trainer", "combiner", "first_plan", "first_plan_succeeded",
                "failures", "learned_rules", "final_plan", "final_plan_succeeded", "goal_reachable",
                "rule_precision", "rule_recall", "rule_f1", "physics_trials", "episodes", "feedback_signals",
                "wall_time_s", "learner", "physics_failures"):
        assert key in summary, key
    assert summary["learner"] == "relational" and 0 < summary["physics_failures"] <= summary["physics_trials"]


def test_learned_rules_load_again_with_kb(demo):
    _, out = demo
    proc = tabletop("plan", "seed-triangle", "--kb", str(out / "learned.lp"), "--json")
    assert proc.returncode == 0, proc.stderr
    payload = json.loads(proc.stdout)
    assert payload["reachable"] is True and payload["plan"][-1].startswith("put(b2,")


def test_a_run_starts_from_learned_rules_given_with_kb(demo, tmp_path_factory):
    first, out = demo
    summary, _ = run_scenario(tmp_path_factory, "seed-triangle", "--rerun", "off", "--kb", str(out / "learned.lp"))
    assert summary["known_rules"] == first["learned_rules"]  # known from the start ...
    assert summary["learned_rules"] == []  # ... so nothing is left to learn
    assert summary["rule_f1"] == 1.0 and summary["final_plan_succeeded"]


def test_a_bad_kb_file_exits_2_before_anything_is_written(tmp_path):
    bad = tmp_path / "bad.lp"
    bad.write_text("foo(X).\n")
    proc = tabletop("run", "seed-triangle", "--out", str(tmp_path / "o"), "--kb", str(bad))
    assert proc.returncode == 2 and proc.stderr.startswith(f"error: {bad}: line 1:")
    assert not (tmp_path / "o").exists()


def test_three_triangles_end_unreachable(tmp_path_factory):
    summary, _ = run_scenario(tmp_path_factory, "fig3-triangles", "--rerun", "off")
    assert summary["first_plan_succeeded"] is False
    assert summary["goal_reachable"] is False
    assert summary["final_plan"] is None


@pytest.mark.parametrize("name", ["hidden-color", "hidden-same-color"])
def test_hidden_rules_are_discovered(tmp_path_factory, name):
    summary, _ = run_scenario(tmp_path_factory, name, "--rerun", "off")
    assert summary["rule_f1"] >= 0.9, summary["learned_rules"]
    assert summary["final_plan_succeeded"] is True


def test_no_hidden_rule_learns_nothing_that_forbids(tmp_path_factory):
    summary, out = run_scenario(tmp_path_factory, "no-hidden", "--rerun", "off")
    scene = load_scene(resolve_scene_path("no-hidden"))
    rules = load_rule_file(out / "learned.lp")
    assert forbidden_pairs(rules, scene.space.combinations()) == set() if rules else True
    assert summary["final_plan_succeeded"] is True


def test_same_seed_same_summary(tmp_path):
    scenario = tmp_path / "small.toml"
    text = resolve_scene_path("seed-triangle").read_text()
    scenario.write_text(text + "\n[learning]\nepisodes = 60\nvariations = 2\n")
    summaries = []
    for i in range(2):
        out = tmp_path / f"out{i}"
        proc = tabletop("run", str(scenario), "--out", str(out), "--seed", "7", "--rerun", "off")
        assert proc.returncode == 0, proc.stderr
        summary = json.loads((out / "summary.json").read_text())
        summary.pop("wall_time_s"), summary.pop("probe_time_s")
        summaries.append(summary)
    assert summaries[0] == summaries[1]


def test_bad_learning_parameter_exits_2(tmp_path):
    scenario = tmp_path / "bad.toml"
    scenario.write_text(resolve_scene_path("seed-triangle").read_text() + "\n[learning]\nepisodez = 3\n")
    out = tmp_path / "out"
    proc = tabletop("run", str(scenario), "--out", str(out), "--rerun", "off")
    assert proc.returncode == 2
    assert proc.stderr.startswith("error:") and "episodez" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize("args, named", [
    (["--learner", "deep"], "--learner"),
    (["--physics-budget", "-3"], "--physics-budget"),
    (["--physics", "every-step", "--learner", "relational"], "physics"),
])
def test_bad_learner_options_exit_2_naming_the_option(tmp_path, args, named):
    out = tmp_path / "out"
    proc = tabletop("run", "seed-triangle", "--out", str(out), "--rerun", "off", *args)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith("error:") and named in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize("line, key", [('learner = "deep"', "learner"), ('exploration = "greedy"', "exploration"),
                                       ("physics_budget = -1", "physics_budget"),
                                       ('physics_budget = "9"', "physics_budget")])
def test_bad_learner_keys_in_a_scenario_exit_2_naming_file_and_key(tmp_path, line, key):
    scenario = tmp_path / "bad.toml"
    scenario.write_text(resolve_scene_path("seed-triangle").read_text() + f"\n[learning]\n{line}\n")
    proc = tabletop("run", str(scenario), "--out", str(tmp_path / "out"), "--rerun", "off")
    assert proc.returncode == 2
    assert proc.stderr.startswith("error:") and key in proc.stderr and "bad.toml" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_tabular_learner_and_a_budget_from_the_command_line(tmp_path_factory):
    tabular, _ = run_scenario(tmp_path_factory, "seed-triangle", "--learner", "tabular", "--rerun", "off")
    assert tabular["learner"] == "tabular" and tabular["rule_f1"] == 1.0 and tabular["exploration"] is None
    budget, _ = run_scenario(tmp_path_factory, "seed-triangle", "--physics-budget", "5", "--rerun", "off")
    assert budget["learner"] == "relational" and budget["physics_budget_reached"] is True
    assert budget["learning_trials"] == 5 and budget["physics_budget"] == 5
    assert budget["physics_trials"] >= 5 + len(budget["first_plan"]) - 1  # plan puts are not counted in it


def test_demo_recording_shows_plans_failure_rules_and_scene(demo):
    from tests.tabletop.rrd_helpers import has_failure, has_rule, read_recording

    summary, out = demo
    path = out / "run.rrd"
    assert path.stat().st_size < 50 * 1024 * 1024
    rec = read_recording(path)
    entities = rec.entities()
    for entity in ("world/table", "world/blocks/b1", "world/blocks/b2", "world/blocks/b3", "world/gripper",
                   "kb/plan", "kb/rules", "kb/legal_actions", "failures", "learning/utility_table",
                   "learning/curves/reward"):
        assert entity in entities, entity
    assert has_failure(rec, "put(b3,b2)")
    assert has_rule(rec, summary["learned_rules"][0])
    assert {"episode", "step", "sim_time"} <= set(rec.timelines())
    if os.environ.get("MUJOCO_GL") == "egl":  # `make test` sets it: snapshots at failures and plan ends
        assert "world/camera" in entities and rec.archetypes("world/camera") & {"Image", "EncodedImage"}


def test_rerun_off_writes_no_recording(tmp_path):
    scenario = tmp_path / "small.toml"
    scenario.write_text(resolve_scene_path("no-hidden").read_text() + "\n[learning]\nepisodes = 20\nvariations = 0\n")
    out = tmp_path / "out"
    proc = tabletop("run", str(scenario), "--out", str(out), "--rerun", "off")
    assert proc.returncode == 0, proc.stderr
    assert not list(out.glob("*.rrd")) and not list(out.glob(".*rrd*"))
    assert (out / "summary.json").exists()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the refusal tested is Linux's missing display")
def test_a_viewer_that_cannot_start_and_an_out_that_cannot_be_made_exit_2_with_nothing_written(tmp_path):
    # A viewer (the venv's) but no display for it, on a CI runner: with CI set rerun itself would warn first.
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env.update(PATH="/nonexistent", CI="true")
    out = tmp_path / "spawned"
    proc = subprocess.run([*TABLETOP, "run", "seed-triangle", "--out", str(out), "--rerun", "spawn"],
                          check=False, capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 2 and not out.exists()
    assert proc.stderr.startswith("error: --rerun: spawn: ") and len(proc.stderr.strip().splitlines()) == 1
    blocker = tmp_path / "afile"
    blocker.write_text("")
    for command in (["run", "seed-triangle"], ["demo"], ["probe", "seed-triangle"]):
        proc = tabletop(*command, "--out", str(blocker / "sub"))
        assert proc.returncode == 2, (command, proc.stderr)
        assert proc.stderr.strip() == f"error: --out: {blocker / 'sub'}: cannot be created: {blocker} is not a folder"
        for where, problem in (("/proc/tabletop-out", "cannot be created"), ("/proc", "is not writable")):
            proc = tabletop(*command, "--out", where)  # refused even to root, whom os.access lets by
            assert proc.returncode == 2 and proc.stderr.startswith(f"error: --out: {where}: {problem}: /proc: ")
            assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr


def test_a_bad_value_exits_2_with_one_line_and_no_warning_before_it(tmp_path):
    proc = tabletop("run", "seed-triangle", "--out", str(tmp_path / "o"), "--trainer", "bogus", "--rerun", "off")
    assert proc.returncode == 2 and proc.stderr.startswith("error: --trainer: bogus")
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    scenario = tmp_path / "typo.toml"  # a table execute and probe do not use is still judged
    scenario.write_text(resolve_scene_path("seed-triangle").read_text() + "\n[learning]\nepisodez = 3\n")
    for command in (["execute", str(scenario), "--actions", "put(b3,b2)"], ["probe", str(scenario)]):
        proc = tabletop(*command, "--out", str(tmp_path / "x"))
        assert proc.returncode == 2 and "episodez" in proc.stderr, (command, proc.stderr)
        assert len(proc.stderr.strip().splitlines()) == 1 and not (tmp_path / "x").exists()


def test_a_trainer_named_with_a_combiner_that_ignores_feedback_is_warned_about(tmp_path):
    proc = tabletop("run", "seed-triangle", "--out", str(tmp_path / "w"), "--trainer", "noisy", "--rerun", "off")
    assert proc.returncode == 0, proc.stderr
    assert "warning: --trainer noisy takes no part: --combiner env-only ignores feedback" in proc.stderr
    assert json.loads((tmp_path / "w" / "summary.json").read_text())["trainer"] is None
    # the same for a preset the scenario names, whose [combiner] table holds another combiner's parameters
    scenario = tmp_path / "trained.toml"
    scenario.write_text(resolve_scene_path("seed-triangle").read_text()
                        + '\n[trainer]\npreset = "noisy"\n\n[combiner]\nbeta = 2.0\n')
    proc = tabletop("run", str(scenario), "--out", str(tmp_path / "f"), "--rerun", "off")
    assert proc.returncode == 0, proc.stderr
    assert f"warning: {scenario}: trainer.preset noisy takes no part: --combiner env-only" in proc.stderr


def test_a_run_streaming_to_a_viewer_that_is_not_there_still_ends():
    """rerun's flush waited forever for an absent viewer after a whole run (not after a few rows):
    closing now gives up after a bounded wait and warns."""
    import socket
    import threading
    import warnings

    from tabletop.closed_loop import RunOptions, run_scene
    from tabletop.telemetry import Telemetry

    with socket.socket() as sock:  # a port that nothing listens on
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    telemetry = Telemetry("connect", address=f"rerun+http://127.0.0.1:{port}/proxy", recording_id="absent")
    run_scene(load_scene(resolve_scene_path("seed-triangle")), RunOptions(seed=0, rerun="connect"),
              telemetry=telemetry)
    caught: list[warnings.WarningMessage] = []

    def close() -> None:
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            telemetry.close()
        caught.extend(seen)

    closer = threading.Thread(target=close, daemon=True)  # a hang fails this test instead of stalling the suite
    closer.start()
    closer.join(timeout=120)
    assert not closer.is_alive(), "close() hung on an absent viewer"
    assert any("did not take the recording" in str(w.message) for w in caught)


def test_each_condition_of_a_scene_and_seed_records_under_its_own_id():
    from tabletop.closed_loop import RunOptions, recording_id

    scene = load_scene(resolve_scene_path("seed-triangle"))
    base = recording_id(scene, RunOptions(seed=0))
    assert recording_id(scene, RunOptions(seed=0, physics="cached", rerun="off")) == base  # same run
    others = [RunOptions(seed=1), RunOptions(seed=0, combiner="policy-shaping", trainer="noisy"),
              RunOptions(seed=0, physics="every-step"), RunOptions(seed=0, learning_params={"episodes": 50})]
    ids = [recording_id(scene, options) for options in others]
    assert base not in ids and len(set(ids)) == len(ids)


def test_the_recording_id_follows_what_runs_not_how_it_was_spelt():
    from tabletop.closed_loop import RunOptions, recording_id

    scene = load_scene(resolve_scene_path("seed-triangle"))
    shaped = recording_id(scene, RunOptions(seed=0, combiner="reward-shaping", combiner_params={"beta": 2.0}))
    assert recording_id(scene, RunOptions(seed=0, combiner="reward-shaping", combiner_params={"beta": "2.0"})) \
        == shaped  # a --combiner-param string and a suite number
    assert recording_id(scene, RunOptions(seed=0, trainer_params={"consistency": 0.5})) \
        == recording_id(scene, RunOptions(seed=0))  # env-only: the trainer takes no part


@pytest.mark.parametrize("entry", [[], ["-m", "tabletop"]])
def test_no_command_is_one_error_line_with_the_help_on_stdout(entry):
    """CONTRACT 3: bad input exits 2 with one ``error:`` line on stderr (the help went to stderr before)."""
    command = [sys.executable, *entry] if entry else TABLETOP
    result = subprocess.run(command, check=False, capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert result.stderr.splitlines() == [("error: no command given: choose one of run, demo, execute, probe, plan, "
                                          "bench (tabletop COMMAND --help)")]
    assert result.stdout.startswith("Usage: ") and "bench" in result.stdout


def test_no_command_with_stdout_full_still_says_what_is_wrong():
    with open("/dev/full", "w") as full:
        result = subprocess.run(TABLETOP, check=False, stdout=full, stderr=subprocess.PIPE, text=True, timeout=120)
    assert result.returncode == 2 and result.stderr.splitlines()[0].startswith("error: no command given")

