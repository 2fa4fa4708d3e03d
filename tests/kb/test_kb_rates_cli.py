"""``tabletop plan --kb FILE`` with outcome probabilities (CONTRACT section 2d) in the file."""

from __future__ import annotations

import json

from tests.kb.test_kb_plan_cli import tabletop, write

ONTO_TRIANGLE = "p_success(put(X,Y),30,I) :- block(X), block_shape(Y,triangle), step(I)."
MOVE_BLUE = "p_success(put(X,Y),40,I) :- block_color(X,blue), loc(Y), step(I)."
# c rests on a; b, blue, alone: the shortest tower puts b on c (1 step), a certain one c on b, a on c
THREE = """name = "three"
[[block]]
name = "a"
color = "red"
shape = "square"
[[block]]
name = "b"
color = "blue"
shape = "square"
[[block]]
name = "c"
color = "green"
shape = "square"
[initial]
c = "a"
[goal]
stack_all = true
"""


def test_a_rate_file_steers_the_plan_and_its_probability_is_printed(tmp_path):
    rates = write(tmp_path / "rates.lp", f"% learned: 3 of 10 trials succeeded\n{ONTO_TRIANGLE}\n")
    out = tabletop("plan", "seed-triangle", "--kb", rates)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("plan (2 steps): ") and "success probability: 1.000" in lines
    payload = json.loads(tabletop("plan", "seed-triangle", "--kb", rates, "--json").stdout)
    assert payload["success_probability"] == 1.0 and payload["reliability_proven"] is True
    assert not any(a.endswith(",b2)") for a in payload["plan"])  # nothing onto the triangle b2


def test_without_rates_the_answer_is_as_before():
    payload = json.loads(tabletop("plan", "seed-triangle", "--json").stdout)
    assert set(payload) == {"scenario", "plan", "reachable", "horizon", "solve_time_s"}
    assert payload["plan"] == ["put(b3,b2)", "put(b1,b3)"]
    assert not any(line.startswith("success probability") for line in tabletop("plan", "seed-triangle").stdout.splitlines())


def test_the_slack_option_decides_between_short_and_reliable(tmp_path):
    scene = write(tmp_path / "three.toml", THREE)
    rates = write(tmp_path / "rates.lp", f"{MOVE_BLUE}\n")
    reliable = json.loads(tabletop("plan", scene, "--kb", rates, "--json").stdout)
    assert reliable["plan"] == ["put(c,b)", "put(a,c)"] and reliable["success_probability"] == 1.0
    short = tabletop("plan", scene, "--kb", rates, "--reliability-slack", "0")
    assert short.returncode == 0, short.stderr
    assert short.stdout.splitlines()[0] == "plan (1 steps): put(b,c)" and "success probability: 0.400" in short.stdout


def test_a_malformed_rate_is_refused_with_its_file_and_line(tmp_path):
    bad = write(tmp_path / "bad.lp", f"{ONTO_TRIANGLE}\np_success(put(X,Y),140,I) :- block(X), block(Y), step(I).\n")
    out = tabletop("plan", "seed-triangle", "--kb", bad)
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.strip().count("\n") == 0 and f"{bad}: line 2: " in out.stderr and "0..100" in out.stderr
    slack = tabletop("plan", "seed-triangle", "--reliability-slack", "-1")
    assert slack.returncode == 2 and "--reliability-slack" in slack.stderr
