"""benchmarks/bench_noise.py: its report from made-up rows, and a smoke run with tiny numbers."""

from __future__ import annotations

import pytest

from tests.benchmarks.scripts import load_script


def load():
    return load_script("bench_noise")


def summary(calibration: float, rates: int = 0, transitions: float | None = None) -> dict:
    return {"calibration_error": calibration, "transition_calibration_error": transitions, "rule_f1": 1.0, "physics_trials": 100, "physics_failures": 10,
            "rate_trials": 20, "wall_time_s": 5.0,
            "learned_rules": ["-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I)."]
            + [f"p_success(put(X,Y),{40 + k},I) :- block(X), block(Y), block_size(X,large), step(I)."
               for k in range(rates)]}


def test_the_report_prints_every_row_and_states_the_targets_unweakened(capsys) -> None:
    bench = load()
    reliable, unreliable = ["put(b3,b2)", "put(b1,b3)"], ["put(b2,b3)", "put(b1,b2)"]
    rows = [
        bench.Row(bench.REFERENCE, 0, unreliable, 10, 50),
        bench.Row("rates", 0, reliable, 48, 50, monitored=49, replans_used=1, summary=summary(0.04, rates=1)),
        bench.Row("rates", 1, reliable, 44, 50, monitored=46, replans_used=2, summary=summary(0.08, rates=2)),
        bench.Row("majority", 0, unreliable, 11, 50, monitored=11, summary=summary(0.3)),
        bench.Row("majority", 1, None, summary=summary(0.3), error="no final plan"),
    ]
    checks = [{"scenario": "seed-triangle", "seed": 0, "auto": {"success_rates": False, "final_plan": ["a"]},
               "off": {"success_rates": False, "final_plan": ["a"]}},
              {"scenario": "seed-triangle", "seed": 1, "auto": {"physics_trials": 3}, "off": {"physics_trials": 4}}]
    lines = bench.report(rows, checks, ["rates", "majority"], 50)
    out = capsys.readouterr().out
    assert "| first plan | 0 | put(b2,b3); put(b1,b2) | 10/50 = 0.20 [" in out
    assert "| rates | 0 | put(b3,b2); put(b1,b3) | 48/50 = 0.96 [" in out and "(1) | 0.0400 |" in out
    assert "| majority | 1 | none | no final plan |" in out
    assert "| seed-triangle | 1 | no | no: physics_trials |" in out
    # 44/50 < 90%: one run misses, so the target is not met, whatever the pooled rate (92/100)
    assert lines[0].startswith("target: final plan >= 90% of 50 executions: not met (runs meeting it 1/2, pooled "
                               "92/100 = 0.92")
    assert "majority-vote learner's plans: 11/50 = 0.22" in lines[0]
    assert lines[1] == "target: calibration error <= 0.05: not met (median 0.0600, runs 0.0400, 0.0800)"
    assert lines[2] == "target: deterministic scenes keep their results: not met (seed-triangle)"
    # with the error over transitions too, beside the majority vote's
    rows[1].summary, rows[2].summary = summary(0.04, 1, 0.1), summary(0.08, 2, 0.2)
    rows[1].summary["transition_calibration_cells"] = rows[2].summary["transition_calibration_cells"] = [[1.0, 0.5, 2]]
    rows[3].summary = summary(0.3, transitions=0.6)
    lines = bench.report(rows, checks, ["rates", "majority"], 50)
    assert "| 0.0400 | 0.1000 |" in capsys.readouterr().out
    assert lines[2] == ("  over the probed transitions (the scene's own puts, each in its state): median 0.1500, "
                        "majority-vote learner 0.6000 (above the same bound; the probe's own noise there about 0.2500)")


def test_the_noise_floor_is_the_binomial_spread_of_the_probed_rates() -> None:
    bench = load()
    assert bench.noise_floor([[1.0, 0.5, 2]]) == 0.25  # |0 - .5| and |1 - .5| with probability 1/4 each
    assert bench.noise_floor([[0.3, 1.0, 20], [0.0, 0.0, 20]]) == 0.0
    assert bench.noise_floor([]) is None
    assert 0.05 < bench.noise_floor([[1.0, 0.85, 20]]) < 0.07


def test_execution_seeds_are_paired_across_conditions_and_differ_across_runs() -> None:
    bench = load()
    assert bench.execution_seeds(0, 5) == bench.execution_seeds(0, 5)
    assert len(set(bench.execution_seeds(0, 5))) == 5
    assert set(bench.execution_seeds(0, 5)).isdisjoint(bench.execution_seeds(1, 5))


@pytest.mark.physics
@pytest.mark.slow
def test_a_quick_run_prints_the_tables_and_the_verdicts(capsys) -> None:
    bench = load()
    assert bench.main(["--quick", "--executions", "3", "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("# bench_noise.py --scenario noisy-towers --seeds 0 --executions 3 --probe-trials 2")
    for row in ("| first plan | 0 | put(b2,b3); put(b1,b2) | ", "| rates | 0 | ", "| majority | 0 | ",
                "| survey | 0 | ", "| 200 | ", "| seed-triangle | 0 | no | yes |"):  # quick: 200 survey trials
        assert row in out
    for target in ("target: final plan >= 90% of 3 executions: ", "target: calibration error <= 0.05: ",
                   "target: calibration error <= 0.05 with the survey: ",
                   "target: deterministic scenes keep their results: met"):
        assert target in out


def test_the_survey_verdict_reads_its_own_runs_and_prices_them() -> None:
    bench = load()
    reliable = ["put(b3,b2)", "put(b1,b3)"]
    survey = [bench.Row("survey", k, reliable, 50, 50, summary={**summary(cal), "physics_trials": 1600})
              for k, cal in enumerate((0.04, 0.06, 0.045))]
    rates = [bench.Row("rates", 0, reliable, 50, 50, summary=summary(0.2))]
    line = bench.survey_verdict(survey, rates, 50)
    assert line == ("target: calibration error <= 0.05 with the survey: met (median 0.0450, runs 0.0400, 0.0600, "
                    "0.0450; final plan >= 90% of 50 executions in 3/3 runs; physics trials median 1600 against "
                    "the rates condition's 100)")
    assert bench.survey_verdict(survey[1:2], [], 50).startswith(
        "target: calibration error <= 0.05 with the survey: not met (median 0.0600")


@pytest.mark.parametrize("argv, option", [(["--refine-trials", "-1"], "--refine-trials"),
                                          (["--survey-trials", "0"], "--survey-trials"),
                                          (["--probe-trials", "0"], "--probe-trials"),
                                          (["--seeds", "a"], "--seeds")])
def test_a_bad_option_exits_2_with_one_line_naming_it(argv, option, capsys) -> None:
    assert load().main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {option}")
