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


def errorbar_xs(ax) -> list[float]:
    """The x of every error bar drawn."""
    from matplotlib.container import ErrorbarContainer

    return [float(segment[0][0]) for c in ax.containers if isinstance(c, ErrorbarContainer)
            for segment in c.lines[2][0].get_segments()]


def test_bars_of_one_value_in_every_run_say_so_and_draw_no_empty_intervals(tmp_path: Path, figures: dict):
    records = [record(s, c, seed, rule_f1=1.0, final_plan_succeeded=True, physics_trials=10 + seed + (c == "b"),
                      goal_reachable=s != "u")
               for s in ("s", "u") for c in ("a", "b") for seed in (0, 1, 2)]
    for r in records:
        if r["scenario"] == "u":
            r["final_plan_succeeded"] = False  # no plan: its goal is unreachable
    report.write_plots(records, tmp_path)
    f1 = figures["rule_f1.png"].axes[0]
    assert f1.get_title() == "rule F1 per condition (1.00 in every run)" and errorbar_xs(f1) == []
    plan = figures["final_plan_succeeded.png"]
    assert plan.axes[0].get_title().startswith("final plan success rate per condition (1.00 wherever the goal is "
                                               "reachable; Wilson 95% intervals)")
    assert inside(plan, plan.axes[0].title)
    trials = figures["physics_trials.png"].axes[0]
    assert trials.get_title().endswith("(95% intervals)") and len(errorbar_xs(trials)) == 4  # every bar differs


def test_episodes_to_goal_marks_are_legible_above_their_bars(tmp_path: Path, figures: dict):
    goals = {("s", "a"): [50, 60, 70], ("s", "b"): [80, None, None], ("t", "a"): [90, 100, None],
             ("t", "b"): [None, None, None], ("u", "a"): [None] * 3, ("u", "b"): [None] * 3}
    records = [record(s, c, seed, episodes_to_goal=g, goal_reachable=s != "u")
               for (s, c), values in goals.items() for seed, g in enumerate(values)]
    report.write_plots(records, tmp_path)
    ax = figures["episodes_to_goal.png"].axes[0]
    marks = {t.get_text(): t for t in ax.texts}
    assert sorted(t.get_text() for t in ax.texts) == ["0/3", "1/3", "2/3", "unreachable", "unreachable"]
    for text in ax.texts:
        assert text.get_fontsize() >= 8 and text.get_color() == "black"
    # above the top of the bar's interval (an error bar hid "2/3" on its bar before), or above the bar of one run
    assert marks["2/3"].xy[1] == report.mean_interval([90, 100]).high > 95  # the interval's top, not the bar's
    assert marks["1/3"].xy[1] == 80.0 and marks["0/3"].xy[1] == 0.0  # the top of a bar of one run; a missing bar's foot
    box = marks["2/3"].get_window_extent()
    assert box.y1 <= ax.get_window_extent().y1  # head room made for it
    # no zero-length error bar over the single run of (s, b): error bars at (s, a) and (t, a) only
    assert len(errorbar_xs(ax)) == 2 and marks["1/3"].xy[0] not in errorbar_xs(ax)
