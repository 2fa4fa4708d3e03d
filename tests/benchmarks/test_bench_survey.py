"""benchmarks/bench_survey.py: both arms run the same survey, the recolouring one builds fewer tabletops."""

from __future__ import annotations

import pytest

from tests.benchmarks.scripts import load_script

pytestmark = pytest.mark.physics


def test_both_arms_run_the_survey_and_recolouring_builds_fewer_tabletops() -> None:
    bench = load_script("bench_survey")
    recolour = bench.run_arm("noisy-towers", 40, 0, True)
    per_colouring = bench.run_arm("noisy-towers", 40, 0, False)
    for arm in (recolour, per_colouring):
        assert arm["made"] == arm["physics"] == 40
    # 40 screening trials over 972 cells: nearly every one a new colouring, far fewer new shapes
    assert recolour["built"] < per_colouring["built"] <= 40


def test_bad_numbers_exit_2(monkeypatch, capsys) -> None:
    bench = load_script("bench_survey")
    monkeypatch.setattr("sys.argv", ["bench_survey.py", "--trials", "0"])
    with pytest.raises(SystemExit) as exc:
        bench.main()
    assert exc.value.code == 2 and capsys.readouterr().err.startswith("error: bench_survey.py")
