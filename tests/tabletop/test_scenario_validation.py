"""Malformed scenario files: exit 2 with one ``error:`` line naming the file and the field, nothing written.

Most cases call the CLI's entry point in-process (fast); one goes through the
installed ``tabletop`` executable to check the real process boundary.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from kb.errors import InputError
from tabletop import cli

TWO_BLOCKS = """name = "t"
[[block]]
name = "b1"
color = "red"
shape = "square"
[[block]]
name = "b2"
color = "blue"
shape = "triangle"
"""
GOAL = "[goal]\nstack_all = true\n"


def one_block(**fields: str) -> str:
    entry = {"name": '"b1"', "color": '"red"', "shape": '"square"', **fields}
    return 'name = "t"\n[[block]]\n' + "".join(f"{k} = {v}\n" for k, v in entry.items()) + GOAL


def many_blocks(n: int) -> str:
    blocks = "".join(f'[[block]]\nname = "b{i}"\ncolor = "red"\nshape = "square"\n' for i in range(n))
    return 'name = "big"\n' + blocks + GOAL


HUGE = ("-occurs(put(X,Y),I) :- block(X), loc(Y), step(I), " + ", ".join(f"loc({v})" for v in "ABCDEFGHJKLM")
        + ".")  # about 10^9 ground instances: refused at load, as every command's knowledge base would
CASES = {
    "bad-toml": ('name = "t"\n[[block]\nname = "b1"\n', "toml"),
    "unknown-color": (one_block(color='"pink"'), "block[0].color"),
    "unknown-shape": (one_block(shape='"hexagon"'), "block[0].shape"),
    "unknown-size": (one_block(size='"huge"'), "block[0].size"),
    "missing-color": ('name = "t"\n[[block]]\nname = "b1"\nshape = "square"\n' + GOAL, "block[0].color"),
    "duplicate-name": (TWO_BLOCKS.replace('"b2"', '"b1"') + GOAL, "block[1].name"),
    "reserved-name": (one_block(name='"table"'), "block[0].name"),
    "kb-own-name": (one_block(name='"kb_t"'), "block[0].name"),
    "bad-name": (one_block(name='"B-1"'), "block[0].name"),
    "no-blocks": ('name = "t"\n' + GOAL, "block"),
    "missing-goal": (TWO_BLOCKS, "goal"),
    "two-goal-forms": (TWO_BLOCKS + '[goal]\nstack_all = true\ntower = ["b1", "b2"]\n', "goal"),
    "unknown-initial-block": (TWO_BLOCKS + GOAL + '[initial]\nb9 = "b1"\n', "initial.b9"),
    "unknown-initial-location": (TWO_BLOCKS + GOAL + '[initial]\nb1 = "b7"\n', "initial.b1"),
    "cyclic-initial": (TWO_BLOCKS + GOAL + '[initial]\nb1 = "b2"\nb2 = "b1"\n', "initial.b"),
    "goal-tower-unknown": (TWO_BLOCKS + '[goal]\ntower = ["b1", "b5"]\n', "goal.tower"),
    "goal-on-unknown": (TWO_BLOCKS + '[goal]\non = { b5 = "b1" }\n', "goal.on.b5"),
    "goal-on-unknown-location": (TWO_BLOCKS + '[goal]\non = { b1 = "zz" }\n', "goal.on.b1"),
    "first-plan-syntax": (TWO_BLOCKS + GOAL + '[run]\nfirst_plan = ["move(b1,b2)"]\n', "run.first_plan[0]"),
    "first-plan-unknown": (TWO_BLOCKS + GOAL + '[run]\nfirst_plan = ["put(b1,b2)", "put(b9,b1)"]\n',
                           "run.first_plan[1]"),
    "first-plan-not-list": (TWO_BLOCKS + GOAL + '[run]\nfirst_plan = "put(b1,b2)"\n', "run.first_plan"),
    "first-plan-self": (TWO_BLOCKS + GOAL + '[run]\nfirst_plan = ["put(b1,b1)"]\n', "run.first_plan[0]"),
    "too-many-blocks": (many_blocks(17), "block"),
    "hidden-rule-directive": (TWO_BLOCKS + GOAL + '[rules]\nhidden = ["#script (python) end."]\n',
                              "rules.hidden[0]"),
    "hidden-rate-rule": (TWO_BLOCKS + GOAL + '[rules]\nhidden = ["p_success(put(X,Y),40,I) :- block(X), block(Y), step(I)."]\n',
                         "rules.hidden[0]"),
    "hidden-causal-law": (TWO_BLOCKS + GOAL + '[rules]\nhidden = ["-occurs(put(X,Y),I) :- block(X), block(Y), '
                          'block_color(Y,green), step(I).", "holds(on(X,table),I+1) :- occurs(put(X,Y),I), '
                          'block(Y), step(I)."]\n', "rules.hidden[1]"),
    "hidden-rule-too-large-to-ground": (TWO_BLOCKS + GOAL + f'[rules]\nhidden = ["{HUGE}"]\n', "rules.hidden[0]"),
    "known-rule-too-large-to-ground": (TWO_BLOCKS + GOAL + f'[rules]\nknown = ["-occurs(put(X,Y),I) :- block(X), '
                                       f'block_color(Y,green), step(I).", "{HUGE}"]\n', "rules.known[1]"),
    "physics-bad-jitter": (TWO_BLOCKS + GOAL + "[physics]\njitter = -1\n", "physics.jitter"),
    "physics-unknown-key": (TWO_BLOCKS + GOAL + "[physics]\ngravity = 3\n", "physics.gravity"),
}


def run_cli(argv: list[str], monkeypatch, capsys) -> tuple[int, str, str]:
    monkeypatch.setattr(sys, "argv", ["tabletop", *argv])
    with pytest.raises(SystemExit) as exit_info:
        cli.main()
    captured = capsys.readouterr()
    return int(exit_info.value.code or 0), captured.out, captured.err


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_scenario_exits_2_naming_file_and_field(case, tmp_path, monkeypatch, capsys):
    text, field = CASES[case]
    path = tmp_path / f"{case}.toml"
    path.write_text(text)
    out = tmp_path / "out"
    code, _, err = run_cli(["execute", str(path), "--actions", "put(b1,b2)", "--out", str(out)],
                           monkeypatch, capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"error: {path}: {field}"), lines[0]
    assert not out.exists()


def test_missing_scenario_file(tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"
    code, _, err = run_cli(["probe", str(tmp_path / "nope.toml"), "--out", str(out)], monkeypatch, capsys)
    assert code == 2 and err.startswith(f"error: {tmp_path / 'nope.toml'}") and len(err.splitlines()) == 1
    code, _, err = run_cli(["probe", "no-such-bundled-scenario", "--out", str(out)], monkeypatch, capsys)
    assert code == 2 and err.startswith("error: no-such-bundled-scenario")
    assert not out.exists()


def test_bad_scenario_through_the_executable(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(CASES["two-goal-forms"][0])
    out = tmp_path / "out"
    exe = Path(sys.executable).with_name("tabletop")
    proc = subprocess.run([str(exe), "probe", str(path), "--out", str(out)], capture_output=True, text=True, check=False,
                          timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"error: {path}: goal: exactly one of stack_all, tower, on is required (found 2)"]
    assert "Traceback" not in proc.stderr and not out.exists()


def test_a_scenario_may_say_no_trainer_as_the_cli_and_suites_do(tmp_path):
    from tabletop.closed_loop import RunOptions, check_run
    from tabletop.scenario import load_scene

    path = tmp_path / "quiet.toml"
    path.write_text(TWO_BLOCKS + GOAL + '[trainer]\npreset = "none"\n')
    check_run(load_scene(path), RunOptions())  # no error: "none" is no trainer
    path.write_text(TWO_BLOCKS + GOAL + '[trainer]\npreset = "nobody"\n')
    with pytest.raises(InputError):
        check_run(load_scene(path), RunOptions())
