"""benchmarks/bench_feedback.py's tables from made-up records (the runs themselves are the benchmark's)."""

from __future__ import annotations

from tests.benchmarks.scripts import load_script


def load():
    return load_script("bench_feedback")


def record(rules: float, failures: float, signals: int = 0, precision: float = 1.0) -> dict:
    return {"trials_to_rules": rules, "physics_failures": failures, "physics_trials": 100, "feedback_signals": signals,
            "episodes_to_goal": None, "rule_precision": precision, "rule_f1": 1.0, "final_plan_succeeded": True}


def runs(*records: dict) -> dict[int, dict]:
    """Records by seed 1, 2, ..."""
    return dict(enumerate(records, start=1))


def test_the_report_prints_intervals_and_finds_who_met_the_target(capsys) -> None:
    bench = load()
    base, good, bad = (bench.Row("env-only", "env-only", None), bench.Row("q / non-expert", "q", "non-expert"),
                       bench.Row("q / adversarial", "q", "adversarial"))
    results = {
        ("s", base): runs(record(20, 20), record(22, 24), record(18, 22), record(20, 21), record(21, 23)),
        ("s", good): runs(record(19, 12, 40), record(21, 14, 50), record(17, 13, 45), record(20, 12, 40),
                          record(20, 14, 45)),
        ("s", bad): runs(record(25, 22, 40, 0.9), record(None, 23, 50), record(20, 21, 45), record(20, 21, 45),
                         record(21, 22, 45)),
    }
    met = bench.report(results, {"s": [base, good, bad]}, 5, "non-expert")
    out = capsys.readouterr().out
    assert met == ["s: q / non-expert (sure)"]  # -41% [-43, -39]: its upper bound is below -30% too
    assert "20.2 [" in out and "(4 of 5)" in out  # a mean with its interval; a run that never got there
    assert "| q / adversarial | +9% [" in out and "(4 paired)" in out
    assert "lowest rule precision 0.90; target (1.0 on every run): not met, q / adversarial seed 1; runs whose " \
           "precision is below env-only's on the same seed: q / adversarial seed 1" in out
    assert "the best of 1 combiners x 2 metrics per scene" in out


def test_fewer_than_five_seeds_give_no_verdict_and_worse_rules_meet_nothing(capsys) -> None:
    bench = load()
    base, good = bench.Row("env-only", "env-only", None), bench.Row("q / non-expert", "q", "non-expert")
    two = {("s", base): runs(record(20, 20), record(22, 24)), ("s", good): runs(record(10, 10, 30), record(11, 12, 30))}
    assert bench.report(two, {"s": [base, good]}, 2, "non-expert") == []
    assert "no verdict with 2 seeds (the issue asks for means over at least 5)" in capsys.readouterr().out
    worse = [dict(record(10, 10, 30), rule_f1=0.5) for _ in range(5)]  # fewer failures, by learning wrong rules
    five = {("s", base): runs(*[record(20, 20)] * 5), ("s", good): runs(*worse)}
    assert bench.report(five, {"s": [base, good]}, 5, "non-expert") == []
    out = capsys.readouterr().out
    assert "| - (rule F1 below env-only's) |" in out and "rule F1 below env-only's)" in out.splitlines()[-1]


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
        ("met", base): runs(*[record(20, 20), record(22, 24)] * 2, record(21, 22)),
        ("met", near): runs(*[record(20, 10, 30), record(22, 12, 30)] * 2, record(21, 11, 30)),
        ("missed", base): runs(*[record(20, 20), record(20, 24)] * 2, record(20, 22)),
        ("missed", near): runs(*[record(20, 17, 30), record(20, 19, 30)] * 2, record(20, 18, 30)),
        ("missed", far): runs(*[record(22, 20, 30), record(21, 24, 30)] * 2, record(21, 22, 30)),
    }
    met = bench.report(results, {"met": [base, near], "missed": [base, near, far]}, 5, "non-expert")
    out = capsys.readouterr().out
    assert met == ["met: a / non-expert (sure)"]
    assert "Target not met on: missed (closest: a / non-expert, physics failures -18% [" in out


