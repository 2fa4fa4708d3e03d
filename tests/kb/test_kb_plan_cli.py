"""``tabletop plan`` end to end: output, --kb files, and refused rule files (exit 2)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.kb.rulebook import TRIANGLE

TABLETOP = Path(sys.executable).parent / "tabletop"


def tabletop(*args: str | Path) -> subprocess.CompletedProcess:
    cmd = [str(TABLETOP)] if TABLETOP.exists() else [sys.executable, "-m", "tabletop.cli"]
    return subprocess.run(cmd + [str(a) for a in args], check=False, capture_output=True, text=True,
                          timeout=120)


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


THREE_TRIANGLES = """name = "three-triangles"
[[block]]
name = "t1"
color = "red"
shape = "triangle"
[[block]]
name = "t2"
color = "red"
shape = "triangle"
[[block]]
name = "t3"
color = "blue"
shape = "triangle"
[goal]
stack_all = true
[rules]
known = ["-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."]
"""


def test_plan_text_and_json_on_the_seed_scene(tmp_path):
    text = tabletop("plan", "seed-triangle")
    assert text.returncode == 0, text.stderr
    lines = text.stdout.splitlines()
    assert lines[0].startswith("plan (2 steps): ")
    assert "reachable: true" in lines and any(line.startswith("solve time: ") for line in lines)

    rules = write(tmp_path / "triangle.lp", f"% nothing rests on a triangle\n{TRIANGLE}\n")
    out = tabletop("plan", "seed-triangle", "--kb", rules, "--json")
    assert out.returncode == 0, out.stderr
    payload = json.loads(out.stdout)
    assert payload["reachable"] is True and payload["horizon"] == 2
    assert len(payload["plan"]) == 2 and all(not a.endswith(",b2)") for a in payload["plan"])
    assert payload["plan"][-1].startswith("put(b2,")  # the triangle goes on top
    assert payload["solve_time_s"] >= 0


def test_unreachable_goal_exits_zero_with_reachable_false(tmp_path):
    scenario = write(tmp_path / "three.toml", THREE_TRIANGLES)
    out = tabletop("plan", scenario, "--json")
    assert out.returncode == 0, out.stderr
    payload = json.loads(out.stdout)
    assert payload == {**payload, "plan": None, "reachable": False, "horizon": 6}
    text = tabletop("plan", scenario)
    assert "reachable: false" in text.stdout.splitlines()


@pytest.mark.parametrize("content, fragment", [
    ('#script (python)\nimport os\nos.system("touch pwned")\n#end.\n', "#script is not allowed"),
    (f"{TRIANGLE}\n-occurs(put(X,Y),I) :- block(X), step(I).\n", "line 2: unsafe variable Y"),
    ('#include "/etc/passwd".\n', "#include is not allowed"),
    # clingo reads C strings: the rule after a NUL used to vanish silently
    (f"% a\n\x00\n{TRIANGLE}\n", "line 2: a NUL character is not allowed"),
])
def test_bad_rule_files_are_refused_with_one_error_line(tmp_path, content, fragment):
    bad = write(tmp_path / "bad.lp", content)
    out = tabletop("plan", "seed-triangle", "--kb", bad)
    assert out.returncode == 2
    assert out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and str(bad) in lines[0] and fragment in lines[0]
    assert "Traceback" not in out.stderr
    assert not (tmp_path / "pwned").exists() and not Path("pwned").exists()


def test_unsafe_rule_in_a_scenario_is_refused(tmp_path):
    scenario = write(tmp_path / "unsafe.toml",
                     THREE_TRIANGLES.replace("block(X), block_shape(Y,triangle), step(I)", "block(X), step(I)"))
    out = tabletop("plan", scenario)
    assert out.returncode == 2
    assert out.stderr.strip() == (f"error: {scenario}: rules.known[0]: unsafe variable Y: every variable must "
                                  "occur in a positive body atom, e.g. block(X), loc(Y), step(I)")


@pytest.mark.parametrize("args, fragment", [
    (["--max-horizon", "-1", "seed-triangle"], "--max-horizon: -1 is not >= 0"),
    (["--max-horizon", "x", "seed-triangle"], "--max-horizon: 'x' is not an integer"),
    (["seed-triangle", "--frobnicate"], "option --frobnicate not recognized"),
    (["seed-triangle", "--kb"], "option --kb requires argument"),
    (["seed-triangle", "fig3-triangles"], "expected one SCENARIO, got seed-triangle fig3-triangles"),
    ([], "expected one SCENARIO"),
])
def test_bad_plan_options_exit_2_with_one_error_line(args, fragment):
    out = tabletop("plan", *args)
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.strip() == f"error: tabletop plan: {fragment}"


def test_plan_help_lists_its_options_and_the_app_lists_plan():
    out = tabletop("plan", "--help")
    assert out.returncode == 0
    assert all(option in out.stdout for option in ("SCENARIO", "--kb FILE", "--json", "--max-horizon N"))
    app_help = tabletop("--help")
    assert app_help.returncode == 0 and "plan" in app_help.stdout


def test_plan_starts_without_the_cli_framework_or_the_simulator():
    """`tabletop plan` must start fast (issue 3): no typer/pydantic/click, MuJoCo, Rerun, numpy or argparse."""
    probe = ("import sys\n"
             "import tabletop.__main__\n"
             "from tabletop.cli.plan import run\n"
             "assert run(['seed-triangle', '--json']) == 0\n"
             "heavy = sorted(m for m in ('typer', 'click', 'pydantic', 'rich', 'mujoco', 'dm_control', 'rerun',"
             " 'numpy', 'learner', 'feedback', 'zipfile', 'tempfile', 'argparse', 'shutil') if m in sys.modules)\n"
             "print(heavy, file=sys.stderr)\n")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stderr.strip() == "[]"
    assert json.loads(out.stdout)["reachable"] is True


def test_a_scene_without_rules_plans_without_the_rule_parser(tmp_path):
    """kb.rules and clingo.ast (3-5 ms of start-up) load only for scenes or --kb files with rules."""
    scene = write(tmp_path / "plain.toml", THREE_TRIANGLES.split("[rules]")[0])
    probe = ("import sys\n"
             "from tabletop.cli.plan import run\n"
             f"assert run([{str(scene)!r}, '--json']) == 0\n"
             "print(sorted(m for m in ('kb.rules', 'clingo.ast') if m in sys.modules), file=sys.stderr)\n")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stderr.strip() == "[]"
    assert json.loads(out.stdout)["horizon"] == 2


def test_python_m_tabletop_and_the_typer_app_both_reach_plan(monkeypatch, capsys):
    out = subprocess.run([sys.executable, "-m", "tabletop", "plan", "seed-triangle", "--json"],
                         capture_output=True, text=True, timeout=120, check=False)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["horizon"] == 2
    from tabletop import cli

    monkeypatch.setattr(sys, "argv", ["tabletop", "plan", "seed-triangle", "--json"])
    with pytest.raises(SystemExit) as exc:
        cli.main()  # the typer app's `plan` forwards its words to tabletop.cli.plan
    assert exc.value.code == 0
    assert json.loads(capsys.readouterr().out)["horizon"] == 2


def test_a_rule_over_several_lines_with_comments_in_it_is_read(tmp_path):
    rules = write(tmp_path / "commented.lp", "% provenance\n-occurs(put(X,Y),I) :- block(X),  % the mover\n"
                                            "    block_shape(Y,triangle), %* the target *% step(I).\n")
    out = tabletop("plan", "seed-triangle", "--kb", rules, "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["plan"][-1].startswith("put(b2,")  # the triangle rule took effect


def test_a_reader_that_left_gets_exit_1_and_no_traceback():
    """`tabletop plan ... | head` with the reader gone before the answer: no traceback on stderr."""
    proc = subprocess.Popen([sys.executable, "-m", "tabletop", "plan", "seed-triangle"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # long before the answer: the interpreter and clingo take tens of ms to start
    err = proc.stderr.read()
    proc.stderr.close()
    assert proc.wait(timeout=120) == 1
    assert err == b""


def test_options_after_the_scenario_work_under_posixly_correct(monkeypatch):
    monkeypatch.setenv("POSIXLY_CORRECT", "1")  # getopt's gnu mode would stop at SCENARIO
    out = tabletop("plan", "seed-triangle", "--json", "--kb", "/dev/null")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["horizon"] == 2


def test_help_wins_over_a_bad_option_and_words_after_dashes_are_positional():
    out = tabletop("plan", "--frobnicate", "--help")
    assert out.returncode == 0 and out.stdout.startswith("usage: tabletop plan")
    out = tabletop("plan", "--", "seed-triangle", "--json")
    assert out.returncode == 2 and out.stderr.strip() == ("error: tabletop plan: expected one SCENARIO, "
                                                          "got seed-triangle --json")


@pytest.mark.parametrize("redirect, code, stderr", [
    (">&-", 0, ""),  # no stdout at all: nothing to print to, nothing to complain about
    ("> /dev/full", 1, "error: [Errno 28] No space left on device"),
])
def test_an_answer_that_cannot_be_written_ends_in_one_line_at_most(redirect, code, stderr):
    if not Path("/dev/full").exists():
        pytest.skip("needs /dev/full")
    out = subprocess.run(["sh", "-c", f'exec "$0" -m tabletop plan seed-triangle {redirect}', sys.executable],
                         capture_output=False, stderr=subprocess.PIPE, text=True, timeout=120, check=False)
    assert out.returncode == code
    assert out.stderr.strip() == stderr


def test_kb_takes_one_or_more_files_as_the_contract_writes_it(tmp_path):
    """`plan SCENARIO [--kb FILE ...]`: several files after one --kb, --kb repeated, or --kb first."""
    triangle = write(tmp_path / "triangle.lp", TRIANGLE + "\n")
    empty = write(tmp_path / "empty.lp", "% nothing yet\n")
    for args in (["seed-triangle", "--kb", empty, triangle, "--json"],
                 ["seed-triangle", "--kb", empty, "--kb", triangle, "--json"],
                 ["--kb", triangle, "seed-triangle", "--json"]):
        out = tabletop("plan", *args)
        assert out.returncode == 0, (args, out.stderr)
        assert json.loads(out.stdout)["plan"] == ["put(b3,b1)", "put(b2,b3)"]  # the paper's new plan
    out = tabletop("plan", "seed-triangle", "--json", triangle)  # not after --kb: a second SCENARIO
    assert out.returncode == 2 and "expected one SCENARIO" in out.stderr
