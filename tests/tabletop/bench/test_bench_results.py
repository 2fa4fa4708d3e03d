"""results.jsonl (torn lines, fsynced appends), results.parquet and the report's statistics (no physics)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from tabletop.bench.report import (
    GLOSSARY,
    METRICS,
    cell_text,
    change_estimate,
    change_text,
    fieller_ratio,
    interval_cell,
    mean_interval,
    paired_change,
    rate_interval,
    summary_markdown,
    t95,
    write_plots,
)
from tabletop.bench.results import (
    JSON_COLUMNS,
    SUMMARY_FIELDS,
    ResultsLog,
    failed_record,
    ok_record,
    parquet_schema,
    select,
    write_parquet,
)
from tabletop.bench.suite import load_suite

SUITE = """
name = "unit"
scenarios = ["seed-triangle", "hidden-color"]
seeds = 2
[grid]
combiner = ["env-only", "policy-shaping"]
"""


@pytest.fixture(scope="module")
def specs(tmp_path_factory: pytest.TempPathFactory):
    path = tmp_path_factory.mktemp("suite") / "unit.toml"
    path.write_text(SUITE, encoding="utf-8")
    return load_suite(str(path)).runs()  # seed-triangle x (env-only, policy-shaping) x (0, 1), then hidden-color


def summary(spec, f1: float, ok: bool, curve: list[float], faults: list[str] | None = None,
            known: list[str] | None = None) -> dict:
    """A run's summary as tabletop.closed_loop writes it, the extra fields included."""
    return {"scenario": spec.scenario, "seed": spec.seed, "physics": "cached", "trainer": None,
            "combiner": spec.condition.combiner, "first_plan": ["put(b3,b2)"], "first_plan_succeeded": False,
            "failures": [{"action": "put(b3,b2)", "expected": ["on(b3,b2)"], "observed": ["on(b3,table)"]}],
            "learned_rules": ["-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."],
            "final_plan": ["put(b3,b1)"], "final_plan_succeeded": ok, "goal_reachable": True,
            "rule_precision": f1, "rule_recall": f1, "rule_f1": f1, "physics_trials": 12, "episodes": 60,
            "feedback_signals": 0, "wall_time_s": 1.5, "learner": "relational", "physics_failures": 3,
            "transition_precision": f1, "transition_recall": 1.0, "transition_f1": f1, "outcome_accuracy": None, "calibration_error": None,
            "transition_calibration_error": None, "transition_calibration_cells": [],
            "probe_time_s": 0.25, "rounds": 1,
            "faults": faults or [], "plans": [["put(b3,b2)"], ["put(b3,b1)"]], "known_rules": known or [],
            "truly_forbidden_cells": 12, "cells": 36, "truly_forbidden_transitions": 28, "transitions": 146,
            "learning_curve": curve,
            "learning_curve_episodes": len(curve), "utility_table": [["block_shape(Y,triangle)", -1.0]],
            "exploration": "focused", "learning_trials": 10, "physics_budget": 0, "physics_budget_reached": False,
            "predicted_puts": 250, "trials_to_rules": 8, "episodes_to_goal": 12, "rule_source": "gated", "advice_vetoes": 0,
            "rule_language": "state", "revision_trials": 2, "refutation_trials": 1, "calibration_cells": [[0.4, 0.3333, 3], [0.0, 0.05, 20]],
            "success_rates": True, "rate_trials": 4, "survey_trials": 0, "replans": 1,
            "revised_rules": [{"rule": "-occurs(put(X,Y),I) :- block(X), block_color(Y,red), step(I).",
                               "reason": "a put it forbids succeeded", "evidence": "1 of 1 cell ..."}]}


def test_torn_last_line_is_ignored_and_cut_before_appending(tmp_path: Path, specs):
    log = ResultsLog(tmp_path / "results.jsonl")
    assert log.read() == [] and log.repair() == 0
    log.append(ok_record(specs[0], summary(specs[0], 1.0, True, [1.0]), "runs/x"))
    log.append(failed_record(specs[1], "RuntimeError: boom", "runs/y", 0.5))
    with log.path.open("a", encoding="utf-8") as fh:
        fh.write('{"run_id": "torn", "stat')  # a crash in the middle of a write
    assert [r["run_id"] for r in log.read()] == [specs[0].run_id, specs[1].run_id] and log.skipped == 0  # torn: not counted
    assert log.repair() == len('{"run_id": "torn", "stat')
    log.append(failed_record(specs[2], "x", "runs/z"))
    lines = log.path.read_text(encoding="utf-8").splitlines()
    assert len(lines) == 3 and all(json.loads(line) for line in lines)


