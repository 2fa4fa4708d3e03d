"""Telemetry: write synthetic runs, read them back with ``rerun.chunk.RrdReader`` and check the content."""

from __future__ import annotations

import socket
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from kb.types import Block
from tabletop.recording import recording_id_for
from tabletop.sim.geometry import block_geometry
from tabletop.telemetry import EYE_OFFSET, Telemetry, flat_mesh
from tests.tabletop.rrd_helpers import (
    Recording,
    empty_views,
    has_failure,
    has_rule,
    read_blueprint,
    read_recording,
    time_panel,
    view_origins,
    views,
)

TRIANGLE_RULE = "-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."
BLOCKS = (Block("b1", "red", "square"), Block("b2", "red", "triangle"), Block("b3", "blue", "rectangle"))
EXPECTED = ["on(b1,table)", "on(b2,table)", "on(b3,b2)"]
OBSERVED = ["on(b1,table)", "on(b2,table)", "on(b3,table)"]
UTILITY = [("block_shape(Y,triangle)", 1.0), ("block_color(Y,red)", 0.25), ("a|b", -0.5)]


def _pose(x: float, z: float) -> list[float]:
    return [x, 0.0, z, 1.0, 0.0, 0.0, 0.0]


def scripted_run(tel: Telemetry, *, frames_per_put: int = 100, dt: float = 0.01) -> None:
    """A 3-block seed run in miniature: plan, failure of put(b3,b2), a rule, a new plan that succeeds."""
    tel.log_scene([block_geometry(b) for b in BLOCKS], (0.4, 0.4, 0.02), 0.0)
    tel.set_time(episode=0, step=0, sim_time=0.0)
    tel.log_plan(["put(b3,b2)", "put(b1,b3)"], horizon=2, reachable=True, label="first plan")
    tel.log_rules("% known rules\n")
    sim_time = 0.0
    for step, (mover, target_x, target_z) in enumerate([("b3", 0.1, 0.025), ("b3", 0.2, 0.0125)]):
        tel.set_time(step=step, sim_time=sim_time)
        tel.log_legal_actions(EXPECTED if step else ["on(b1,table)", "on(b2,table)", "on(b3,table)"],
                              ["put(b3,b2)", "put(b1,b3)"])
        for k in range(frames_per_put):
            sim_time += dt
            tel.set_time(sim_time=sim_time)
            s = (k + 1) / frames_per_put
            poses = {"b1": _pose(0.0, 0.025), "b2": _pose(0.1, 0.0217),
                     mover: _pose(target_x * s, 0.1 + target_z * s), "gripper": [target_x * s, 0.0, 0.15]}
            tel.log_poses(poses, force=k == frames_per_put - 1)
        if step == 0:
            tel.log_failure("put(b3,b2)", EXPECTED, OBSERVED, "b3")
            tel.log_image("world/camera", np.full((48, 64, 3), 120, dtype=np.uint8))
    tel.set_time(episode=1, step=2)
    tel.log_rules(f"% revision 1\n{TRIANGLE_RULE}\n")
    tel.log_utility_table(UTILITY)
    tel.log_scalar("learning/curves/reward", -1.0)
    tel.log_feedback(-1.0, "put(b3,b2)")
    tel.log_feedback(1.0, "put(b3,b1)")
    tel.log_plan(["put(b3,b1)", "put(b2,b3)"], horizon=2, reachable=True, label="replan")
    tel.log_plan([], horizon=4, reachable=False)


def _record(path: Path, recording_id: str = "seed-triangle-0", **kwargs: float) -> Recording:
    with Telemetry("save", path, recording_id=recording_id) as tel:
        scripted_run(tel, **kwargs)
    return read_recording(path)


@pytest.fixture(scope="module")
def run_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("tele") / "run.rrd"
    _record(path)
    return path


@pytest.fixture(scope="module")
def recording(run_file: Path) -> Recording:
    return read_recording(run_file)


def test_default_blueprint_is_sent_once(run_file: Path) -> None:
    blueprint = read_blueprint(run_file)
    assert blueprint.blueprints == 1
    assert view_origins(blueprint) == {
        "scene": "world", "camera": "world/camera", "failures": "failures",
        "plans and legal actions": "kb", "rules": "kb/rules",
        "utility table": "learning/utility_table", "utility bars": "learning/utility_table",
        "learning curves": "learning/curves", "feedback": "feedback", "feedback log": "feedback/events",
    }
    assert time_panel(blueprint)["timeline"] == "episode"


