"""What the sweep report's plots show a reader: labels that fit, marks that can be read, no false intervals."""

from __future__ import annotations

from pathlib import Path

import pytest

from tabletop.bench import report


def record(scenario: str, condition: str, seed: int, **values) -> dict:
    """A results line with what the plots read (a bar chart skips the metrics a line lacks)."""
    return {"run_id": f"{scenario}-{condition}-{seed}", "scenario": scenario, "seed": seed,
            "condition": {"name": condition}, "status": "ok", "goal_reachable": True, **values}


@pytest.fixture
def figures(monkeypatch: pytest.MonkeyPatch) -> dict:
    """The figures write_plots draws, by file name, kept open to inspect instead of written."""
    drawn: dict = {}

    def keep(fig, path: Path) -> Path:
        fig.canvas.draw()  # lay the text out, as savefig does
        drawn[path.name] = fig
        return path

    monkeypatch.setattr(report, "_save", keep)
    return drawn


def inside(fig, artist) -> bool:
    box, frame = artist.get_window_extent(), fig.bbox
    return frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1


def test_the_learning_curve_labels_fit_and_say_whose_reward(tmp_path: Path, figures: dict):
    curve = [float(-100 + i) for i in range(60)]
    records = [record("s", c, seed, learning_curve=curve, learning_curve_episodes=60)
               for c in ("a", "b") for seed in (0, 1)]
    report.write_plots(records, tmp_path)
    fig = figures["learning_curve_s.png"]
    (ax,) = fig.axes
    assert inside(fig, ax.yaxis.label) and inside(fig, ax.title)  # the old label ran off the top
    assert "env reward" in ax.get_ylabel() and "without the trainer's H" in ax.get_title()
