"""Seeded mutations of the bundled scenarios, suites and a rule file: every one ends cleanly (issue 17).

Each case mutates a real input a few times (a line dropped, doubled or swapped, a value replaced by a
hostile one, the text cut short, a non-ASCII or invalid byte, a directive, a deep nesting) and checks
what a user would see:

* the command (``tabletop plan``, or ``tabletop execute`` into an output folder, in a subprocess, in an
  empty folder) exits 0 or 2;
* on 2, stderr is exactly one ``error:`` line; never a Python traceback;
* nothing is left in the folder but the input (and, when ``execute`` succeeded, its output folder holding
  exactly ``trace.json``);
* loading and resolving the same file in-process raises nothing but ``InputError``.

The cases are fixed by their seed, so a failure names a reproducible input (it is printed).
"""

from __future__ import annotations

import os
import random
import subprocess
import sys
from pathlib import Path

import pytest

from kb.errors import InputError

ROOT = Path(__file__).parents[1]
SCENARIOS = sorted((ROOT / "tabletop" / "scenarios").glob("*.toml"))
SUITES = sorted((ROOT / "tabletop" / "suites").glob("*.toml"))
RULES = ("-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I).\n"
         "-occurs(put(X,Y),I) :- block(X), block_color(X,red), block_color(Y,blue), step(I).\n")
HOSTILE = ("-1", "0", "99999999999999999999999999999", "1e309", "nan", "true", '""', '"\u00f6\u00df"',
           '"' + "x" * 400 + '"', "[" * 60 + "]" * 60, "{a = {b = {c = 1}}}", "[1, 2", '"\\u0000"', "inf",
           "2147483648", "-2147483649", '"none"', "[]", "{}", "1000000000")
RULE_HOSTILE = ("r\u00f6\u00dft", "99999999999999999999999999999", "#include \"x\".", "#script (python) x #end.",
                "@f(X)", "not not", ":-", "((", "X" * 300, "block_color(Y," + "z" * 50 + ")", ". .",
                ", ".join(f"block(V{i})" for i in range(300)), "&sum{X}", "#show.", "\x00")
CASES_PER_KIND = {"scenario": 120, "rules": 70, "suite": 50, "execute": 16}
ACTIONS = ("put(b1,b2)", "put(b2,b1)", "put(b3,b1)", "put(b1,table)", "put(b9,b1)", "put(b1,b1)", "put(B1,b2)",
           "put(b1,b2", "", ";;", "put(b1,b2);put(b2,b1)", "put(\u00f6,b1)", "put(b1," + "x" * 300 + ")")
TIMEOUT_S = 60


EDITS = ("value", "value", "value", "value", "drop", "drop", "double", "swap", "token", "cut", "rename", "deep")
"""How often each kind of edit is drawn: mostly a value replaced (the file stays TOML, so the scenario's
and the suite's own checks are what answer), sometimes the text itself broken."""


def mutate(text: str, rng: random.Random, hostile: tuple[str, ...]) -> str:
    """One to three edits of ``text``, each one kind of carelessness or hostility."""
    for _ in range(rng.randint(1, 3)):
        lines = text.splitlines() or [""]
        i = rng.randrange(len(lines))
        kind = rng.choice(EDITS)
        if kind == "value":  # a value replaced (in a TOML line), or a word (in a rule)
            values = [j for j, line in enumerate(lines) if "=" in line]
            if values:
                i = rng.choice(values)
                key = lines[i].split("=", 1)[0]
                lines[i] = f"{key}= {rng.choice(hostile)}"
            else:
                words = lines[i].split(",")
                words[rng.randrange(len(words))] = rng.choice(hostile)
                lines[i] = ",".join(words)
        elif kind == "drop":
            del lines[i]
        elif kind == "double":
            lines.insert(i, lines[i])
        elif kind == "swap":
            j = rng.randrange(len(lines))
            lines[i], lines[j] = lines[j], lines[i]
        elif kind == "token":  # a hostile token somewhere in the line
            at = rng.randrange(len(lines[i]) + 1)
            lines[i] = lines[i][:at] + rng.choice(hostile) + lines[i][at:]
        elif kind == "cut":
            return "\n".join(lines)[: rng.randrange(len(text) + 1)]
        elif kind == "rename" and "=" in lines[i]:
            lines[i] = "zz" + lines[i]
        elif kind == "deep":
            lines.insert(i, "deep = " + "[" * rng.choice((40, 3000)) + "]" * 1)
        text = "\n".join(lines) + "\n"
    return text


def cases(kind: str) -> list[int]:
    return list(range(CASES_PER_KIND[kind]))


