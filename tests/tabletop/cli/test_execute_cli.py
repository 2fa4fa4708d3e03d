"""``tabletop execute`` and ``tabletop probe`` end to end through the command line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.physics

TABLETOP = [str(Path(sys.executable).with_name("tabletop"))]
DATA = Path(__file__).parents[1] / "data"


def tabletop(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*TABLETOP, *args], capture_output=True, text=True, timeout=300, check=False)


def test_execute_writes_the_trace(tmp_path):
    out = tmp_path / "exec"
    proc = tabletop("execute", "seed-triangle", "--actions", "put(b3,b2); put(b3,b1);put(b2,b3)",
                    "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    trace = json.loads((out / "trace.json").read_text())
    steps = trace["steps"]
    assert [s["action"] for s in steps] == ["put(b3,b2)", "put(b3,b1)", "put(b2,b3)"]
    assert [s["succeeded"] for s in steps] == [False, True, True]
    for step in steps:
        assert {"action", "expected", "succeeded", "state_after", "poses", "physics_steps"} <= set(step)
        assert step["state_after"] == sorted(step["state_after"])
        assert set(step["poses"]) == {"b1", "b2", "b3"}
        assert all(len(p) == 7 for p in step["poses"].values())
        assert step["physics_steps"] > 0
    assert steps[0]["expected"] == ["on(b1,table)", "on(b2,table)", "on(b3,b2)"]
    assert steps[0]["state_after"] == ["on(b1,table)", "on(b2,table)", "on(b3,table)"]
    assert trace["final_state"] == ["on(b1,table)", "on(b2,b3)", "on(b3,b1)"]
    assert [p.name for p in out.iterdir()] == ["trace.json"]


@pytest.mark.parametrize("actions, where", [
    ("put(b3,b1);put(b2,b3);put(b3,b2)", "action 3"),  # b3 carries b2 by then: known only after physics
    ("put(b1,b9)", "action 1"),
    ("put(b1;b2)", "action 1"),
    ("put(b1,b1)", "action 1"),
    ("", '"": no action given'),
    (" ; ", '" ; ": no action given'),
])
def test_execute_refuses_bad_actions_and_writes_nothing(tmp_path, actions, where):
    out = tmp_path / "exec"
    proc = tabletop("execute", "seed-triangle", "--actions", actions, "--out", str(out))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: --actions: " + where), proc.stderr
    assert not out.exists()


def test_probe_cli_writes_truth(tmp_path):
    out = tmp_path / "probe"
    proc = tabletop("probe", str(DATA / "hidden-blue.toml"), "--out", str(out), "--trials", "1")
    assert proc.returncode == 0, proc.stderr
    truth = json.loads((out / "truth.json").read_text())
    assert sum(c["forbidden"] for c in truth["cells"]) == 2
    assert "2 of 4 cells forbidden" in proc.stdout