def test_a_learning_run_opens_on_its_last_episode_with_every_panel_filled(run_file: Path) -> None:
    blueprint = read_blueprint(run_file)
    # following: the time cursor stands at the end of the episode timeline
    assert time_panel(blueprint) == {"timeline": "episode", "play_state": "Following", "state": "Collapsed"}
    assert empty_views(read_recording(run_file), blueprint) == []
    panels = {row.entity: dict(row.components).get("PanelBlueprint:state") for row in blueprint.rows
              if row.entity in ("blueprint_panel", "selection_panel")}
    assert panels == {"blueprint_panel": (2,), "selection_panel": (2,)}  # collapsed: the views get the width


def _execute_like(tel: Telemetry) -> None:
    """What ``tabletop execute`` logs: the scene, poses on sim_time and step, a failure, an image."""
    tel.log_scene([block_geometry(b) for b in BLOCKS], (0.4, 0.4, 0.02), 0.0)
    for step in range(2):
        tel.set_time(step=step)
        for k in range(20):
            tel.set_time(sim_time=step + k * 0.01)
            tel.log_poses({"b3": _pose(0.01 * k, 0.1), "gripper": [0.0, 0.0, 0.15]})
    tel.log_poses({"b3": _pose(0.3, 0.05), "gripper": [0.0, 0.0, 0.15]}, force=True)  # the settled end pose
    tel.log_failure("put(b3,b2)", EXPECTED, OBSERVED, "b3")
    tel.log_image("world/camera", np.full((8, 8, 3), 90, dtype=np.uint8))


def test_a_recording_without_episodes_opens_on_sim_time_with_only_its_panels(tmp_path: Path) -> None:
    path = tmp_path / "exec.rrd"
    with Telemetry("save", path, recording_id="exec") as tel:
        _execute_like(tel)
        assert tel.opening_timeline() == "sim_time"
        assert tel.panels_with_data() == ["scene", "camera", "failures"]
    blueprint = read_blueprint(path)
    assert blueprint.blueprints == 1
    assert time_panel(blueprint)["timeline"] == "sim_time"  # it has no episode timeline to wait for
    assert time_panel(blueprint)["play_state"] == "Following"
    assert [v.name for v in views(blueprint)] == ["scene", "camera", "failures"]  # no KB/learning panels
    assert empty_views(read_recording(path), blueprint) == []
    # the 3-D eye looks at the blocks' last positions (only b3 here: its end pose), from EYE_OFFSET
    (eye,) = [dict(r.components) for r in blueprint.rows if r.entity.endswith("/EyeControls3D")]
    assert eye["EyeControls3D:look_target"][0] == pytest.approx((0.3, 0.0, 0.05))
    assert eye["EyeControls3D:position"][0] == pytest.approx(np.add((0.3, 0.0, 0.05), EYE_OFFSET))


def test_the_opening_timeline_is_the_one_the_data_is_on(tmp_path: Path) -> None:
    with Telemetry("save", tmp_path / "none.rrd", recording_id="none") as tel:
        assert tel.opening_timeline() is None and tel.panels_with_data() == []
        tel.set_time(step=3)
        tel.log_plan(["put(b1,b2)"], horizon=1, reachable=True)
        assert tel.opening_timeline() == "step" and tel.panels_with_data() == ["plans and legal actions"]
        tel.log_series("learning/curves/reward", [0, 1, 2], [1.0, 2.0, 3.0])  # episodes on their own column
        assert tel.opening_timeline() == "episode"
        assert tel.panels_with_data() == ["plans and legal actions", "learning curves"]