def _tabletop(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    return subprocess.run([sys.executable, "-m", "tabletop", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=TIMEOUT_S, check=False, env=env, errors="replace")


def assert_clean_end(proc: subprocess.CompletedProcess, folder: Path, keep: set[str], what: str) -> None:
    assert proc.returncode in (0, 2), f"{what}: exit {proc.returncode}\n{proc.stderr[-2000:]}"
    assert "Traceback" not in proc.stderr, f"{what}: traceback\n{proc.stderr[-2000:]}"
    if proc.returncode == 2:
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), f"{what}: {proc.stderr[-2000:]}"
    assert {p.name for p in folder.iterdir()} <= keep, f"{what}: left {sorted(p.name for p in folder.iterdir())}"


def write_bytes(path: Path, text: str, rng: random.Random) -> None:
    data = text.encode("utf-8", errors="surrogatepass")
    if rng.random() < 0.1:  # an invalid UTF-8 byte
        at = rng.randrange(len(data) + 1)
        data = data[:at] + b"\xff\xfe" + data[at:]
    path.write_bytes(data)


@pytest.mark.parametrize("case", cases("scenario"))
def test_a_mutated_scenario_plans_or_is_refused_in_one_line(case: int, tmp_path: Path):
    rng = random.Random(f"scenario-{case}")
    source = rng.choice(SCENARIOS)
    path = tmp_path / "mutant.toml"
    write_bytes(path, mutate(source.read_text(encoding="utf-8"), rng, HOSTILE), rng)
    what = f"case {case} (from {source.name}): {path.read_bytes()[:3000]!r}"
    assert_clean_end(_tabletop(["plan", path.name, "--json"], tmp_path), tmp_path, {path.name}, what)

    from tabletop.scenario import load_scene
    from tabletop.settings import RunOptions, resolve

    try:
        resolve(load_scene(path), RunOptions(rerun="off"))
    except InputError:
        pass


@pytest.mark.parametrize("case", cases("rules"))
def test_a_mutated_rule_file_is_taken_or_refused_in_one_line(case: int, tmp_path: Path):
    rng = random.Random(f"rules-{case}")
    path = tmp_path / "mutant.lp"
    write_bytes(path, mutate(RULES, rng, RULE_HOSTILE), rng)
    what = f"case {case}: {path.read_bytes()[:3000]!r}"
    assert_clean_end(_tabletop(["plan", "seed-triangle", "--kb", path.name, "--json"], tmp_path), tmp_path,
                     {path.name}, what)


@pytest.mark.parametrize("case", cases("suite"))
def test_a_mutated_suite_loads_or_is_refused_with_an_input_error(case: int, tmp_path: Path):
    from tabletop.bench.runner import _resolve_runs
    from tabletop.bench.suite import load_suite

    rng = random.Random(f"suite-{case}")
    source = rng.choice(SUITES)
    path = tmp_path / "mutant.toml"
    text = mutate(source.read_text(encoding="utf-8"), rng, HOSTILE)
    # bundled scenario names resolve from anywhere; paths relative to the suite would not
    write_bytes(path, text, rng)
    try:
        suite = load_suite(str(path))
        _resolve_runs(suite.runs()[:200], "off")
    except InputError as exc:
        assert "\n" not in exc.line()
    assert {p.name for p in tmp_path.iterdir()} == {path.name}


@pytest.mark.physics
@pytest.mark.parametrize("case", cases("execute"))
def test_a_mutated_scenario_and_actions_execute_or_are_refused_leaving_nothing(case: int, tmp_path: Path):
    """The writing path: a refused ``execute`` leaves no output folder, a finished one exactly its trace."""
    rng = random.Random(f"execute-{case}")
    source = rng.choice(SCENARIOS)
    path = tmp_path / "mutant.toml"
    text = source.read_text(encoding="utf-8")
    if rng.random() < 0.4:  # a valid input now and then, so the write itself is exercised
        path.write_text(text, encoding="utf-8")
        actions = rng.choice(("put(b1,b2)", "put(b2,b1)", "put(b3,b1)"))
    else:
        write_bytes(path, mutate(text, rng, HOSTILE) if rng.random() < 0.5 else text, rng)
        actions = ";".join(rng.choice(ACTIONS) for _ in range(rng.randint(1, 3)))
    what = f"case {case} (from {source.name}, actions {actions!r}): {path.read_bytes()[:2000]!r}"
    proc = _tabletop(["execute", path.name, "--actions", actions, "--out", "out", "--rerun", "off"], tmp_path)
    assert_clean_end(proc, tmp_path, {path.name, "out"}, what)
    out = tmp_path / "out"
    if proc.returncode == 0:
        assert sorted(p.name for p in out.iterdir()) == ["trace.json"], what
    else:
        assert not out.exists(), what