def test_a_garbled_line_in_the_middle_is_skipped(tmp_path: Path, specs):
    log = ResultsLog(tmp_path / "results.jsonl")
    log.append(failed_record(specs[0], "x", "runs/a"))
    with log.path.open("a", encoding="utf-8") as fh:
        fh.write("not json\n")
    log.append(failed_record(specs[1], "x", "runs/b"))
    assert [r["run_id"] for r in log.read()] == [specs[0].run_id, specs[1].run_id] and log.skipped == 1


def test_records_carry_the_contract_fields(specs):
    ok = ok_record(specs[0], summary(specs[0], 0.5, True, []), "runs/a")
    failed = failed_record(specs[1], "RuntimeError: boom", "runs/b")
    for record in (ok, failed):
        assert set(SUMMARY_FIELDS) | {"suite", "condition", "status", "error", "run_id"} <= set(record)
        assert record["suite"] == "unit" and isinstance(record["condition"], dict)
    assert (ok["status"], ok["error"]) == ("ok", None)
    assert (failed["status"], failed["error"], failed["rule_f1"]) == ("failed", "RuntimeError: boom", None)
    assert failed["scenario"] == specs[1].scenario and failed["seed"] == specs[1].seed


def test_select_keeps_plan_order_and_the_first_line_of_a_run(specs):
    a = failed_record(specs[0], "first", "runs/a")
    b = failed_record(specs[1], "b", "runs/b")
    stranger = {**failed_record(specs[2], "c", "runs/c"), "run_id": "not-in-this-suite"}
    chosen = select([b, a, stranger, {**a, "error": "second"}], specs)
    assert [r["run_id"] for r in chosen] == [specs[0].run_id, specs[1].run_id]
    assert chosen[0]["error"] == "first"


def test_parquet_round_trip_with_failed_and_ok_runs(tmp_path: Path, specs):
    records = [ok_record(specs[0], summary(specs[0], 0.8, True, [1.0, 2.0]), "runs/a"),
               failed_record(specs[1], "RuntimeError: boom", "runs/b")]
    write_parquet(records, tmp_path / "results.parquet")
    table = pq.read_table(tmp_path / "results.parquet")
    rows = table.to_pylist()
    assert table.num_rows == 2
    assert rows[0]["rule_f1"] == 0.8 and rows[1]["rule_f1"] is None
    assert rows[0]["learned_rules"] == records[0]["learned_rules"]
    assert json.loads(rows[0]["condition"]) == records[0]["condition"]
    assert rows[0]["condition_name"] == specs[0].condition.name
    assert json.loads(rows[0]["failures"]) == records[0]["failures"]


def test_parquet_schema_is_fixed_whatever_the_runs_hold(tmp_path: Path, specs):
    # every run without faults and known rules: those columns once became list<null>
    empty = [ok_record(s, summary(s, 1.0, True, [1.0, 2.0]), "r") for s in specs[:3]]
    write_parquet(empty, tmp_path / "empty.parquet")
    first = pq.read_schema(tmp_path / "empty.parquet")
    for name in ("faults", "known_rules", "first_plan", "learned_rules", "final_plan"):
        assert first.field(name).type == pa.list_(pa.string()), name
    assert first.field("learning_curve").type == pa.list_(pa.float64())
    # other data: faults and known rules, a failed run, an integer curve, no ok run at all
    full = [ok_record(specs[3], summary(specs[3], 0.5, False, [3, 4], faults=["put(b1,b2): unstable"],
                                        known=["-occurs(put(X,b1),I) :- block(X), step(I)."]), "r"),
            failed_record(specs[4], "RuntimeError: boom", "r")]
    write_parquet(full, tmp_path / "full.parquet")
    write_parquet(full[1:], tmp_path / "failed.parquet")
    assert first == pq.read_schema(tmp_path / "full.parquet") == pq.read_schema(tmp_path / "failed.parquet")
    assert first == parquet_schema()
    assert pq.read_table(tmp_path / "full.parquet").column("faults").to_pylist() == [["put(b1,b2): unstable"], None]


