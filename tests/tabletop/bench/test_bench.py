"""``tabletop bench`` end to end, through the CLI: real runs in spawned workers, real crashes and kills.

One uninterrupted sweep of a tiny suite (1 scene x 2 conditions x 2 seeds, short learning) with
2 jobs is the baseline; it is computed once per test session, shared by the xdist workers through
a lock file. The crash, kill -9 + resume and Ray sweeps must reproduce its records exactly (the
runs are seeded; only wall times differ).
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pyarrow.parquet as pq
import pytest

from tabletop.bench.executors import (
    CRASH_ENV,
    HANG_ENV,
    HANG_FILE,
    HANG_NATIVE_ENV,
    HUNG,
    WORKER_DIED,
    WORKER_DIED_AT_START,
)
from tabletop.bench.results import parquet_schema
from tabletop.bench.suite import load_suite

pytestmark = [pytest.mark.physics, pytest.mark.slow]

TINY_SUITE = """
name = "tiny"
description = "Test-sized: the seed scene, two conditions, two seeds, very short learning."
scenarios = ["seed-triangle"]
seeds = 2

[defaults]
probe_trials = 1
learning = { episodes = 30, variations = 1, max_rounds = 2 }

[grid]
combiner = ["env-only", "policy-shaping"]
"""
CLI = [sys.executable, "-m", "tabletop.cli", "bench"]
TIMING = {"wall_time_s", "probe_time_s"}
SWEEP_TIMEOUT_S = 600


def bench(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=SWEEP_TIMEOUT_S, check=False,
                          env={**os.environ, **(env or {})})


def lines(out: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in (out / "results.jsonl").read_text(encoding="utf-8").splitlines()]


def comparable(records: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    return {r["run_id"]: {k: v for k, v in r.items() if k not in TIMING} for r in records}


class Baseline:
    def __init__(self, root: Path) -> None:
        self.suite = root / "tiny.toml"
        self.out = root / "sweep"
        self.result: subprocess.CompletedProcess[str] | None = None

    @property
    def ids(self) -> set[str]:
        return {s.run_id for s in load_suite(str(self.suite)).runs()}


@pytest.fixture(scope="session")
def baseline(tmp_path_factory: pytest.TempPathFactory) -> Baseline:
    """The uninterrupted local sweep with 2 jobs, run once for all xdist workers."""
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent
    root = root / "bench-baseline"
    root.mkdir(exist_ok=True)
    base = Baseline(root)
    with open(root / "lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        done = root / "done.json"
        if not done.exists():
            base.suite.write_text(TINY_SUITE, encoding="utf-8")
            result = bench("--suite", str(base.suite), "--jobs", "2", "--out", str(base.out), "--rerun", "save")
            done.write_text(json.dumps({"returncode": result.returncode, "stdout": result.stdout,
                                        "stderr": result.stderr}), encoding="utf-8")
        saved = json.loads(done.read_text(encoding="utf-8"))
    base.result = subprocess.CompletedProcess(CLI, saved["returncode"], saved["stdout"], saved["stderr"])
    assert base.result.returncode == 0, base.result.stderr[-3000:]
    return base


def test_tiny_suite_end_to_end_with_two_jobs(baseline: Baseline):
    out = baseline.out
    records = lines(out)
    assert {r["run_id"] for r in records} == baseline.ids and len(records) == 4
    assert all(r["status"] == "ok" and r["error"] is None for r in records), records
    for record in records:
        assert record["suite"] == "tiny" and record["scenario"] == "seed-triangle"
        assert record["condition"]["combiner"] == record["combiner"]
        assert record["condition"]["learning"] == {"episodes": 30, "variations": 1, "max_rounds": 2}
        assert 0.0 <= record["rule_f1"] <= 1.0 and record["physics_trials"] > 0 and record["episodes"] >= 30
        assert record["first_plan"] == ["put(b3,b2)", "put(b1,b3)"] and record["first_plan_succeeded"] is False
        run_dir = out / record["run_dir"]
        for name in ("summary.json", "learned.lp", "run.rrd", "learning_curve.png"):
            assert (run_dir / name).stat().st_size > 0, run_dir / name
        assert json.loads((run_dir / "summary.json").read_text())["rule_f1"] == record["rule_f1"]
    feedback = [r for r in records if r["combiner"] == "policy-shaping"]
    assert all(r["feedback_signals"] > 0 for r in feedback)

    table = pq.read_table(out / "results.parquet")
    assert table.num_rows == 4 and set(table.column("status").to_pylist()) == {"ok"}
    # the fixed schema, and it names every key of a real run: a new summary field cannot be left out
    assert table.schema == parquet_schema()
    assert all(set(r) | {"condition_name"} == set(table.schema.names) for r in records)
    summary = (out / "summary.md").read_text(encoding="utf-8")
    assert "4 of 4 planned runs recorded: 4 ok, 0 failed" in summary
    assert "| seed-triangle | env-only | 2/2 |" in summary and "| seed-triangle | policy-shaping | 2/2 |" in summary
    plots = {p.name for p in (out / "plots").glob("*.png")}
    assert {"learning_curve_seed-triangle.png", "rule_f1.png", "physics_trials.png"} <= plots
    report = baseline.result.stdout
    for where in ("summary.md", "results.parquet", "plots", "runs"):
        assert str(out / where) in report
    assert json.loads((out / "bench.json").read_text())["runs"] == [s.run_id for s in
                                                                    load_suite(str(baseline.suite)).runs()]


def test_a_folder_with_results_needs_resume_and_resume_of_a_finished_sweep_runs_nothing(baseline: Baseline,
                                                                                        tmp_path: Path):
    out = tmp_path / "copy"
    out.mkdir()
    (out / "results.jsonl").write_bytes((baseline.out / "results.jsonl").read_bytes())
    before = (out / "results.jsonl").read_bytes()
    refused = bench("--suite", str(baseline.suite), "--out", str(out), "--rerun", "off")
    assert refused.returncode == 2 and refused.stderr.startswith("error: --out: ")
    assert "Traceback" not in refused.stderr
    resumed = bench("--suite", str(baseline.suite), "--out", str(out), "--resume", "--rerun", "off")
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    assert "ran 0 in" in resumed.stdout and "4 were already recorded" in resumed.stdout
    assert (out / "results.jsonl").read_bytes() == before
    assert "4 ok, 0 failed" in (out / "summary.md").read_text(encoding="utf-8")
    assert "warning" not in resumed.stderr.lower()  # not even matplotlib's, over plots of finished runs
    # lines that hold no run record are read past, and said so
    with (out / "results.jsonl").open("a", encoding="utf-8") as fh:
        fh.write('garbage{\n{"run_id": 5}\n')
    garbled = bench("--suite", str(baseline.suite), "--out", str(out), "--resume", "--rerun", "off")
    assert garbled.returncode == 0 and "ran 0 in" in garbled.stdout
    assert f"warning: {out / 'results.jsonl'}: 2 line(s) hold no run record and are skipped" in garbled.stderr


@pytest.mark.parametrize(("name", "plant", "problem"), [
    ("results.jsonl", "folder", "not a file (a folder?), and the sweep writes a file there"),
    ("summary.md", "folder", "not a file (a folder?), and the sweep writes a file there"),  # found at the end, once
    ("runs", "file", "not a folder, and the sweep makes one there"),  # failed every run, once
    (".bench.lock", "link", "a symbolic link, and the sweep writes a file there"),  # truncated what it named
])
def test_what_is_in_the_way_of_the_sweep_is_refused_before_it(baseline: Baseline, tmp_path: Path, name: str,
                                                              plant: str, problem: str):
    out, precious = tmp_path / "blocked", tmp_path / "precious.txt"
    out.mkdir()
    precious.write_text("keep me\n")
    if plant == "folder":
        (out / name).mkdir()
    elif plant == "file":
        (out / name).write_text("")
    else:
        (out / name).symlink_to(precious)
    refused = bench("--suite", str(baseline.suite), "--out", str(out), "--rerun", "off")
    assert refused.returncode == 2 and refused.stderr.strip().splitlines() == [
        f"error: --out: {out / name}: is in the way: {problem}"]
    assert [p.name for p in out.iterdir()] == [name] and precious.read_text() == "keep me\n"


def test_a_bad_suite_exits_2_and_writes_nothing(tmp_path: Path):
    suite = tmp_path / "bad.toml"
    suite.write_text('name = "bad"\nscenarios = ["seed-triangle"]\n[grid]\ncombiner = ["env-only", "nope"]\n')
    result = bench("--suite", str(suite), "--out", str(tmp_path / "out"))
    assert result.returncode == 2
    assert result.stderr.strip() == (f"error: {suite}: grid[combiner=nope].combiner: unknown combiner; choose one "
                                     "of env-only, human-only, reward-shaping, q-augmentation, action-biasing, "
                                     "control-sharing, policy-shaping, adaptive")
    assert not (tmp_path / "out").exists()
    scene = tmp_path / "typo.toml"  # a scenario whose own [learning] table is wrong: found before any run
    scene.write_text((Path(__file__).parents[3] / "tabletop" / "scenarios" / "seed-triangle.toml").read_text()
                     .replace('name = "seed-triangle"', 'name = "typo"') + "\n[learning]\nalpah = 0.1\n")
    suite.write_text('name = "typo"\nscenarios = ["typo.toml"]\n')
    result = bench("--suite", str(suite), "--out", str(tmp_path / "out"))
    assert result.returncode == 2 and result.stderr.startswith(f"error: {scene}: learning: alpah: unknown")
    assert not (tmp_path / "out").exists()
    result = bench("--suite", "quick", "--out", str(tmp_path / "out"), "--run-timeout", "0")
    assert result.returncode == 2
    assert result.stderr.strip() == "error: --run-timeout: 0.0: must be a positive number of seconds, at most 2592000 (30 days)"
    assert not (tmp_path / "out").exists()


def test_a_second_sweep_into_a_busy_folder_is_refused(baseline: Baseline, tmp_path: Path):
    out = tmp_path / "busy"
    out.mkdir()
    with (out / ".bench.lock").open("w") as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)  # as a running sweep holds it
        result = bench("--suite", str(baseline.suite), "--out", str(out), "--rerun", "off")
    assert result.returncode == 2
    assert result.stderr.strip() == f"error: --out: {out}: another tabletop bench is writing to this folder"
    assert not (out / "results.jsonl").exists()


def test_a_worker_that_crashes_is_recorded_and_the_others_go_on(baseline: Baseline, tmp_path: Path):
    victim = min(baseline.ids)
    out = tmp_path / "crash"
    result = bench("--suite", str(baseline.suite), "--jobs", "2", "--out", str(out), "--rerun", "off",
                   env={CRASH_ENV: victim})
    assert result.returncode == 0, result.stderr[-3000:]
    records = {r["run_id"]: r for r in lines(out)}
    assert set(records) == baseline.ids
    assert records[victim]["status"] == "failed" and records[victim]["error"] == WORKER_DIED
    assert (out / "runs" / victim / "error.txt").read_text(encoding="utf-8") == WORKER_DIED + "\n"
    survivors = [r for rid, r in records.items() if rid != victim]
    assert all(r["status"] == "ok" for r in survivors)
    expected = comparable(lines(baseline.out))
    assert comparable(survivors) == {rid: expected[rid] for rid in comparable(survivors)}
    assert "1 failed" in result.stdout and victim in (out / "summary.md").read_text(encoding="utf-8")


def test_runs_past_the_time_limit_are_stopped_and_recorded(tmp_path: Path):
    """One run hangs in Python, one as deaf to signals as native code; both are stopped, the third finishes."""
    suite = tmp_path / "hangs.toml"
    suite.write_text(TINY_SUITE.replace("seeds = 2", "seeds = 3").replace("episodes = 30", "episodes = 10")
                     .replace('combiner = ["env-only", "policy-shaping"]', 'combiner = ["env-only"]'), encoding="utf-8")
    ids = sorted(s.run_id for s in load_suite(str(suite)).runs())
    python_hang, native_hang, fine = ids
    out = tmp_path / "sweep"
    started = time.monotonic()
    result = bench("--suite", str(suite), "--jobs", "2", "--out", str(out), "--rerun", "off", "--run-timeout", "15",
                   env={HANG_ENV: python_hang, HANG_NATIVE_ENV: native_hang})
    assert result.returncode == 0, result.stderr[-3000:]
    assert time.monotonic() - started < 15 + 10 + 60  # the limit, the grace, and the sweep's own work
    records = {r["run_id"]: r for r in lines(out)}
    assert records[fine]["status"] == "ok"
    assert records[python_hang]["status"] == "failed"
    assert records[python_hang]["error"] == "RunTimeout: the run took longer than its time limit of 15 s"
    assert "_test_hangs" in (out / "runs" / python_hang / "error.txt").read_text(encoding="utf-8")
    assert records[native_hang]["status"] == "failed" and records[native_hang]["error"] == HUNG
    assert "_test_hangs" in (out / "runs" / native_hang / HANG_FILE).read_text(encoding="utf-8")
    assert not (out / "runs" / fine / HANG_FILE).exists() and not (out / "runs" / python_hang / HANG_FILE).exists()
    assert json.loads((out / "bench.json").read_text(encoding="utf-8"))["run_timeout_s"] == 15.0
    assert "2 failed" in result.stdout


def wait_for_lines(out: Path, process: subprocess.Popen[bytes], count: int) -> int:
    deadline = time.monotonic() + SWEEP_TIMEOUT_S
    path = out / "results.jsonl"
    while time.monotonic() < deadline:
        if path.exists():
            done = path.read_bytes().count(b"\n")
            if done >= count:
                return done
        assert process.poll() is None, "the sweep ended before it could be interrupted"
        time.sleep(0.05)
    raise AssertionError("no result line in time")


def start(args: list[str], log: Path) -> subprocess.Popen[bytes]:
    """The sweep in its own process group, with Ctrl-C's default disposition: a test run in the
    background of a script inherits SIGINT ignored, and the CLI keeps an ignored signal ignored
    (``tabletop.cli.exits.handle_signals``), as a command started with ``&`` should."""
    with log.open("wb") as fh:
        return subprocess.Popen([*CLI, *args], stdout=fh, stderr=subprocess.STDOUT, start_new_session=True,
                                preexec_fn=_default_sigint)  # noqa: PLW1509 - one signal call in the child


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_resume_after_kill_9_of_the_process_group(baseline: Baseline, tmp_path: Path):
    out = tmp_path / "killed"
    args = ["--suite", str(baseline.suite), "--jobs", "2", "--out", str(out), "--rerun", "off"]
    process = start(args, tmp_path / "first.log")
    done_at_kill = wait_for_lines(out, process, 1)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=30)
    assert 1 <= done_at_kill < 4
    resumed = bench(*args, "--resume")
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    records = lines(out)
    ids = [r["run_id"] for r in records]
    assert len(ids) == len(set(ids)) == 4, "a run was lost or duplicated"
    assert set(ids) == baseline.ids
    assert comparable(records) == comparable(lines(baseline.out))
    assert "4 ok, 0 failed" in (out / "summary.md").read_text(encoding="utf-8")


def test_ctrl_c_stops_cleanly_with_a_resume_hint(baseline: Baseline, tmp_path: Path):
    out = tmp_path / "interrupted"
    log = tmp_path / "sweep.log"
    process = start(["--suite", str(baseline.suite), "--jobs", "2", "--out", str(out), "--rerun", "off"], log)
    wait_for_lines(out, process, 1)
    os.killpg(process.pid, signal.SIGINT)  # what a terminal sends the foreground group on Ctrl-C
    assert process.wait(timeout=60) == 130
    text = log.read_text(encoding="utf-8", errors="replace")
    assert "interrupted:" in text and "--resume" in text and "Traceback" not in text
    records = lines(out)  # every line complete and valid
    assert 1 <= len(records) <= 4 and len({r["run_id"] for r in records}) == len(records)
    assert group_ends(process.pid, within_s=15), "a worker outlived the driver"
    # the runs the workers held are gone with them (their recordings' .partial files too): --resume redoes them
    assert {p.name for p in (out / "runs").iterdir()} == {r["run_dir"].split("/")[-1] for r in records}


def test_a_dead_workers_run_folder_says_why_and_keeps_no_partial_file(tmp_path: Path):
    """What the killed writer left goes; ``error.txt`` says why the folder holds no results."""
    import tabletop
    from tabletop.bench.executors import RunTask
    from tabletop.recording import RRD_TEMP
    from tabletop.settings import RunOptions, resolve

    suite = tmp_path / "tiny.toml"
    suite.write_text(TINY_SUITE, encoding="utf-8")
    spec = load_suite(str(suite)).runs()[0]
    settings = resolve(tabletop.load("seed-triangle"), RunOptions(rerun="off"))
    task = RunTask(spec, settings, str(tmp_path))
    folder = tmp_path / task.run_dir
    folder.mkdir(parents=True)
    (folder / RRD_TEMP).write_bytes(b"half a recording")  # what a killed run's Rerun sink leaves
    (folder / HANG_FILE).write_text("", encoding="utf-8")  # armed by the time limit, never written
    record = task.died_record()
    assert record["status"] == "failed" and record["error"] == WORKER_DIED
    assert sorted(p.name for p in folder.iterdir()) == ["error.txt"]
    shutil.rmtree(folder)  # a worker that died as it started (a script without a __main__ guard): no folder
    record = task.died_record()
    assert record["error"] == WORKER_DIED_AT_START and "__main__" in WORKER_DIED_AT_START
    assert (folder / "error.txt").read_text(encoding="utf-8") == WORKER_DIED_AT_START + "\n"  # what the report names


def group_ends(pgid: int, within_s: float) -> bool:
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


def test_ray_executor_gives_the_local_results(baseline: Baseline, tmp_path: Path):
    pytest.importorskip("ray")
    out = tmp_path / "ray"
    result = bench("--suite", str(baseline.suite), "--executor", "ray", "--jobs", "2", "--out", str(out),
                   "--rerun", "off")
    assert result.returncode == 0, result.stderr[-3000:]
    assert comparable(lines(out)) == comparable(lines(baseline.out))


def test_an_unreachable_ray_cluster_writes_nothing(tmp_path: Path):
    pytest.importorskip("ray")
    out = tmp_path / "ray"
    result = bench("--suite", "quick", "--executor", "ray", "--address", "auto", "--out", str(out))
    assert result.returncode == 1, result.stderr[-3000:]
    assert result.stderr.strip().splitlines()[-1].startswith("error: ")
    assert not out.exists()  # not even bench.json: the cluster is reached before the sweep writes


def test_a_finished_sweep_rebuilds_its_report_without_reaching_the_cluster(baseline: Baseline, tmp_path: Path):
    pytest.importorskip("ray")
    out = tmp_path / "done"
    shutil.copytree(baseline.out, out)
    result = bench("--suite", str(baseline.suite), "--executor", "ray", "--address", "auto", "--resume",
                   "--out", str(out), "--rerun", "off")  # no cluster at auto: nothing to run, so none is asked
    assert result.returncode == 0, result.stderr[-3000:]
    assert (out / "summary.md").is_file()



def test_a_resume_with_other_code_is_told_the_table_mixes_both(baseline: Baseline, tmp_path: Path):
    from tabletop.code_version import code_version

    out = tmp_path / "resumed"
    shutil.copytree(baseline.out, out)
    manifest = json.loads((out / "bench.json").read_text(encoding="utf-8"))
    now = code_version()
    assert manifest["code"] == [now]  # the sweep recorded the code that ran it
    older = {"version": "0.0.9", "sources": "0" * 64, "commit": "0123abc"}
    manifest["code"] = [older]
    (out / "bench.json").write_text(json.dumps(manifest), encoding="utf-8")
    rebuilt = bench("--suite", str(baseline.suite), "--resume", "--out", str(out), "--rerun", "off")
    assert rebuilt.returncode == 0 and "warning:" not in rebuilt.stderr  # nothing ran: nothing mixed
    assert json.loads((out / "bench.json").read_text(encoding="utf-8"))["code"] == [older]  # nor rewritten
    records = (out / "results.jsonl").read_text(encoding="utf-8").splitlines()
    (out / "results.jsonl").write_text("\n".join(records[:-1]) + "\n", encoding="utf-8")  # one run left to do
    result = bench("--suite", str(baseline.suite), "--resume", "--out", str(out), "--rerun", "off")
    assert result.returncode == 0, result.stderr[-3000:]
    warned = [line for line in result.stderr.splitlines() if line.startswith("warning:")]
    assert warned == [(f"warning: {out / 'bench.json'}: the runs recorded so far were made by version 0.0.9, "
                       f"commit 0123abc; this is version {now['version']}, commit {now['commit']}: the table "
                       "will mix the results of both")]
    assert json.loads((out / "bench.json").read_text(encoding="utf-8"))["code"] == [older, now]


def test_the_sources_digest_follows_every_edit(tmp_path: Path):
    from tabletop.code_version import sources_digest

    for top in ("kb", "tabletop"):
        (tmp_path / top).mkdir()
    (tmp_path / "kb" / "a.py").write_text("x = 1\n", encoding="utf-8")
    first = sources_digest(tmp_path)
    (tmp_path / "kb" / "a.py").write_text("x = 2\n", encoding="utf-8")
    second = sources_digest(tmp_path)
    (tmp_path / "tabletop" / "new.lp").write_text("a.\n", encoding="utf-8")  # an untracked file counts too
    third = sources_digest(tmp_path)
    (tmp_path / "kb" / "notes.txt").write_text("not a source\n", encoding="utf-8")
    assert len({first, second, third}) == 3 and sources_digest(tmp_path) == third


def test_resume_does_not_rerun_a_recorded_failure(baseline: Baseline, tmp_path: Path):
    out = tmp_path / "copy"
    out.mkdir()
    records = [json.loads(line) for line in (baseline.out / "results.jsonl").read_text().splitlines()]
    records[0].update(status="failed", error="RuntimeError: recorded earlier")
    (out / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    before = (out / "results.jsonl").read_bytes()
    resumed = bench("--suite", str(baseline.suite), "--out", str(out), "--resume", "--rerun", "off")
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    assert "ran 0 in" in resumed.stdout
    assert (out / "results.jsonl").read_bytes() == before
