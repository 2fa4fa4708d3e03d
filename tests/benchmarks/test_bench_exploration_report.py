"""benchmarks/bench_exploration.py's tables from made-up records (the runs themselves are the benchmark's)."""

from __future__ import annotations

from tests.benchmarks.scripts import load_script


def record(rules: float | None, trials: int = 80, failures: int = 20) -> dict:
    return {"trials_to_rules": rules, "physics_trials": trials, "physics_failures": failures, "rule_f1": 1.0,
            "final_plan_succeeded": True}


def test_the_report_pairs_focused_with_epsilon_per_scene_and_pooled(capsys) -> None:
    bench = load_script("bench_exploration")
    results = {
        ("a", "focused"): {0: record(20), 1: record(30), 2: record(None)},
        ("a", "epsilon"): {0: record(40), 1: record(50), 2: record(45)},
        ("b", "focused"): {0: record(10), 1: record(12), 2: record(14)},
        ("b", "epsilon"): {0: record(10), 1: record(12), 2: record(14)},
    }
    bench.report(results, ["a", "b"])
    out = capsys.readouterr().out
    assert "| a | focused | 25.0 [" in out and "(2 of 3)" in out  # a run that never reached its rules
    assert "| a | -44% [" in out  # seeds 0-1 pair up: 50 over 90, less one
    assert "| b | +0% (all 3 alike) |" in out  # the same on every seed
    assert "| all 2 together | -32% [" in out  # five pairs: 86 over 126, less one