def test_a_log_before_any_time_is_at_the_start_not_static(tmp_path: Path) -> None:
    # the loop logs its first plan before it sets any time; an untimed row would be static in
    # Rerun, and a static row hides every later row of its entity (every later plan)
    path = tmp_path / "first.rrd"
    with Telemetry("save", path, recording_id="first") as tel:
        tel.log_scene([block_geometry(b) for b in BLOCKS], (0.4, 0.4, 0.02), 0.0)
        tel.log_plan(["put(b3,b2)"], horizon=1, reachable=True, label="first_plan")
        tel.set_time(step=0, sim_time=1.5)
        tel.log_poses({"b3": _pose(0.1, 0.1)})
        tel.set_time(episode=5)
        tel.log_plan(["put(b3,b1)"], horizon=1, reachable=True, label="plan 1")
    rec = read_recording(path)
    plans = rec.rows_of("kb/plan")
    assert [r.static for r in plans] == [False, False]
    assert dict(plans[0].times) == {"episode": 0, "step": 0, "sim_time": 0}
    assert dict(plans[1].times) == {"episode": 5, "step": 0, "sim_time": 1_500_000_000}
    (pose,) = [r for r in rec.rows_of("world/blocks/b3") if not r.static]
    assert dict(pose.times) == {"episode": 0, "step": 0, "sim_time": 1_500_000_000}
    assert all(r.static for r in rec.rows_of("world/table"))  # static geometry stays static


@pytest.mark.physics
@pytest.mark.slow
def test_real_run_and_execute_recordings_open_with_every_panel_filled(tmp_path: Path) -> None:
    cli = [sys.executable, "-m", "tabletop"]  # the `tabletop` command
    run, executed = tmp_path / "run", tmp_path / "execute"
    for args in (["run", "seed-triangle", "--out", str(run)],
                 ["execute", "seed-triangle", "--actions", "put(b3,b2);put(b1,b3)", "--out", str(executed),
                  "--rerun", "save"]):
        proc = subprocess.run([*cli, *args], capture_output=True, text=True, timeout=600, check=False)
        assert proc.returncode == 0, proc.stderr
    for out, timeline in ((run, "episode"), (executed, "sim_time")):
        blueprint, rec = read_blueprint(out / "run.rrd"), read_recording(out / "run.rrd")
        assert time_panel(blueprint)["timeline"] == timeline, out
        assert time_panel(blueprint)["play_state"] == "Following", out
        assert empty_views(rec, blueprint) == [], out
        assert not any(row.static for row in rec.rows_of("kb/plan"))
    names = {v.name for v in views(read_blueprint(run / "run.rrd"))}
    assert {"scene", "failures", "plans and legal actions", "rules", "utility table", "utility bars",
            "learning curves"} <= names
    assert "feedback" not in names  # no trainer in this run: no feedback to plot
    assert {v.name for v in views(read_blueprint(executed / "run.rrd"))} <= {"scene", "camera", "failures"}
    rec = read_recording(run / "run.rrd")
    failures = rec.rows_of("failures")  # the first plan's failure and the learning trials' on the scene's blocks
    assert len(failures) >= 2 and any(dict(r.times)["episode"] > 0 for r in failures)
    for shown in (r for r in rec.rows_of("world/highlight") if "Boxes3D:half_sizes" in dict(r.components)):
        (label,) = dict(shown.components)["Boxes3D:labels"]
        block, at = label.split("(")[1].split(",")[0], dict(shown.times)["sim_time"]
        poses = [r for r in rec.rows_of(f"world/blocks/{block}") if not r.static and dict(r.times)["sim_time"] == at]
        # the scene at the failure is where the put left the block, not the next reset's layout (it hid it)
        assert dict(poses[-1].components)["Transform3D:translation"] == dict(shown.components)["Transform3D:translation"]
    steps = [dict(r.times)["step"] for r in rec.rows_of("kb/legal_actions")]
    assert steps == sorted(set(steps))  # a plan's puts are numbered after the earlier plans', never again from 0


def test_entities_have_the_right_archetypes(recording: Recording) -> None:
    expected = {
        "world": {"ViewCoordinates"},
        "world/table": {"Boxes3D"},
        "world/blocks/b1": {"Boxes3D", "Transform3D"},
        "world/blocks/b2": {"Mesh3D", "Transform3D"},
        "world/blocks/b3": {"Boxes3D", "Transform3D"},
        "world/gripper": {"Boxes3D", "Transform3D"},
        "world/highlight": {"Boxes3D", "Transform3D", "Clear"},
        "world/camera": {"EncodedImage"},
        "kb/plan": {"TextLog"},
        "kb/legal_actions": {"TextLog"},
        "kb/rules": {"TextDocument"},
        "failures": {"TextLog"},
        "learning/utility_table": {"BarChart", "TextDocument"},
        "learning/curves/reward": {"Scalars"},
        "feedback/signal": {"Scalars", "SeriesPoints"},
        "feedback/events": {"TextLog"},
    }
    assert recording.entities() == set(expected)
    for entity, archetypes in expected.items():
        assert recording.archetypes(entity) == archetypes, entity


