"""A condition's ``kb``: rule files known from the start, as ``tabletop run --kb`` takes them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from kb.errors import InputError
from tabletop.bench.suite import load_suite

TRIANGLE = "-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I).\n"
SUITE = '''
name = "known"
scenarios = ["seed-triangle"]
seeds = 1

[defaults]
probe_trials = 1
learning = { episodes = 30, variations = 0, max_rounds = 2 }

[[condition]]
name = "told"
kb = ["rules/triangle.lp"]

[[condition]]
name = "untold"
'''


def write(tmp_path: Path, suite: str = SUITE, rule: str = TRIANGLE) -> Path:
    (tmp_path / "rules").mkdir(exist_ok=True)
    (tmp_path / "rules" / "triangle.lp").write_text(rule, encoding="utf-8")
    path = tmp_path / "known.toml"
    path.write_text(suite, encoding="utf-8")
    return path


def test_kb_files_are_read_relative_to_the_suite_and_change_the_run_ids(tmp_path: Path):
    told, untold = load_suite(str(write(tmp_path))).conditions
    assert told.as_dict()["kb"]["files"] == ["rules/triangle.lp"] and "kb" not in untold.as_dict()
    from tabletop.scenario import load_scene

    scene = told.with_kb(load_scene(load_suite(str(write(tmp_path))).scenarios[0][1]))
    assert TRIANGLE.strip() in [rule.text for rule in scene.known_rules]
    before = told.digest()
    changed = load_suite(str(write(tmp_path, rule=TRIANGLE.replace("triangle", "ball")))).conditions[0]
    assert changed.digest() != before  # another file's text: other run ids, never a mixed --resume


@pytest.mark.parametrize(("kb", "fragment"), [
    ('"rules/triangle.lp"', "must be a non-empty list of rule files"),
    ("[]", "must be a non-empty list of rule files"),
    ('["rules/missing.lp"]', "missing.lp"),
])
def test_a_bad_kb_entry_is_refused_when_the_suite_loads(tmp_path: Path, kb: str, fragment: str):
    suite = write(tmp_path, SUITE.replace('kb = ["rules/triangle.lp"]', f"kb = {kb}"))
    with pytest.raises(InputError) as caught:
        load_suite(str(suite))
    assert fragment in caught.value.line()


def test_a_bad_rule_in_a_kb_file_names_the_file_and_line(tmp_path: Path):
    suite = write(tmp_path, rule=TRIANGLE + "-occurs(put(X,Y),I) :- block(X), bogus(Y), step(I).\n")
    with pytest.raises(InputError) as caught:
        load_suite(str(suite))
    assert "triangle.lp" in caught.value.source and "2" in caught.value.where


@pytest.mark.physics
@pytest.mark.slow
def test_a_condition_told_the_rule_starts_with_it_known_and_need_not_learn_it(tmp_path: Path):
    suite, out = write(tmp_path), tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "tabletop", "bench", "--suite", str(suite), "--out", str(out),
                           "--jobs", "2", "--rerun", "off"], capture_output=True, text=True, timeout=600,
                          check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    records = {r["condition"]["name"]: r for r in map(json.loads, (out / "results.jsonl").read_text().splitlines())}
    told, untold = records["told"], records["untold"]
    assert told["known_rules"] == [TRIANGLE.strip()] and untold["known_rules"] == []
    assert TRIANGLE.strip() in untold["learned_rules"] and TRIANGLE.strip() not in told["learned_rules"]
    assert told["condition"]["kb"]["files"] == ["rules/triangle.lp"]


def test_told_and_untold_runs_record_apart_and_the_report_says_what_was_told(tmp_path: Path):
    from tabletop.bench.report import describe_condition
    from tabletop.bench.runner import _resolve_runs

    suite = load_suite(str(write(tmp_path)))
    settings, _ = _resolve_runs(suite.runs(), "off")
    told, untold = (settings[spec.run_id] for spec in suite.runs())
    assert told.recording_id() != untold.recording_id()  # Rerun merged the two recordings into one
    record = {"condition": suite.conditions[0].as_dict(), "combiner": "env-only", "trainer": None, "status": "ok"}
    assert describe_condition([record]).endswith("; kb rules/triangle.lp")