def test_parquet_round_trips_every_value(tmp_path: Path, specs):
    records = [ok_record(specs[0], summary(specs[0], 0.8, True, [-1.5, 2.0], faults=["x"], known=["k."]), "a"),
               ok_record(specs[1], summary(specs[1], 0.0, False, []), "b"),
               failed_record(specs[2], "RuntimeError: boom", "c", 0.5)]
    schema = parquet_schema()
    assert set(records[0]) | {"condition_name"} == set(schema.names)  # the hand-made rows are complete
    assert set(SUMMARY_FIELDS) <= set(schema.names) and set(records[2]) <= set(schema.names)
    assert set(JSON_COLUMNS) == {"condition", "failures", "plans", "utility_table", "revised_rules", "calibration_cells",
                                 "transition_calibration_cells"}
    write_parquet(records, tmp_path / "results.parquet")
    rows = pq.read_table(tmp_path / "results.parquet").to_pylist()
    for record, row in zip(records, rows, strict=True):
        assert row["condition_name"] == record["condition"]["name"]
        for name in schema.names:
            if name == "condition_name":
                continue
            value = row[name]
            if name in JSON_COLUMNS and value is not None:
                value = json.loads(value)
            assert value == record.get(name), name


def test_an_unlisted_field_is_kept_as_json_text(tmp_path: Path, specs):
    record = {**failed_record(specs[0], "x", "r"), "new_field": {"a": [1]}}
    write_parquet([record], tmp_path / "results.parquet")
    table = pq.read_table(tmp_path / "results.parquet")
    assert table.schema.names == [*parquet_schema().names, "new_field"]
    assert json.loads(table.column("new_field")[0].as_py()) == {"a": [1]}


def test_a_value_of_another_type_is_kept_as_json_text_with_a_warning(tmp_path: Path, specs):
    record = {**ok_record(specs[0], summary(specs[0], 1.0, True, [1.0]), "r"), "episodes": "many", "rounds": 2.5}
    with pytest.warns(UserWarning) as caught:
        write_parquet([record], tmp_path / "results.parquet")
    assert sorted(str(w.message).split()[2] for w in caught) == ["'episodes'", "'rounds'"]
    table = pq.read_table(tmp_path / "results.parquet")
    assert table.column("episodes").to_pylist() == ['"many"']
    assert table.column("rounds").to_pylist() == ["2.5"]  # not cut to 2


def test_interval_arithmetic():
    assert t95(1) == 12.706 and t95(30) == 2.042
    assert abs(t95(60) - 2.000) < 0.002 and abs(t95(1000) - 1.962) < 0.002
    est = mean_interval([1.0, 2.0, 3.0])
    assert est.value == 2.0 and math.isclose(est.high - est.value, 4.303 / math.sqrt(3), rel_tol=1e-9)
    assert mean_interval([5.0]).low is None and mean_interval([]).n == 0
    wilson = rate_interval([True] * 8 + [False] * 2)  # 8/10: Wilson interval 0.490 .. 0.943
    assert wilson.value == 0.8 and round(wilson.low, 3) == 0.490 and round(wilson.high, 3) == 0.943
    assert rate_interval([False] * 4).low == 0.0
    assert rate_interval([True] * 4).high == 1.0  # 0.9999999999999999 before clamping: a negative error bar


def test_paired_change_pairs_by_seed_relative_to_the_baseline_mean():
    base = {0: {"m": 20.0}, 1: {"m": 22.0}, 2: {"m": 24.0}, 3: {"m": 5.0}}
    new = {0: {"m": 16.0}, 1: {"m": 17.0}, 2: {"m": 20.0}, 4: {"m": 1.0}}  # seeds 3 and 4 do not pair up
    text, rel = paired_change(new, base, "m")
    assert math.isclose(rel, 53.0 / 66.0 - 1)  # the ratio of the means on seeds 0-2, less one
    est = change_estimate(new, base, "m")
    assert est.n == 3 and est.value == rel
    assert text == f"-20% [{100 * est.low:+.0f}, {100 * est.high:+.0f}] (3 paired)"
    assert paired_change({0: {"m": 1.0}}, base, "m") == ("-", None)  # one seed: no interval
    assert paired_change(new, {s: {"m": 0.0} for s in base}, "m") == ("-", None)
    assert paired_change({0: {"m": None}, 1: {"m": 2.0}}, base, "m") == ("-", None)


