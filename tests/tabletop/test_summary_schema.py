"""The output schema is written once: summary.json, the parquet columns, the report and the docs agree."""

from __future__ import annotations

import re
from dataclasses import fields
from pathlib import Path

from tabletop.bench.report import METRICS
from tabletop.bench.results import failed_record
from tabletop.summary import SUMMARY_FIELDS, RunSummary, markdown_table

ROOT = Path(__file__).parents[2]
CONTRACT_FIELDS = ("scenario", "seed", "physics", "trainer", "combiner", "first_plan", "first_plan_succeeded",
                   "failures", "learned_rules", "final_plan", "final_plan_succeeded", "goal_reachable",
                   "rule_precision", "rule_recall", "rule_f1", "physics_trials", "episodes", "feedback_signals",
                   "wall_time_s", "learner", "physics_failures", "transition_precision", "transition_recall",
                   "transition_f1", "outcome_accuracy", "calibration_error")


def test_the_contract_fields_come_first_in_the_contracts_order():
    names = [f.name for f in fields(RunSummary)]
    assert tuple(names[:len(CONTRACT_FIELDS)]) == CONTRACT_FIELDS == SUMMARY_FIELDS


def test_a_real_summary_fits_the_declared_kinds(tmp_path: Path):
    """A run's summary.json written to results.parquet keeps the fixed schema: every value is of the kind
    RunSummary declares for it (a mismatch would fall back to a JSON-text column with a warning)."""
    import warnings

    import pyarrow.parquet as pq

    from tabletop.bench.results import ok_record, parquet_schema, write_parquet
    from tabletop.bench.suite import suite_from_dict
    from tabletop.closed_loop import RunOptions, run_scene
    from tabletop.scenario import load_scene

    suite = suite_from_dict({"name": "s", "scenarios": ["seed-triangle"], "seeds": 1}, "s.toml", base_dir=tmp_path)
    (spec,) = suite.runs()
    summary = run_scene(load_scene(spec.scenario_path),
                        RunOptions(rerun="off", learning_params={"episodes": 30, "variations": 0})).summary
    assert list(summary) == [f.name for f in fields(RunSummary)]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        write_parquet([ok_record(spec, summary, "runs/x")], tmp_path / "r.parquet")
    assert pq.read_schema(tmp_path / "r.parquet").equals(parquet_schema())
    assert [title for _, title, _ in METRICS][:5] == ["rule F1", "transition F1", "outcome accuracy", "first plan ok",
                                                      "final plan ok"]
    for name in ("transition_precision", "transition_recall", "transition_f1"):
        assert 0.0 <= summary[name] <= 1.0
    assert summary["outcome_accuracy"] is None or 0.0 <= summary["outcome_accuracy"] <= 1.0
    assert 0 <= summary["truly_forbidden_transitions"] <= summary["transitions"]


def test_a_failed_record_has_every_contract_field(tmp_path: Path):
    from tabletop.bench.suite import suite_from_dict

    suite = suite_from_dict({"name": "s", "scenarios": ["seed-triangle"], "seeds": 1}, "s.toml", base_dir=tmp_path)
    (spec,) = suite.runs()
    record = failed_record(spec, "boom", "runs/x")
    assert set(SUMMARY_FIELDS) <= set(record) and record["rule_f1"] is None


def test_the_docs_table_is_the_schemas():
    page = (ROOT / "docs" / "loop.md").read_text(encoding="utf-8")
    found = re.search(r"<!-- summary-fields[^>]*-->\n(.*?)<!-- /summary-fields -->", page, re.DOTALL)
    assert found, "docs/loop.md lost its generated summary table"
    assert found.group(1) == markdown_table(), "regenerate it with: python -m tabletop.summary"


def test_episodes_to_goal_is_the_first_of_ten_goal_episodes_in_a_row():
    from tabletop.closed_loop import episodes_to_goal

    assert episodes_to_goal([False] * 3 + [True] * 10) == 4
    assert episodes_to_goal([True] * 9 + [False] + [True] * 10) == 11
    assert episodes_to_goal([True] * 9) is None
    assert episodes_to_goal([True] * 5 + [None] + [True] * 10) is None  # a learner that did not say
    assert episodes_to_goal([True] * 4, window=2) == 1