def test_geometry_is_static_and_poses_are_timed(recording: Recording) -> None:
    for entity in ("world/table", "world/blocks/b1", "world/blocks/b2", "world/gripper"):
        shapes = [r for r in recording.rows_of(entity) if "rerun.archetypes.Transform3D" not in r.archetypes]
        assert len(shapes) == 1 and shapes[0].static, entity
    poses = [r for r in recording.rows_of("world/blocks/b3") if not r.static]
    assert poses and all(dict(r.times).keys() == {"episode", "step", "sim_time"} for r in poses)
    # the table's top lies at table_top_z = 0: centre 0.02 below it
    assert recording.values("world/table", "Boxes3D:centers")[0][0][2] == pytest.approx(-0.02)
    # colours come from BlockGeometry.rgba (red 0.85 -> 217)
    (red,) = recording.values("world/blocks/b1", "Boxes3D:colors")[0]
    assert red >> 24 == 217


def test_no_wall_clock_only_our_timelines(recording: Recording) -> None:
    assert recording.timelines() == {"episode", "step", "sim_time"}
    assert not any(e.startswith("__") for e in recording.entities())  # no start-time property
    assert recording.application_id == "tabletop" and recording.recording_id == "seed-triangle-0"
    assert recording.blueprints == 1


def test_prism_is_a_flat_shaded_outward_mesh(recording: Recording) -> None:
    (positions,) = recording.values("world/blocks/b2", "Mesh3D:vertex_positions")
    (normals,) = recording.values("world/blocks/b2", "Mesh3D:vertex_normals")
    assert len(positions) == 24 and len(normals) == 24  # 8 triangles, vertices per face
    geometry = block_geometry(BLOCKS[1])
    assert np.max(np.abs(np.asarray(positions)), axis=0) == pytest.approx(geometry.half_extents, rel=1e-6)
    points, face_normals = flat_mesh(geometry.vertices, geometry.faces)
    centroids = points.reshape(-1, 3, 3).mean(axis=1)
    assert np.all(np.einsum("ij,ij->i", centroids, face_normals[::3]) > 0)


def test_quaternion_goes_from_mujoco_wxyz_to_rerun_xyzw(tmp_path: Path) -> None:
    path = tmp_path / "q.rrd"
    with Telemetry("save", path, recording_id="q") as tel:
        tel.set_time(sim_time=0.5)
        tel.log_poses({"b1": [1.0, 2.0, 3.0, 0.5, 0.1, 0.2, 0.3]})
    rec = read_recording(path)
    assert rec.values("world/blocks/b1", "Transform3D:translation") == [((1.0, 2.0, 3.0),)]
    (quat,) = rec.values("world/blocks/b1", "Transform3D:quaternion")
    assert quat[0] == pytest.approx((0.1, 0.2, 0.3, 0.5))


def test_failure_is_a_warning_with_expected_and_observed(recording: Recording) -> None:
    assert has_failure(recording, "put(b3,b2)")
    (text,) = recording.texts("failures")
    assert "expected: " + " ".join(EXPECTED) in text
    assert "observed: " + " ".join(OBSERVED) in text
    assert "missing: on(b3,b2); unexpected: on(b3,table)" in text
    # the row's first line, all the panel shows unclicked, says what went wrong
    assert text.splitlines()[0] == "put(b3,b2) failed (block b3): missing: on(b3,b2); unexpected: on(b3,table)"
    assert not has_failure(recording, "put(b1,b3)")


def test_the_rules_panel_shows_the_rules_before_their_comments() -> None:
    from tabletop.telemetry import rules_first

    text = ("% learned in round 1: target shape triangle\n% covers: a long list\n"
            "-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I).\n")
    shown = rules_first(text)
    assert shown.splitlines()[0] == "-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."
    assert shown.endswith(text)  # each rule with its comments, below
    assert rules_first("% known rules\n") == "% known rules\n"  # nothing to put first


