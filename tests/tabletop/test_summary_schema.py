"""The output schema is written once: summary.json, the parquet columns, the report and the docs agree."""

from __future__ import annotations

import re
from dataclasses import fields
from pathlib import Path

from tabletop.bench.report import METRICS
from tabletop.bench.results import PARQUET_COLUMNS, failed_record
from tabletop.summary import SUMMARY_FIELDS, RunSummary, markdown_table

ROOT = Path(__file__).parents[2]
CONTRACT_FIELDS = ("scenario", "seed", "physics", "trainer", "combiner", "first_plan", "first_plan_succeeded",
                   "failures", "learned_rules", "final_plan", "final_plan_succeeded", "goal_reachable",
                   "rule_precision", "rule_recall", "rule_f1", "physics_trials", "episodes", "feedback_signals",
                   "wall_time_s", "learner", "physics_failures")


def test_the_contract_fields_come_first_in_the_contracts_order():
    names = [f.name for f in fields(RunSummary)]
    assert tuple(names[:len(CONTRACT_FIELDS)]) == CONTRACT_FIELDS == SUMMARY_FIELDS


def test_every_summary_field_is_a_parquet_column_of_its_kind_and_metrics_are_fields():
    columns = dict(PARQUET_COLUMNS)
    for f in fields(RunSummary):
        assert columns[f.name] == f.metadata["kind"]
    assert {name for name, _, _ in METRICS} <= set(columns)
    assert [title for _, title, _ in METRICS][:3] == ["rule F1", "first plan ok", "final plan ok"]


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
