"""The sweep report's reliability diagram (CONTRACT 6d): bins of the runs' calibration_cells, plots/reliability.png."""

from __future__ import annotations

from pathlib import Path

import pytest

from tabletop.bench.report import reliability_bins, write_plots


def record(condition: str, cells: list[list[float]] | None, status: str = "ok", scenario: str = "s1") -> dict:
    """A results line with only what the plots read (the bar charts skip the metrics it lacks)."""
    return {"run_id": f"{scenario}-{condition}-{len(cells or [])}", "scenario": scenario,
            "condition": {"name": condition}, "status": status, "calibration_cells": cells}


def test_cells_pool_into_ten_bins_weighted_by_trials():
    records = [record("a", [[0.0, 0.05, 20], [0.4, 0.5, 2], [0.45, 0.2, 6]]),
               record("a", [[1.0, 0.5, 4], [0.95, 0.9, 4], [0.41, 0.3, 0]], scenario="s2"),
               record("a", [[0.4, 1.0, 100]], status="failed")]  # a failed run's cells are not read
    bins = reliability_bins(records)
    assert [n for _, _, n in bins] == [20, 8, 8]  # bins [0, .1), [.4, .5), [.9, 1]; 0 trials count nothing
    (x0, y0, _), (x4, y4, _), (x9, y9, _) = bins
    assert (x0, y0) == pytest.approx((0.0, 0.05))
    assert (x4, y4) == pytest.approx(((2 * 0.4 + 6 * 0.45) / 8, (2 * 0.5 + 6 * 0.2) / 8))
    assert (x9, y9) == pytest.approx((0.975, 0.7))  # 1.0 falls into the last bin
    assert reliability_bins([record("a", []), record("a", None)]) == []


@pytest.mark.filterwarnings("ignore:No artists with labels")  # the bar charts: these records have no metrics
def test_write_plots_draws_the_reliability_diagram_only_when_a_run_has_cells(tmp_path: Path):
    with_cells = [record("relational", [[0.0, 0.05, 20], [0.4, 0.33, 3]]),
                  record("tabular", [[1.0, 0.5, 4]], scenario="s2"), record("tabular", [])]
    written = write_plots(with_cells, tmp_path / "with")
    path = tmp_path / "with" / "reliability.png"
    assert path in written and path.stat().st_size > 1000
    import matplotlib.image

    height, width, _ = matplotlib.image.imread(path).shape
    assert (width, height) == (550, 550)

    without = [record("relational", []), record("tabular", None), record("x", [[0.5, 0.5, 3]], status="failed")]
    written = write_plots(without, tmp_path / "without")
    assert not (tmp_path / "without" / "reliability.png").exists()
    assert all(p.name != "reliability.png" for p in written) and written  # the other plots are still drawn