def test_fieller_bounds_are_where_the_paired_t_statistic_reaches_its_quantile():
    new, old = [12.0, 14.0, 13.0, 12.0, 15.0], [20.0, 24.0, 19.0, 21.0, 25.0]
    ratio, low, high = fieller_ratio(new, old)
    assert ratio == np.mean(new) / np.mean(old) and low < ratio < high

    def t_at(r: float) -> float:  # new - r * old has mean 0 exactly at the true ratio r
        d = np.asarray(new) - r * np.asarray(old)
        return abs(d.mean()) / (d.std(ddof=1) / math.sqrt(len(d)))

    assert math.isclose(t_at(low), t95(4), rel_tol=1e-9) and math.isclose(t_at(high), t95(4), rel_tol=1e-9)
    assert fieller_ratio([1.0, 2.0, 3.0], [4.0, 4.0, 4.0])[1:] != (None, None)
    assert fieller_ratio([1.0, 2.0, 3.0], [-5.0, 0.5, 5.0])[1:] == (None, None)  # old's mean not clear of 0
    assert fieller_ratio([10.0, 11.0, 12.0], [20.0, 22.0, 24.0]) == (0.5, 0.5, 0.5)  # no spread in the ratio
    # old's mean not clear of 0 but new's is: for counts the interval is bounded below, above the larger root
    ratio, low, high = fieller_ratio([5.0, 6.0, 7.0], [0.0, 1.0, 0.0])
    assert ratio == 18.0 and high is None and math.isclose(t_at_of([5.0, 6.0, 7.0], [0.0, 1.0, 0.0], low), t95(2))
    assert change_text(change_estimate({s: {"m": v} for s, v in enumerate([5, 6, 7])},
                                       {s: {"m": v} for s, v in enumerate([0, 1, 0])}, "m"), 3) == "+1700% [+202, unbounded]"
    assert mean_interval([0.1] * 3).text(2) == "0.10 (all 3 alike)"  # equal values whose float mean is not 0.1
    # a spread that two digits round away gets a third: "1.00 [1.00, 1.00]" read as certainty
    from tabletop.bench.report import Estimate

    assert Estimate(0.998, 0.996, 1.0, 18).text(2) == "0.998 [0.996, 1.000]"
    assert Estimate(0.5, 0.25, 0.75, 18).text(2) == "0.50 [0.25, 0.75]"  # spread shown: two digits, as ever


def t_at_of(new: list[float], old: list[float], r: float) -> float:
    d = np.asarray(new) - r * np.asarray(old)
    return abs(d.mean()) / (d.std(ddof=1) / math.sqrt(len(d)))
    assert "unbounded" in paired_change({0: {"m": 1.0}, 1: {"m": 3.0}}, {0: {"m": 1.0}, 1: {"m": 9.0}}, "m")[0]


def test_interval_cell_notes_the_missing_values():
    assert interval_cell([1.0, 2.0, 3.0]) == mean_interval([1.0, 2.0, 3.0]).text(1)
    assert interval_cell([4.0, None], 2) == "4.00 (1 none)" and interval_cell([None]) == "-"
    # a metric a run has only when it got there: how many did, or "never"
    assert interval_cell([4.0, None], 1, "episodes_to_goal") == "4.0 (1 of 2)"
    assert interval_cell([None, None], 1, "trials_to_rules") == "never (0 of 2)"
    assert interval_cell([1.0, 1.0], 2) == "1.00 (all 2 alike)"  # no "[1.00, 1.00]", which reads as certainty
    assert interval_cell([0.9, 1.0], 2, "rule_f1").endswith(", 1.00]")  # clipped to F1's range, as summary.md is


