"""The local executor's spawn workers end when their driver dies, even by SIGKILL and mid-run."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import psutil

ROOT = Path(__file__).resolve().parents[3]
DEADLINE_S = 15.0

# a driver as the bench's: the local executor's own pools (one worker each), a long run in each
DRIVER = textwrap.dedent("""
    import sys, time
    from tabletop.bench.executors import _new_pool
    from tests.tabletop.bench.test_executor_orphans import report_and_sleep

    pools = [_new_pool() for _ in range(2)]
    futures = [pool.submit(report_and_sleep, sys.argv[1], i) for i, pool in enumerate(pools)]
    time.sleep(600)
""")


def report_and_sleep(folder: str, i: int) -> None:
    """A run that takes long: write this worker's pid, then sleep."""
    Path(folder, f"worker{i}.pid").write_text(str(os.getpid()), encoding="utf-8")
    time.sleep(600)


def _gone(pid: int) -> bool:
    """Dead; a zombie counts (its new parent, PID 1, may never reap it)."""
    try:
        return psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


def test_workers_and_resource_tracker_end_when_the_driver_is_killed(tmp_path):
    driver = subprocess.Popen([sys.executable, "-c", DRIVER, str(tmp_path)], cwd=ROOT)
    pids: list[int] = []
    try:
        files = [tmp_path / f"worker{i}.pid" for i in range(2)]
        start = time.monotonic()
        while not all(f.exists() and f.read_text() for f in files):  # both workers are in their run
            assert driver.poll() is None, "the driver ended early"
            assert time.monotonic() - start < 60, "the workers never started their runs"
            time.sleep(0.1)
        workers = [int(f.read_text()) for f in files]
        children = [p.pid for p in psutil.Process(driver.pid).children(recursive=True)]
        assert set(workers) <= set(children)
        pids = children  # the workers and multiprocessing's resource tracker
        assert len(pids) > len(workers), "expected a resource tracker too"

        driver.send_signal(signal.SIGKILL)
        driver.wait(timeout=10)

        deadline = time.monotonic() + DEADLINE_S
        while not all(_gone(pid) for pid in pids) and time.monotonic() < deadline:
            time.sleep(0.2)
        alive = [pid for pid in pids if not _gone(pid)]
        assert not alive, f"still alive {DEADLINE_S:g} s after the driver was killed: {alive} of {pids}"
    finally:
        if driver.poll() is None:
            driver.kill()
            driver.wait()
        for pid in pids:  # a failed test leaves no orphans behind
            try:
                psutil.Process(pid).kill()
            except psutil.NoSuchProcess:
                pass
