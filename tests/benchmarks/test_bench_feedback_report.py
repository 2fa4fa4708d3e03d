"""benchmarks/bench_feedback.py's tables from made-up records (the runs themselves are the benchmark's)."""

from __future__ import annotations

from tests.benchmarks.scripts import load_script


def load():
    return load_script("bench_feedback")


def record(rules: float, failures: float, signals: int = 0, precision: float = 1.0) -> dict:
    return {"trials_to_rules": rules, "physics_failures": failures, "physics_trials": 100, "feedback_signals": signals,
            "episodes_to_goal": None, "rule_precision": precision, "rule_f1": 1.0, "final_plan_succeeded": True}


def test_the_report_prints_intervals_and_finds_who_met_the_target(capsys) -> None:
    bench = load()
    base, good, bad = (bench.Row("env-only", "env-only", None), bench.Row("q / non-expert", "q", "non-expert"),
                       bench.Row("q / adversarial", "q", "adversarial"))
    results = {
        ("s", base): {1: record(20, 20), 2: record(22, 24), 3: record(18, 22)},
        ("s", good): {1: record(19, 12, 40), 2: record(21, 14, 50), 3: record(17, 13, 45)},
        ("s", bad): {1: record(25, 22, 40, 0.9), 2: record(None, 23, 50), 3: record(20, 21, 45)},
    }
    met = bench.report(results, {"s": [base, good, bad]}, 3, "non-expert")
    out = capsys.readouterr().out
    assert met == ["s: q / non-expert"]
    assert "20.0 [" in out and "(1 none)" in out  # a mean with its interval; a run that never got there
    assert "lowest rule precision 0.90; runs whose precision is below env-only's on the same seed: " \
           "q / adversarial seed 1" in out


def test_env_only_rows_alone_print_no_paired_table_and_no_verdict(capsys) -> None:
    bench = load()
    base = bench.Row("env-only", "env-only", None)
    met = bench.report({("s", base): {1: record(20, 20), 2: record(22, 24)}}, {"s": [base]}, 2, "non-expert")
    out = capsys.readouterr().out
    assert met == []
    assert "| env-only | 21.0 [" in out
    assert "Paired change" not in out and "Target met by" not in out
    assert "no combiner ran (env-only rows only)" in out


def exits_2(bench, capsys, flag: str, bad: dict[str, str]) -> None:
    """Each ``flag VALUE`` exits 2 with one ``error:`` line naming the flag and the word given for it."""
    for value, named in bad.items():
        try:
            bench.parse_args(["--scenarios", "scale-6", flag, value])
        except SystemExit as exc:
            assert exc.code == 2
        else:
            raise AssertionError(f"{flag} {value} was accepted")
        err = capsys.readouterr().err.strip().splitlines()[-1]
        assert f": error: {flag}" in err and named in err


def test_trainer_params_reach_the_trainer_rows_and_bad_ones_exit_2(capsys) -> None:
    bench = load()
    args = bench.parse_args(["--scenarios", "scale-6", "--combiners", "adaptive", "--trainer-param", "knowledge=[1]"])
    rows = bench.rows(args, "scale-6")
    told = [r for r in rows if r.trainer == "non-expert"]
    assert [r.label for r in told] == ["adaptive / non-expert, knowledge=[1]"]
    assert told[0].trainer_params == (("knowledge", "[1]"),)
    assert all(r.trainer_params == () for r in rows if r.trainer != "non-expert")  # not the adversarial's
    exits_2(bench, capsys, "--trainer-param", {"advice=2": "advice", "knowledge=[7]": "knowledge", "advice": "NAME=VALUE"})


def test_learning_params_reach_every_row_env_only_too_and_bad_ones_exit_2(capsys) -> None:
    bench = load()
    args = bench.parse_args(["--scenarios", "scale-6", "--combiners", "adaptive",
                             "--learning-param", "adopt_rules=at-checkpoints", "--learning-param", "episodes=50"])
    rows = bench.rows(args, "scale-6")
    assert rows[0].label == "env-only" and len(rows) > 2
    assert all(r.learning_params == (("adopt_rules", "at-checkpoints"), ("episodes", 50)) for r in rows)
    exits_2(bench, capsys, "--learning-param",
            {"adopt_rules=soon": "adopt_rules", "episodes=0": "episodes", "episodes": "KEY=VALUE"})


def test_a_scene_where_no_row_meets_the_target_is_named_with_its_closest_row(capsys) -> None:
    bench = load()
    base, near, far = (bench.Row("env-only", "env-only", None), bench.Row("a / non-expert", "a", "non-expert"),
                       bench.Row("b / non-expert", "b", "non-expert"))
    results = {
        ("met", base): {1: record(20, 20), 2: record(22, 24)},
        ("met", near): {1: record(20, 10, 30), 2: record(22, 12, 30)},
        ("missed", base): {1: record(20, 20), 2: record(20, 24)},
        ("missed", near): {1: record(20, 17, 30), 2: record(20, 19, 30)},
        ("missed", far): {1: record(22, 20, 30), 2: record(21, 24, 30)},
    }
    met = bench.report(results, {"met": [base, near], "missed": [base, near, far]}, 2, "non-expert")
    out = capsys.readouterr().out
    assert met == ["met: a / non-expert"]
    assert "Target not met on: missed (closest: a / non-expert, physics failures -18% [" in out


def test_a_scene_whose_only_hit_spends_too_many_signals_is_named_as_missed(capsys) -> None:
    bench = load()
    base, loud = bench.Row("env-only", "env-only", None), bench.Row("a / non-expert", "a", "non-expert")
    results = {("s", base): {1: record(20, 20), 2: record(22, 24)},
               ("s", loud): {1: record(20, 10, 150), 2: record(22, 12, 150)}}
    assert bench.report(results, {"s": [base, loud]}, 2, "non-expert") == []
    out = capsys.readouterr().out
    assert "Target not met on: s (closest: a / non-expert, physics failures -50% [" in out and "150 signals)" in out