def test_summary_and_plots_from_records(tmp_path: Path, specs):
    records = [ok_record(s, summary(s, 0.5 + 0.1 * s.seed, s.seed == 0, [float(i) for i in range(60)]), "r")
               for s in specs[:4]] + [failed_record(specs[4], "RuntimeError: boom | bang", "r")]
    text = summary_markdown(records, suite="unit", planned=len(specs), out=tmp_path)
    assert f"5 of {len(specs)} planned runs recorded: 4 ok, 1 failed" in text
    row = next(line for line in text.splitlines() if line.startswith(f"| {specs[0].scenario} | "
                                                                     f"{specs[0].condition.name} |"))
    assert "| 2/2 | 0.55 [" in row  # F1 mean of 0.5 and 0.6 with its interval
    # no run learned a causal law, so no outcome accuracy: a column without a value anywhere is left out
    assert "| runs ok | rule F1 | transition F1 | final plan ok |" in text and "outcome accuracy |" not in text
    assert "| 2/2 | 0.55 [0.00, 1.00] | 0.55 [0.00, 1.00] | 0.50 [" in row
    # every ok run made 12 trials and no first plan succeeded: said once, not in a column
    assert "Identical in every one of the 4 ok runs, so no column below: first plan ok 0.00 (0 of 4), " in text
    assert "RuntimeError: boom \\| bang" in text
    # "[0.00, 1.00]" above is clipped, and the report says so, for the paired changes too
    assert ("Intervals are clipped to the metric's range (shares and rates within [0, 1], counts and times >= 0, "
            "a change against the baseline >= -100%)") in text and "its lower bound clipped at -100%" in text
    # each condition against the suite's first, seed by seed: every run here made 12 trials, 3 failures
    assert f"## Against `{specs[0].condition.name}`, seed by seed" in text
    assert f"| {specs[0].scenario} | {specs[2].condition.name} | +0% (all 2 alike) | +0% (all 2 alike) |" in text
    assert "learned.lp, run.rrd, learning_curve.png" in text  # --rerun save, the default
    quiet = summary_markdown(records, suite="unit", planned=len(specs), out=tmp_path, rerun="off")
    assert "run.rrd" not in quiet and "(summary.json, learned.lp, learning_curve.png)" in quiet
    written = write_plots(records, tmp_path / "plots")
    names = {p.name for p in written}
    assert {"rule_f1.png", "transition_f1.png", "physics_trials.png", "final_plan_succeeded.png"} <= names
    assert any(n.startswith("learning_curve_") for n in names)
    assert all(p.stat().st_size > 1000 for p in written)


def test_metrics_identical_in_every_ok_run_are_stated_once_not_as_columns(tmp_path: Path, specs):
    runs = [ok_record(s, summary(s, 1.0, True, [0.0, 1.0]), "r") for s in specs[:4]]
    runs[3]["physics_failures"] = 4  # differs in one run of one condition: it stays a column everywhere
    runs[2]["trials_to_rules"] = None  # one run never got there: "never" differs from 8
    runs.append(failed_record(specs[4], "RuntimeError: boom", "r"))  # a failed run's nulls do not count
    text = summary_markdown(runs, suite="unit", planned=len(runs), out=tmp_path)
    line = next(line for line in text.splitlines() if line.startswith("Identical in every one of the 4 ok runs"))
    assert line == ("Identical in every one of the 4 ok runs, so no column below: rule F1 1.00, transition F1 1.00, "
                    "first plan ok 0.00 (0 of 4), final plan ok 1.00 (4 of 4), physics trials 12.0, "
                    "episodes to goal 12.0, episodes (every scene) 60.0, feedback signals 0.0, wall time s 1.5.")
    headers = [line for line in text.splitlines() if line.startswith(("| scenario | condition |", "| condition |"))]
    assert len(headers) == 3  # per scenario, paired by seed, pooled
    for header in headers[0], headers[2]:
        assert header.endswith("| runs ok | physics failures | trials to rules |")
    assert "| physics trials | physics failures | trials to rules |" in headers[1]  # the paired table keeps its costs
    row = next(line for line in text.splitlines() if line.startswith(f"| {specs[2].scenario} | {specs[2].condition.name} |"))
    assert row.endswith("| 2/2 | 3.5 [0.0, 9.9] | 8.0 (1 of 2) |")
    # one ok run: nothing to compare it with, every column stays
    single = summary_markdown(runs[:1], suite="unit", planned=1, out=tmp_path)
    assert "Identical in every" not in single and "| rule F1 |" in single


def test_the_report_says_what_a_missing_value_means(tmp_path: Path, specs):
    seed_triangle = [s for s in specs if s.scenario == "seed-triangle"]
    runs = []
    for i, spec in enumerate(seed_triangle):  # env-only and policy-shaping, two seeds each
        values = summary(spec, 1.0, True, [0.0, 1.0])
        values.update(trainer="non-expert" if spec.condition.combiner != "env-only" else None,
                      episodes_to_goal=12 if i == 0 else None, goal_reachable=spec.condition.combiner == "env-only")
        if spec.condition.combiner != "env-only":
            values.update(final_plan=None, final_plan_succeeded=False)
        runs.append(ok_record(spec, values, "r"))
    text = summary_markdown(runs, suite="unit", planned=len(runs), out=tmp_path)
    assert "- `env-only`: combiner env-only; no trainer" in text
    assert "- `policy-shaping`: combiner policy-shaping; trainer non-expert" in text
    env, shaping = (next(line for line in text.splitlines() if line.startswith(f"| seed-triangle | {name} |"))
                    for name in ("env-only", "policy-shaping"))
    assert "| 12.0 (1 of 2) |" in env  # episodes to goal: one of the two runs got there
    # its goal unreachable: no plan to succeed and no goal to reach, so neither reads as a failure
    assert shaping.endswith("| unreachable | unreachable |")
    assert "calibration error" not in text  # no run had an uncertain outcome