def test_a_scene_whose_only_hit_spends_too_many_signals_is_named_as_missed(capsys) -> None:
    bench = load()
    base, loud = bench.Row("env-only", "env-only", None), bench.Row("a / non-expert", "a", "non-expert")
    results = {("s", base): runs(*[record(20, 20), record(22, 24)] * 2, record(21, 22)),
               ("s", loud): runs(*[record(20, 10, 150), record(22, 12, 150)] * 2, record(21, 11, 150))}
    assert bench.report(results, {"s": [base, loud]}, 5, "non-expert") == []
    out = capsys.readouterr().out
    assert "Target not met on: s (closest: a / non-expert, physics failures -50% (all 5 alike), 150 signals)" in out


def test_report_only_reads_the_records_back_and_names_a_missing_run(tmp_path, capsys) -> None:
    bench = load()
    base, good = bench.Row("env-only", "env-only", None), bench.Row("q / non-expert, k=[1]", "q", "non-expert",
                                                                     trainer_params=(("k", "[1]"),))
    tasks = [("s", row, seed) for row in (base, good) for seed in (1, 2)]
    path = tmp_path / "r.jsonl"
    path.write_text("".join(bench.json.dumps(bench.line((*t, record(20, 20 - t[2])))) + "\n" for t in tasks))
    assert [r[3]["physics_failures"] for r in bench.recorded(path, tasks)] == [19, 18, 19, 18]
    for records, named in ((path, "no run of s, row 'env-only', seed 3"), (tmp_path / "none.jsonl", "cannot read")):
        try:
            bench.recorded(records, [*tasks, ("s", base, 3)])
        except SystemExit as exc:
            assert exc.code == 2
        else:
            raise AssertionError("a missing run was not named")
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"error: --records {records}: {named}")


def test_a_change_over_fewer_than_five_paired_seeds_or_a_slightly_worse_f1_meets_nothing(capsys) -> None:
    bench = load()
    base, row = bench.Row("env-only", "env-only", None), bench.Row("a / non-expert", "a", "non-expert")
    # trials to rules -75% but only two seeds reached the rules; failures unchanged
    few = runs(record(10, 20, 10), record(10, 20, 10), *[record(None, 20, 10)] * 3)
    results = {("s", base): runs(*[record(40, 20)] * 5), ("s", row): few}
    assert bench.report(results, {"s": [base, row]}, 5, "non-expert") == []
    assert "(2 paired)" in capsys.readouterr().out
    # 40% fewer failures, but rule F1 0.996 against 1.0: below env-only's, though both print as 1.00
    slightly = [dict(record(20, 12, 10), rule_f1=0.996) for _ in range(5)]
    results = {("s", base): runs(*[record(20, 20)] * 5), ("s", row): runs(*slightly)}
    assert bench.report(results, {"s": [base, row]}, 5, "non-expert") == []
    assert "| 0.996 (all 5 alike) |" in capsys.readouterr().out


def test_a_met_row_says_when_its_other_metric_is_clearly_worse(capsys) -> None:
    bench = load()
    base, row = bench.Row("env-only", "env-only", None), bench.Row("a / non-expert", "a", "non-expert")
    results = {("s", base): runs(*[record(20 + i, 20 + i) for i in range(5)]),
               ("s", row): runs(*[record(40 + i, 12 + i, 10) for i in range(5)])}
    assert bench.report(results, {"s": [base, row]}, 5, "non-expert") == ["s: a / non-expert (sure)"]
    assert "| met, sure; trials to rules worse |" in capsys.readouterr().out


def test_a_record_without_a_number_where_every_run_has_one_exits_2(tmp_path, capsys) -> None:
    bench = load()
    base = bench.Row("env-only", "env-only", None)
    path = tmp_path / "r.jsonl"
    path.write_text(bench.json.dumps(bench.line(("s", base, 1, dict(record(20, 20), rule_precision=None)))) + "\n")
    try:
        bench.recorded(path, [("s", base, 1)])
    except SystemExit as exc:
        assert exc.code == 2
    else:
        raise AssertionError("a record without rule_precision was taken")
    assert capsys.readouterr().err.strip() == f"error: --records {path}: line 1: rule_precision must be a number, got None"