def test_failing_block_is_highlighted_at_that_moment_then_cleared(recording: Recording) -> None:
    rows = recording.rows_of("world/highlight")
    shown = next(r for r in rows if "Boxes3D:half_sizes" in dict(r.components))
    failure = recording.rows_of("failures")[0]
    assert shown.times == failure.times
    # at b3's last pose (the forced end frame of the first put), a box around b3
    (centre,) = dict(shown.components)["Transform3D:translation"]
    assert centre == pytest.approx((0.1, 0.0, 0.125))
    hx, hy, hz = block_geometry(BLOCKS[2]).half_extents
    (half,) = dict(shown.components)["Boxes3D:half_sizes"]
    assert half[0] > hx and half[1] > hy and half[2] > hz
    cleared = [r for r in rows if "Clear:is_recursive" in dict(r.components)]
    assert len(cleared) == 1 and dict(cleared[0].times)["sim_time"] > dict(shown.times)["sim_time"]


def test_rules_plans_and_legal_actions_are_text(recording: Recording) -> None:
    assert has_rule(recording, TRIANGLE_RULE)
    assert recording.texts("kb/rules")[0] == "% known rules\n"  # a revision before learning
    plans = recording.texts("kb/plan")
    assert plans[0] == "first plan: plan of 2 within horizon 2: put(b3,b2); put(b1,b3)"
    assert plans[1] == "replan: plan of 2 within horizon 2: put(b3,b1); put(b2,b3)"
    assert plans[2] == "goal unreachable: no plan within horizon 4"
    levels = recording.values("kb/plan", "TextLog:level")
    assert [lv[0] for lv in levels] == ["INFO", "INFO", "WARN"]
    legal = recording.texts("kb/legal_actions")
    assert legal[0] == "in every block on the table: 2 legal: put(b3,b2); put(b1,b3)"
    assert legal[1].startswith("in on(b3,b2), the rest on the table: ")  # the stacks only: the actions fit


def test_utility_table_is_bars_and_markdown(recording: Recording) -> None:
    (bars,) = recording.values("learning/utility_table", "BarChart:values")
    tensor = dict(bars[0])  # TensorData: the values in rows' order
    assert tensor["buffer"] == (1.0, 0.25, -0.5) and tensor["shape"] == (3,)
    (table,) = recording.texts("learning/utility_table")
    assert table.startswith("| # | relative utility | candidate |")  # the value first: the panel cuts the text
    assert "| 0 | 1 | block_shape(Y,triangle) |" in table
    assert "| 2 | -0.5 | a\\|b |" in table


def test_scalars_and_feedback_are_time_series(recording: Recording) -> None:
    assert recording.values("learning/curves/reward", "Scalars:scalars") == [(-1.0,)]
    assert recording.values("feedback/signal", "Scalars:scalars") == [(-1.0,), (1.0,)]
    assert recording.texts("feedback/events") == ["-1 on put(b3,b2)", "+1 on put(b3,b1)"]


def test_pose_frames_are_subsampled_by_sim_time(tmp_path: Path) -> None:
    path = tmp_path / "sub.rrd"
    with Telemetry("save", path, recording_id="sub") as tel:  # 30 Hz
        for k in range(500):
            tel.set_time(step=0, sim_time=k * 0.002)
            tel.log_poses({"b1": [0.0, 0.0, k * 0.001]})
        tel.log_poses({"b1": [0.0, 0.0, 1.0]}, force=True)
        tel.set_time(step=1)
        tel.log_poses({"b1": [0.0, 0.0, 2.0]})  # a new step is always kept
    kept = read_recording(path).values("world/blocks/b1", "Transform3D:translation")
    assert len(kept) == len(range(0, 500, 17)) + 2  # 17 frames of 2 ms = first one >= 1/30 s
    with Telemetry("save", tmp_path / "all.rrd", recording_id="all", pose_rate_hz=0) as tel:
        for k in range(50):
            tel.set_time(step=0, sim_time=k * 0.002)
            tel.log_poses({"b1": [0.0, 0.0, 0.0]})
    assert len(read_recording(tmp_path / "all.rrd").rows_of("world/blocks/b1")) == 50


