"""Issue 17, output folders, writes and signals: one test per reproducer (items 9-12 of the issue).

Every refusal and every failed write ends in exactly one ``error:`` line, no traceback, a documented
exit code (docs/commands.md), and no file left behind; SIGTERM cleans up as Ctrl-C does (exit 143);
what a ``kill -9`` leaves is removed by the next command into the folder (docs/limits.md).
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tabletop.scenario import resolve_scene_path

TABLETOP = [sys.executable, "-m", "tabletop"]  # tabletop.__main__:main, the installed entry point
TIMEOUT_S = 120
FAST = "\n[learning]\nepisodes = 20\nvariations = 1\nmax_rounds = 2\n"
LONG = "\n[learning]\nepisodes = 100000\nvariations = 1\nmax_rounds = 2\n"  # ended by the test long before
TINY_SUITE = """
name = "tiny-signals"
description = "Two short runs of the seed scene."
scenarios = ["seed-triangle"]
seeds = 2

[defaults]
probe_trials = 1
learning = { episodes = 10, variations = 1, max_rounds = 1 }
"""
# a full disk, in the command's own process: the first fsync of an output file fails as ENOSPC does
FULL_DISK = ("import errno, os, sys\n"
             "def full(fd):\n"
             "    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))\n"
             "os.fsync = full\n"
             "sys.argv = ['tabletop', *sys.argv[1:]]\n"
             "from tabletop.__main__ import main\n"
             "main()\n")


def tabletop(*args: str, cwd: Path | None = None, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([*TABLETOP, *args], capture_output=True, text=True, timeout=TIMEOUT_S, check=False,
                          cwd=cwd, **kwargs)


def one_error_line(proc: subprocess.CompletedProcess, code: int) -> str:
    """The one ``error:`` line of a refusal or a failed write (asserting exit code and no traceback)."""
    assert proc.returncode == code, (proc.returncode, proc.stderr[-3000:])
    assert "Traceback" not in proc.stderr, proc.stderr
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and proc.stderr.strip() == errors[0], proc.stderr
    return errors[0]


def leftovers(folder: Path) -> list[str]:
    """The temporary files a writer may leave: the recording's and kb.files' ``.partial`` ones."""
    return sorted(p.name for p in folder.rglob("*") if ".partial" in p.name or p.name.startswith(".tabletop-out-"))


def scenario(tmp_path: Path, learning: str, name: str = "small.toml") -> Path:
    path = tmp_path / name
    path.write_text(resolve_scene_path("seed-triangle").read_text(encoding="utf-8") + learning, encoding="utf-8")
    return path


def wait_for(path: Path, process: subprocess.Popen, within_s: float = 90.0) -> None:
    deadline = time.monotonic() + within_s
    while not path.exists():
        assert process.poll() is None, f"ended before {path.name} appeared: {process.communicate()[1][-3000:]}"
        assert time.monotonic() < deadline, f"{path} did not appear in time"
        time.sleep(0.02)


# --- item 9: an over-long --out name ----------------------------------------------------------------


def test_an_out_name_longer_than_the_file_system_takes_is_refused_before_anything_is_written(tmp_path):
    long_name = "a" * 300
    for command in (["run", "seed-triangle"], ["probe", "seed-triangle"], ["bench"],
                    ["execute", "seed-triangle", "--actions", "put(b3,b2)"]):
        line = one_error_line(tabletop(*command, "--out", str(tmp_path / long_name / "sub")), 2)
        assert line.startswith("error: --out: ") and "a name in it is 300 bytes long" in line, line
        assert "names on this file system are at most" in line
    deep = tmp_path.joinpath(*["d" * 200] * 25)  # every name fits, the whole path does not
    line = one_error_line(tabletop("run", "seed-triangle", "--out", str(deep)), 2)
    assert "bytes long as an absolute path" in line
    assert list(tmp_path.iterdir()) == []


# --- item 10: write errors --------------------------------------------------------------------------


@pytest.mark.physics
@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_execute_with_stdout_on_dev_full_ends_in_one_line_and_its_trace_is_whole(tmp_path):
    out = tmp_path / "exec"
    with open("/dev/full", "w") as full:
        proc = subprocess.run([*TABLETOP, "execute", "seed-triangle", "--actions", "put(b3,b2)", "--out", str(out)],
                              stdout=full, stderr=subprocess.PIPE, text=True, timeout=TIMEOUT_S, check=False)
    assert one_error_line(proc, 1) == "error: [Errno 28] No space left on device"  # as `tabletop plan` says it
    assert json.loads((out / "trace.json").read_text())["steps"][0]["action"] == "put(b3,b2)"
    assert [p.name for p in out.iterdir()] == ["trace.json"]


@pytest.mark.physics
def test_probe_out_on_a_full_disk_ends_in_one_line_and_leaves_nothing(tmp_path):
    out = tmp_path / "probe"
    proc = subprocess.run([sys.executable, "-c", FULL_DISK, "probe", "seed-triangle", "--trials", "1",
                           "--out", str(out)], capture_output=True, text=True, timeout=TIMEOUT_S, check=False)
    assert one_error_line(proc, 1) == f"error: {out / 'truth.json'}: {os.strerror(errno.ENOSPC)}"
    assert not out.exists()  # made by the command, removed again: nothing half-written, no temporary file


@pytest.mark.physics
def test_a_run_on_a_full_disk_leaves_the_folder_as_it_was(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text('{"old": true}\n')  # an earlier run's output, and someone's notes
    (out / "notes.txt").write_text("mine\n")
    proc = subprocess.run([sys.executable, "-c", FULL_DISK, "run", str(scenario(tmp_path, FAST)), "--out", str(out),
                           "--rerun", "save"], capture_output=True, text=True, timeout=TIMEOUT_S, check=False)
    assert one_error_line(proc, 1) == f"error: {out / 'learned.lp'}: {os.strerror(errno.ENOSPC)}"
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "summary.json"]  # no run.rrd, no .partial
    assert json.loads((out / "summary.json").read_text()) == {"old": True}


@pytest.mark.parametrize("in_the_way", ["summary.json", "learned.lp", "run.rrd"])
def test_a_folder_where_a_run_writes_a_file_is_refused_before_the_run(tmp_path, in_the_way):
    out = tmp_path / "run"
    (out / in_the_way).mkdir(parents=True)
    # LONG would learn for hours: the refusal comes before the run
    proc = subprocess.run([*TABLETOP, "run", str(scenario(tmp_path, LONG)), "--out", str(out), "--rerun", "save"],
                          capture_output=True, text=True, timeout=TIMEOUT_S, check=False)
    assert one_error_line(proc, 2) == f"error: --out: {out / in_the_way}: is in the way: not a file (a folder?), " \
                                      "and the command writes a file there"
    assert [p.name for p in out.iterdir()] == [in_the_way]  # nothing half-written beside it


# --- item 11: signals -------------------------------------------------------------------------------


@pytest.mark.physics
def test_sigterm_of_a_run_cleans_up_as_ctrl_c_and_a_kill_9_leftover_goes_with_the_next_run(tmp_path):
    long_run = scenario(tmp_path, LONG, "long.toml")
    out = tmp_path / "run"
    partial = out / ".run.rrd.partial"
    process = subprocess.Popen([*TABLETOP, "run", str(long_run), "--out", str(out), "--rerun", "save"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(partial, process)
        time.sleep(0.3)  # well into the run: the recording is being written
        process.send_signal(signal.SIGTERM)
        _, stderr = process.communicate(timeout=60)
    finally:
        process.kill()
    assert process.returncode == 143, stderr
    assert stderr.strip() == "aborted (SIGTERM)" and "Traceback" not in stderr
    assert not out.exists()  # the run made the folder; it leaves nothing, not even the folder

    out.mkdir()  # kill -9 cannot be handled: it leaves the recording's temporary file ...
    process = subprocess.Popen([*TABLETOP, "run", str(long_run), "--out", str(out), "--rerun", "save"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_for(partial, process)
        time.sleep(0.3)
        process.kill()
        process.wait(timeout=30)
    finally:
        process.kill()
    assert partial.stat().st_size > 0
    (out / ".summary.k9x1y2z3.partial.json").write_text("{")  # ... and kb.files' temporary names, mid-write
    (out / "notes.partial").write_text("not ours\n")
    proc = tabletop("run", str(scenario(tmp_path, FAST)), "--out", str(out), "--rerun", "off")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert sorted(p.name for p in out.iterdir()) == ["learned.lp", "learning_curve.png", "notes.partial",
                                                    "summary.json"]


@pytest.mark.physics
@pytest.mark.slow
def test_sigterm_of_a_bench_leaves_its_results_whole_and_no_lock(tmp_path):
    suite = tmp_path / "tiny.toml"
    suite.write_text(TINY_SUITE, encoding="utf-8")
    out = tmp_path / "sweep"
    out.mkdir()
    (out / ".bench.lock").write_text("999999\n")  # what a kill -9 leaves: an unlocked file, harmless
    process = subprocess.Popen([*TABLETOP, "bench", "--suite", str(suite), "--out", str(out), "--rerun", "off"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    results = out / "results.jsonl"
    try:
        deadline = time.monotonic() + 90
        while not (results.exists() and results.read_bytes().count(b"\n") >= 1):
            assert process.poll() is None, process.communicate()[1][-3000:]
            assert time.monotonic() < deadline, "no result line in time"
            time.sleep(0.05)
        process.send_signal(signal.SIGTERM)  # `kill PID`: the driver only; it ends its workers itself
        _, stderr = process.communicate(timeout=60)
    finally:
        process.kill()
    assert process.returncode == 143, stderr[-3000:]
    assert "interrupted:" in stderr and "--resume" in stderr and "Traceback" not in stderr
    records = [json.loads(line) for line in results.read_text(encoding="utf-8").splitlines()]
    assert 1 <= len(records) <= 2 and all(r["status"] == "ok" for r in records)
    assert json.loads((out / "bench.json").read_text(encoding="utf-8"))["suite"] == "tiny-signals"
    assert not (out / ".bench.lock").exists() and leftovers(out) == []
    deadline = time.monotonic() + 15
    while True:  # the workers went with the driver
        try:
            os.killpg(process.pid, 0)
        except ProcessLookupError:
            break
        assert time.monotonic() < deadline, "a worker outlived the driver"
        time.sleep(0.1)


# --- item 12: --out "" and /proc --------------------------------------------------------------------


def test_an_empty_out_is_refused_and_nothing_is_written_in_the_current_folder(tmp_path):
    for command in (["run", "seed-triangle"], ["demo"], ["probe", "seed-triangle"], ["bench"],
                    ["execute", "seed-triangle", "--actions", "put(b3,b2)"]):
        line = one_error_line(tabletop(*command, "--out", "", cwd=tmp_path), 2)
        assert line == "error: --out: '': is empty: name a folder (--out . for the current one)", line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(not Path("/proc/self/mounts").exists(), reason="needs Linux's /proc")
def test_an_out_under_proc_is_refused_saying_what_proc_is(tmp_path):
    for where, problem in (("/proc/tabletop-out", "cannot be created"), ("/proc/self", "is not writable")):
        line = one_error_line(tabletop("probe", "seed-triangle", "--out", where), 2)
        assert line.startswith(f"error: --out: {where}: {problem}: {where if problem == 'is not writable' else '/proc'}: "
                               f"the kernel's virtual proc file system"), line
        assert "No such file" not in line


# --- one writer per folder --------------------------------------------------------------------------


def test_a_second_writer_into_a_busy_folder_is_refused(tmp_path):
    out = tmp_path / "busy"
    out.mkdir()
    held = os.open(out, os.O_RDONLY)
    try:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)  # as a running `tabletop run` holds it
        line = one_error_line(tabletop("execute", "seed-triangle", "--actions", "put(b3,b2)", "--out", str(out)), 2)
    finally:
        os.close(held)
    assert line == f"error: --out: {out}: another tabletop command is writing to this folder"
    assert list(out.iterdir()) == []


def test_files_that_belong_together_are_written_all_or_none(tmp_path):
    from kb.files import atomic_paths, write_synced

    (tmp_path / "a.txt").write_text("old a")
    with pytest.raises(OSError) as failed, atomic_paths(tmp_path / "a.txt", tmp_path / "b.txt") as (a, b):
        write_synced(a, "new a")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert failed.value.filename is None  # not from a write of theirs (write_synced names its file)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"] and (tmp_path / "a.txt").read_text() == "old a"
    with pytest.raises(OSError) as failed, atomic_paths(tmp_path / "a.txt") as (a,):
        (tmp_path / "gone").mkdir()
        os.replace(a, tmp_path / "gone" / "x")  # the temporary file vanished under the writer
        (tmp_path / "gone" / "x").unlink()
        (tmp_path / "gone").rmdir()
    assert failed.value.filename == str(tmp_path / "a.txt")  # named by its target, not its temporary name
    with atomic_paths(tmp_path / "a.txt", tmp_path / "b.txt") as (a, b):
        write_synced(a, "new a")
        write_synced(b, "new b")
    assert (tmp_path / "a.txt").read_text() == "new a" and (tmp_path / "b.txt").read_text() == "new b"
    assert leftovers(tmp_path) == []


def test_an_interrupt_during_the_renames_leaves_every_file_new_or_every_file_old(tmp_path, monkeypatch):
    """Ctrl-C lands between two renames of files that belong together: it waits until all are done."""
    from kb import files

    for name in ("a.txt", "b.txt"):
        (tmp_path / name).write_text("old")
    renames = []
    real_replace = os.replace

    def replace_then_ctrl_c(src, dst):
        real_replace(src, dst)
        renames.append(dst)
        if len(renames) == 1:
            signal.raise_signal(signal.SIGINT)  # Python's handler would raise KeyboardInterrupt right here

    monkeypatch.setattr(files.os, "replace", replace_then_ctrl_c)
    committed, told = [], []
    with pytest.raises(KeyboardInterrupt), files.atomic_paths(
            tmp_path / "a.txt", tmp_path / "b.txt", first=lambda: committed.append(True),
            then=lambda: told.append(len(renames))) as (a, b):
        files.write_synced(a, "new")
        files.write_synced(b, "new")
    assert committed and len(renames) == 2  # the interrupt came after both renames, not between them
    assert told == [2]  # ``then`` ran after both, before the interrupt arrived
    assert (tmp_path / "a.txt").read_text() == (tmp_path / "b.txt").read_text() == "new"
    assert leftovers(tmp_path) == []
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the handler is back


def test_an_interrupt_after_the_outputs_are_written_says_so():
    """Still 130 (a shell loop over seeds stops), but the message does not suggest nothing was written."""
    code = "from tabletop.cli import exits; exits.written('runs/x'); exits.interrupted()"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 130 and done.stderr.strip() == "aborted after writing runs/x"


# a Ctrl-C in the command's own process just after the first of a run's final renames (learned.lp)
INTERRUPT_IN_RENAMES = ("import os, signal, sys\n"
                        "real_replace = os.replace\n"
                        "def replace(src, dst):\n"
                        "    real_replace(src, dst)\n"
                        "    if str(dst).endswith('learned.lp'):\n"
                        "        signal.raise_signal(signal.SIGINT)\n"
                        "os.replace = replace\n"
                        "sys.argv = ['tabletop', *sys.argv[1:]]\n"
                        "from tabletop.__main__ import main\n"
                        "main()\n")


def test_a_ctrl_c_during_a_runs_final_renames_says_that_its_outputs_are_written(tmp_path):
    """The interrupt waits for the renames, and then says what they left: every output, written."""
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-c", INTERRUPT_IN_RENAMES, "run", str(scenario(tmp_path, FAST)),
                           "--out", str(out), "--rerun", "off"],
                          capture_output=True, text=True, timeout=TIMEOUT_S, check=False)
    assert proc.returncode == 130, proc.stderr[-3000:]
    assert proc.stderr.strip() == f"aborted after writing {out}", proc.stderr[-3000:]
    assert sorted(p.name for p in out.iterdir()) == ["learned.lp", "learning_curve.png", "summary.json"]
    assert json.loads((out / "summary.json").read_text())["scenario"] == "seed-triangle"


def test_a_holding_handler_left_behind_hands_signals_on(monkeypatch):
    """A signal that ends the putting back of the handlers early leaves a holding handler in place: it
    passes every later signal to the handler it stood in for, so none is lost."""
    from kb import files

    seen = []

    def mine(signum, _frame):
        seen.append(signum)

    real_signal = signal.signal
    before = real_signal(signal.SIGTERM, mine)
    restoring = []

    def interrupted_restore(signum, handler):
        if restoring and signum == signal.SIGINT:  # SIGINT's handler is put back first: a Ctrl-C lands
            real_signal(signum, handler)
            raise KeyboardInterrupt
        return real_signal(signum, handler)

    try:
        monkeypatch.setattr(signal, "signal", interrupted_restore)
        with pytest.raises(KeyboardInterrupt), files.signals_deferred():
            restoring.append(True)
        monkeypatch.setattr(signal, "signal", real_signal)
        assert signal.getsignal(signal.SIGTERM) is not mine  # the holding handler was left behind ...
        signal.raise_signal(signal.SIGTERM)
        assert seen == [signal.SIGTERM] and signal.getsignal(signal.SIGTERM) is mine  # ... and handed it on
    finally:
        real_signal(signal.SIGTERM, before)
        real_signal(signal.SIGINT, signal.default_int_handler)
