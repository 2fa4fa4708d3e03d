"""`make bench` runs again over its own output: the previous sweep moves to OUT.prev."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[3]

# stands in for the runner: it refuses a folder that already holds results, as `tabletop bench` does without --resume
FAKE_TABLETOP = """#!/bin/sh
out="$7"
if [ -e "$out/results.jsonl" ]; then echo "error: results.jsonl already holds runs" >&2; exit 2; fi
mkdir -p "$out" && date +%s%N > "$out/results.jsonl"
"""


@pytest.mark.skipif(shutil.which("make") is None, reason="no make")
def test_a_second_make_bench_keeps_the_previous_sweep_as_prev(tmp_path: Path):
    venv = tmp_path / "venv"
    (venv / "bin").mkdir(parents=True)
    fake = venv / "bin" / "tabletop"
    fake.write_text(FAKE_TABLETOP)
    fake.chmod(0o755)
    (venv / "bin" / "python").symlink_to(sys.executable)  # runs tabletop.bench.aside from the checkout
    (venv / ".installed").touch()  # newer than pyproject.toml: make builds no venv
    out = tmp_path / "runs" / "quick"

    def make() -> subprocess.CompletedProcess:
        return subprocess.run(["make", "-s", "-C", str(ROOT), "bench", f"VENV={venv}", f"OUT={out}"],
                              check=False, capture_output=True, text=True, env={**os.environ, "MAKEFLAGS": ""},
                              timeout=60)

    first = make()
    assert first.returncode == 0, first.stderr
    assert "moved" not in first.stdout and not (tmp_path / "runs" / "quick.prev").exists()
    before = (out / "results.jsonl").read_text()
    second = make()
    assert second.returncode == 0, second.stderr  # exit 2 before: the runner refused the folder
    assert f"make bench: moved the previous {out} to {out}.prev" in second.stdout
    prev = tmp_path / "runs" / "quick.prev"
    assert (prev / "results.jsonl").read_text() == before and (out / "results.jsonl").read_text() != before
    third = make()  # an older .prev gives way
    assert third.returncode == 0, third.stderr
    assert (prev / "results.jsonl").read_text() != before and sorted(p.name for p in prev.iterdir()) == ["results.jsonl"]


@pytest.mark.skipif(shutil.which("make") is None, reason="no make")
def test_make_bench_never_moves_a_sweep_that_is_still_writing_and_takes_a_trailing_slash(tmp_path: Path):
    import fcntl

    from tabletop.bench.aside import main

    out = tmp_path / "quick"
    out.mkdir()
    (out / "results.jsonl").write_text("{}\n")
    with open(out / ".bench.lock", "a+") as lock:  # a sweep holds it
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert main([str(out)]) == 2
        assert (out / "results.jsonl").exists() and not (tmp_path / "quick.prev").exists()
    assert main([f"{out}/"]) == 0  # "runs/quick/": mv into itself failed
    assert (tmp_path / "quick.prev" / "results.jsonl").exists() and not out.exists()
    assert not (tmp_path / "quick.prev" / ".bench.lock").exists()