def test_buffered_poses_keep_every_frame_and_its_time(tmp_path: Path) -> None:
    path = tmp_path / "buf.rrd"
    with Telemetry("save", path, recording_id="buf", pose_rate_hz=0) as tel:
        tel.set_time(sim_time=0.0)
        tel.log_poses({"b1": [0.0, 0.0, -1.0]})  # before any step is set: another set of timelines
        for k in range(600):  # more than POSE_BATCH frames
            tel.set_time(step=k // 100, sim_time=k * 0.002)
            tel.log_poses({"b1": [0.0, 0.0, float(k)], "gripper": [0.0, 0.0, 0.5]})
            if k == 250:
                tel.log_scalar("learning/curves/mid", 1.0)  # a log in between sends the buffer first
    rec = read_recording(path)
    rows = rec.rows_of("world/blocks/b1")
    heights = [r.component("Transform3D:translation")[0][2] for r in rows]
    assert heights == [-1.0] + [float(k) for k in range(600)]
    assert dict(rows[0].times) == {"sim_time": 0}
    assert [dict(r.times) for r in rows[1:]] == [
        {"step": k // 100, "sim_time": round(1e9 * k * 0.002)} for k in range(600)
    ]
    assert len(rec.rows_of("world/gripper")) == 601  # 600 poses + the static box
    (mid,) = rec.rows_of("learning/curves/mid")
    assert dict(mid.times) == {"step": 2, "sim_time": round(1e9 * 250 * 0.002)}


def test_off_writes_nothing(tmp_path: Path) -> None:
    out = tmp_path / "out" / "run.rrd"
    with Telemetry("off", out) as tel:
        assert not tel.enabled
        scripted_run(tel)
        tel.log_image("world/camera", np.zeros((2, 2, 3), dtype=np.uint8))
    assert list(tmp_path.iterdir()) == []


def test_same_id_and_calls_give_identical_content(tmp_path: Path) -> None:
    first = _record(tmp_path / "a.rrd", recording_id_for("seed-triangle", 3))
    second = _record(tmp_path / "b.rrd", recording_id_for("seed-triangle", 3))
    assert first.recording_id == second.recording_id
    assert first.content() == second.content()
    assert recording_id_for("seed-triangle", 3) != recording_id_for("seed-triangle", 4)


def test_parallel_recordings_never_mix(tmp_path: Path) -> None:
    a = Telemetry("save", tmp_path / "a.rrd", recording_id="a")
    b = Telemetry("save", tmp_path / "b.rrd", recording_id="b")
    for i in range(20):
        a.set_time(step=i)
        b.set_time(step=100 + i)
        a.log_scalar("learning/curves/a", i)
        b.log_scalar("learning/curves/b", -i)
    a.close()
    b.close()
    rec_a, rec_b = read_recording(tmp_path / "a.rrd"), read_recording(tmp_path / "b.rrd")
    assert rec_a.entities() == {"learning/curves/a"} and rec_b.entities() == {"learning/curves/b"}
    assert [dict(r.times)["step"] for r in rec_b.rows] == list(range(100, 120))


def test_a_demo_sized_recording_stays_small(tmp_path: Path) -> None:
    # 3 blocks, 4 puts x 100 frames at 100 Hz (kept at 30 Hz), 4 camera images
    path = tmp_path / "demo.rrd"
    with Telemetry("save", path, recording_id="size") as tel:
        scripted_run(tel, frames_per_put=200, dt=0.01)
        rng = np.random.default_rng(0)
        for _ in range(4):
            tel.log_image("world/camera", rng.integers(0, 255, (480, 640, 3), dtype=np.uint8))
    size = path.stat().st_size
    print(f"demo-sized recording: {size / 1e6:.2f} MB")
    assert size < 5e6


def test_close_twice_and_bad_arguments(tmp_path: Path) -> None:
    tel = Telemetry("save", tmp_path / "x.rrd", recording_id="x")
    with pytest.raises(ValueError, match="pose is"):
        tel.log_poses({"b1": [0.0, 1.0]})
    with pytest.raises(ValueError, match="H x W x 3"):
        tel.log_image("world/camera", np.zeros((4, 4)))
    tel.log_scalar("learning/curves/early", 1.0)
    tel.close()
    tel.close()
    tel.log_scalar("learning/curves/late", 1.0)  # after close: ignored
    assert read_recording(tmp_path / "x.rrd").entities() == {"learning/curves/early"}
    with pytest.raises(ValueError, match="one of off, save, spawn, connect"):
        Telemetry("file", tmp_path / "y.rrd")
    with pytest.raises(ValueError, match="needs a path"):
        Telemetry("save", None)


def test_further_shapes_and_float_images(tmp_path: Path) -> None:
    path = tmp_path / "shapes.rrd"
    with Telemetry("save", path, recording_id="shapes") as tel:
        tel.log_scene([block_geometry(Block("c1", "green", "cylinder")),
                       block_geometry(Block("s1", "white", "ball", "large"))], (0.3, 0.3, 0.02), 0.7)
        tel.log_image("world/camera", np.full((8, 8, 4), 0.5))  # float RGBA -> uint8 RGB JPEG
    rec = read_recording(path)
    assert rec.archetypes("world/blocks/c1") == {"Cylinders3D"}
    assert rec.values("world/blocks/c1", "Cylinders3D:lengths") == [(pytest.approx(0.05),)]
    assert rec.archetypes("world/blocks/s1") == {"Ellipsoids3D"}
    assert rec.values("world/camera", "EncodedImage:media_type") == [("image/jpeg",)]


def test_connect_streams_to_the_given_address() -> None:
    import rerun as rr  # only to stand up a local gRPC server in place of a viewer

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    server = rr.RecordingStream("viewer-stand-in", recording_id="server")
    url = server.serve_grpc(grpc_port=port)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # an unreachable address would warn on close
            with Telemetry("connect", address=url, recording_id="c") as tel:
                assert tel.enabled
                tel.set_time(step=1)
                tel.log_scalar("learning/curves/reward", 1.0)
    finally:
        server.disconnect()


def test_a_viewer_that_cannot_be_spawned_is_a_clear_value_error(monkeypatch) -> None:
    import socket

    from tabletop import telemetry

    monkeypatch.setattr(telemetry, "VIEWER_EXECUTABLE", "no-such-viewer")  # neither on PATH nor beside python
    with socket.socket() as probe:  # a port nobody listens on (a developer's viewer may hold rerun's 9876)
        probe.bind(("127.0.0.1", 0))
        monkeypatch.setattr(telemetry, "VIEWER_PORT", probe.getsockname()[1])
    with pytest.raises(ValueError, match="Rerun Viewer.*--rerun save"):
        Telemetry("spawn", recording_id="s")


def test_highlight_uses_the_pose_as_logged_not_a_later_mutation(tmp_path: Path) -> None:
    path = tmp_path / "mut.rrd"
    xpos = np.array([0.3, 0.0, 0.05, 1.0, 0.0, 0.0, 0.0])  # like a view into MuJoCo's data
    with Telemetry("save", path, recording_id="mut") as tel:
        tel.set_time(step=0, sim_time=1.0)
        tel.log_poses({"b3": xpos})
        xpos[:3] = 9.0
        tel.log_failure("put(b3,b2)", ["on(b3,b2)"], ["on(b3,table)"], "b3")
    (centre,) = read_recording(path).values("world/highlight", "Transform3D:translation")[0]
    assert centre == pytest.approx((0.3, 0.0, 0.05))


def test_spawn_is_refused_only_when_no_viewer_could_take_the_stream(monkeypatch, tmp_path: Path) -> None:
    import socket

    from tabletop import telemetry

    viewer = tmp_path / "rerun"  # a stand-in on PATH
    viewer.write_text("#!/bin/sh\n")
    viewer.chmod(0o755)
    monkeypatch.setenv("PATH", str(tmp_path))
    assert telemetry._viewer_executable() == str(viewer)
    monkeypatch.setenv("PATH", "/nonexistent")  # the one beside this Python (rerun-sdk's) is found then
    assert telemetry._viewer_executable() == str(Path(sys.executable).parent / "rerun")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen()
        monkeypatch.setattr(telemetry, "VIEWER_PORT", listener.getsockname()[1])
        assert telemetry._why_no_viewer_can_spawn(None) is None  # spawn streams to the viewer already there
    assert "PATH" in telemetry._why_no_viewer_can_spawn(None)  # the port is closed now
    if sys.platform.startswith("linux"):
        assert "DISPLAY" in telemetry._why_no_viewer_can_spawn(str(viewer))  # it would start and die at once
    monkeypatch.setenv("DISPLAY", ":0")
    assert telemetry._why_no_viewer_can_spawn(str(viewer)) is None