def test_episodes_to_goal_leave_out_the_runs_whose_goal_is_unreachable(tmp_path: Path, specs):
    runs = []
    for spec in specs[:4]:  # seed-triangle: env-only reachable, one seed never got there; policy-shaping unreachable
        values = summary(spec, 1.0, True, [0.0, 1.0])
        if spec.condition.combiner == "env-only":
            values.update(episodes_to_goal=40 if spec.seed == 0 else None)
        else:
            values.update(goal_reachable=False, final_plan=None, final_plan_succeeded=False, episodes_to_goal=None)
        runs.append(ok_record(spec, values, "r"))
    text = summary_markdown(runs, suite="unit", planned=len(runs), out=tmp_path)
    header = next(line for line in text.splitlines() if line.startswith("| scenario | condition | runs ok |"))
    assert header.endswith("| final plan ok | episodes to goal |")
    env, shaping = (next(line for line in text.splitlines() if line.startswith(f"| seed-triangle | {name} |"))
                    for name in ("env-only", "policy-shaping"))
    assert env.endswith("| 1.00 [0.34, 1.00] | 40.0 (1 of 2) |")  # reachable and never: a failure, counted
    assert shaping.endswith("| unreachable | unreachable |")  # was "never (0 of 2)", like a learner's failure
    pooled = next(line for line in text.splitlines() if line.startswith("| policy-shaping | 2/2 |"))
    assert pooled.endswith("| unreachable | unreachable |")
    # a run that reached the goal in training although its final KB proves it unreachable keeps its value
    runs[2]["episodes_to_goal"] = 30
    assert "| unreachable | 30.0 |" in summary_markdown(runs, suite="unit", planned=len(runs), out=tmp_path)
    assert cell_text([runs[0], runs[1], runs[3]], "episodes_to_goal", "mean", 1) == "40.0 (1 of 2)"  # 2, not 3


def _square(x: int) -> tuple[int, int]:
    return x, x * x


def test_logged_map_appends_each_result_as_it_comes_back(tmp_path: Path):
    from tabletop.bench.results import logged_map

    records = tmp_path / "deep" / "runs.jsonl"
    records.parent.mkdir()
    records.write_text('{"x": -1, "square": 1}\n')  # an earlier run's line is kept: the log only appends
    got = list(logged_map(_square, [3, 1, 2], 2, records, lambda r: {"x": r[0], "square": r[1]}))
    assert got == [(3, 9), (1, 1), (2, 4)]  # in the tasks' order
    lines = [json.loads(line) for line in records.read_text().splitlines()]
    assert lines == [{"x": -1, "square": 1}, {"x": 3, "square": 9}, {"x": 1, "square": 1}, {"x": 2, "square": 4}]


def test_a_glossary_says_what_each_metric_shown_counts_and_which_way_is_better(tmp_path: Path, specs):
    runs = [ok_record(s, summary(s, 0.5 + 0.1 * s.seed, s.seed == 0, [0.0, 1.0]), "r") for s in specs[:4]]
    runs[0]["transition_calibration_error"] = 0.25
    text = summary_markdown(runs, suite="unit", planned=len(runs), out=tmp_path)
    glossary = text.split("## What the columns count\n\n", 1)[1].split("\n\n", 1)[0].splitlines()
    shown = [m for m in METRICS if any(r.get(m[0]) is not None for r in runs)]  # columns and identical ones alike
    assert [line.split(":", 1)[0] for line in glossary] == [f"- {title}" for _, title, _ in shown]
    assert "- physics failures: of the physics trials, the puts that failed in MuJoCo (blocks dropped; lower is better)" in glossary
    assert "calibration error (transitions) |" in text  # an error: lower is better, as its name now says
    assert "calibration over transitions" not in text
    assert all(field in GLOSSARY for field, _, _ in METRICS)  # a new metric needs its line (else its field's meaning)
