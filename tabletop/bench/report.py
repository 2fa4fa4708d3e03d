"""What a sweep reports: ``summary.md`` (means and 95% intervals) and ``plots/*.png`` (matplotlib, Agg).

Per scenario and condition, over the seeds whose run finished (status ``ok``):

* rule F1 (over cells), transition F1 and outcome accuracy (over transitions, CONTRACT 6b, 6c;
  outcome accuracy over the runs that learned a causal law), physics trials, episodes, feedback
  events and wall time: the mean and a Student-t 95% confidence interval of the mean (none for a
  single run), clipped to the metric's range (F1 and accuracy in [0, 1], counts and times >= 0);
* success of the first plan (before learning) and of the final plan (after it, over the runs whose
  goal is reachable): the rate and a Wilson 95% score interval, which stays inside [0, 1] for small
  counts; episodes to goal too is over the runs whose goal is reachable (``_counted``), "unreachable"
  where none is.

Per scenario, each condition's physics trials, physics failures and trials to the rules against the
suite's first condition, paired by seed (``paired_section``).

A value over fewer runs than its group's ok runs says so (``cell_text``: "(k of n)"), a column no run
has a value for is left out, and a metric with one value in every ok run is stated once above the
tables instead of as a column (``identical_metrics``); ``summary.md`` opens with what each condition ran
and what its intervals are (clipped to the metric's range), and closes with a glossary (``GLOSSARY``).

The plots: a learning curve per scenario (the mean over seeds of each condition's
``learning_curve``, with its 95% band), and bars per condition and scenario of rule
F1, transition F1, physics trials and final-plan success (and the costs below), with 95%
intervals as error bars (none where there is none), k/n and "unreachable" marks, and a title that says
when every run has one value. When any run has ``calibration_cells`` (CONTRACT 6d), a reliability diagram
(``reliability.png``): per condition, over its ok runs of every scenario, the probed cells binned into
``RELIABILITY_BINS`` bins of the KB's predicted success rate, each bin drawn at the trial-weighted
means of its predicted and of its probed rates, sized by and annotated with its trials.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from kb.files import atomic_path
from tabletop.summary import METRICS, RunSummary

# Two-sided 95% quantiles of Student's t for 1..30 degrees of freedom.
_T95 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
        2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042)
_Z95 = 1.959964
CURVE_POINTS = 50
_MEANINGS = {f.name: f.metadata["meaning"] for f in fields(RunSummary)}

@dataclass(frozen=True)
class Estimate:
    """A mean (or rate) with its 95% interval; ``low``/``high`` are None for fewer than two values."""

    value: float
    low: float | None
    high: float | None
    n: int

    def text(self, digits: int) -> str:
        if self.n == 0:
            return "-"
        if self.low is None or self.high is None:
            return f"{self.value:.{digits}f}"
        if self.low == self.high:  # no spread at all: a bracket [3.0, 3.0] would read as certainty
            return f"{self.value:.{digits}f} (all {self.n} alike)"
        while digits < 4 and len({f"{v:.{digits}f}" for v in (self.low, self.value, self.high)}) == 1:
            digits += 1  # a spread that rounds away ("1.00 [1.00, 1.00]" of 0.998) gets the digits to show it
        return f"{self.value:.{digits}f} [{self.low:.{digits}f}, {self.high:.{digits}f}]"


def t95(df: int) -> float:
    """The 97.5% quantile of Student's t (table to 30 degrees of freedom, Cornish-Fisher beyond)."""
    if df < 1:
        raise ValueError("df must be at least 1")
    if df <= len(_T95):
        return _T95[df - 1]
    z = _Z95
    return z + (z ** 3 + z) / (4 * df) + (5 * z ** 5 + 16 * z ** 3 + 3 * z) / (96 * df ** 2)


def mean_interval(values: Sequence[float]) -> Estimate:
    """Mean and Student-t 95% confidence interval of the mean."""
    data = np.asarray([v for v in values if v is not None], dtype=float)
    n = len(data)
    if n == 0:
        return Estimate(math.nan, None, None, 0)
    mean = float(data.mean())
    if n == 1:
        return Estimate(mean, None, None, 1)
    if np.ptp(data) == 0:  # every value alike: no spread (the float sum of equal values may still differ)
        return Estimate(mean, mean, mean, n)
    half = t95(n - 1) * float(data.std(ddof=1)) / math.sqrt(n)
    return Estimate(mean, mean - half, mean + half, n)


def paired_change(results: Mapping[Any, Mapping[str, Any]], base: Mapping[Any, Mapping[str, Any]],
                  metric: str) -> tuple[str, float | None]:
    """``change_estimate`` as text (``change_text``) and the relative change (None where there is no
    estimate)."""
    est = change_estimate(results, base, metric)
    return change_text(est, len(results)), None if est is None else est.value


def change_text(est: Estimate | None, runs: int) -> str:
    """A change as a report prints it: "-12% [-30, +6]", "+40% [+10, unbounded]", "-16% (all 5 alike)";
    "(4 paired)" added when fewer seeds paired up than the ``runs`` compared; "-" for no estimate
    (fewer than two seeds pair up, or the baseline's mean is 0)."""
    if est is None:
        return "-"
    paired = f" ({est.n} paired)" if est.n < runs else ""
    if est.low is not None and est.low == est.high:
        return f"{100 * est.value:+.0f}% (all {est.n} alike){paired}"
    low = "unbounded" if est.low is None else f"{100 * est.low:+.0f}"
    high = "unbounded" if est.high is None else f"{100 * est.high:+.0f}"
    bounds = "unbounded" if est.low is None and est.high is None else f"{low}, {high}"
    return f"{100 * est.value:+.0f}% [{bounds}]{paired}"


def change_estimate(results: Mapping[Any, Mapping[str, Any]], base: Mapping[Any, Mapping[str, Any]],
                    metric: str) -> Estimate | None:
    """The relative change of ``metric`` against ``base`` over the seeds (the keys: a seed, or any key that
    pairs two runs) both have it for: the ratio of the two means less one, with Fieller's 95% interval for a
    ratio of paired means (``fieller_ratio``; the bounds None where it is unbounded); ``n`` the seeds that
    pair up. None when fewer than two pair up or base's mean is 0. Every metric compared is a count or a
    share (>= 0), so the lower bound is at most a fall of 100%."""
    seeds = [s for s in results if results[s].get(metric) is not None and base.get(s, {}).get(metric) is not None]
    if len(seeds) < 2:
        return None
    new = [float(results[s][metric]) for s in seeds]
    old = [float(base[s][metric]) for s in seeds]
    if float(np.mean(old)) == 0:
        return None
    ratio, low, high = fieller_ratio(new, old)
    return Estimate(ratio - 1.0, None if low is None else max(0.0, low) - 1.0, None if high is None else high - 1.0,
                    len(seeds))


def fieller_ratio(new: Sequence[float], old: Sequence[float]) -> tuple[float, float | None, float | None]:
    """``mean(new) / mean(old)`` over paired values, with Fieller's 95% interval (Student-t, n - 1 degrees
    of freedom), which carries the uncertainty of both means and their covariance (dividing the interval
    of the mean difference by ``mean(old)`` treats that mean as known: before 2026-12-25 the reports did,
    and scale-6's -32% [-42, -23] reads [-47, -21] this way).

    The interval is the ratios r at which the paired t statistic of ``new - r * old`` stays within the
    t quantile: a r^2 - 2 b r + c <= 0. Where ``mean(old)`` is not clearly away from 0 (a <= 0) it is
    unbounded: above, when the ratio lies beyond the larger root and the smaller is below 0 (the upper
    bound None), else on both sides (both None)."""
    x, y = np.asarray(new, dtype=float), np.asarray(old, dtype=float)
    n = len(x)
    mx, my = float(x.mean()), float(y.mean())
    ratio = mx / my
    scale = max(float(np.abs(x).max()), float(np.abs(y).max()), 1.0)
    if np.all(np.abs(x - ratio * y) <= 1e-12 * scale):
        return ratio, ratio, ratio  # new is ratio x old on every seed: no spread at all
    t2 = t95(n - 1) ** 2
    cov = np.cov(x, y, ddof=1) / n  # variances and covariance of the two means
    a = my * my - t2 * cov[1, 1]
    b = mx * my - t2 * cov[0, 1]
    c = mx * mx - t2 * cov[0, 0]
    disc = b * b - a * c
    if a > 0:  # a bounded interval; the discriminant is >= 0 there but for rounding
        root = math.sqrt(max(disc, 0.0))
        return ratio, min(ratio, (b - root) / a), max(ratio, (b + root) / a)  # ratio inside, despite rounding
    if a < 0 and disc > 0:
        small, large = sorted(((b - math.sqrt(disc)) / a, (b + math.sqrt(disc)) / a))
        if small < 0 <= large <= ratio:
            return ratio, large, None
    return ratio, None, None


GOT_THERE = ("trials_to_rules", "episodes_to_goal")
"""Metrics a run has only when it got there (the final rules, a goal reached reliably): none is "never"."""


def interval_cell(values: Sequence[float | None], digits: int = 1, field: str | None = None) -> str:
    """Mean [95% interval] of the values present, noting how many are None; with ``field``, the interval
    clipped to that metric's range, as ``summary.md``'s are (``clipped``), and for a metric a run has only
    when it got there (``GOT_THERE``) the runs that did, "(k of n)", or "never (0 of n)"."""
    present = [float(v) for v in values if v is not None]
    got_there = field in GOT_THERE
    if not present:
        return f"never (0 of {len(values)})" if got_there and values else "-"
    missing = ""
    if len(present) < len(values):
        missing = f" ({len(present)} of {len(values)})" if got_there else f" ({len(values) - len(present)} none)"
    est = mean_interval(present)
    return (clipped(est, field) if field else est).text(digits) + missing


def rate_interval(flags: Sequence[bool]) -> Estimate:
    """Success rate and Wilson score 95% interval."""
    data = [bool(f) for f in flags if f is not None]
    n = len(data)
    if n == 0:
        return Estimate(math.nan, None, None, 0)
    p = sum(data) / n
    if n == 1:
        return Estimate(p, None, None, 1)
    z = _Z95
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return Estimate(p, min(p, max(0.0, centre - half)), max(p, min(1.0, centre + half)), n)  # p inside, despite rounding


# shares in [0, 1]; every other metric is a count or a duration: >= 0
_RANGE = {name: (0.0, 1.0) for name in ("rule_precision", "rule_recall", "rule_f1", "transition_precision",
                                        "transition_recall", "transition_f1", "outcome_accuracy")}


def estimate(records: Sequence[dict[str, Any]], field: str, kind: str) -> Estimate:
    """The metric over the runs it counts (``_counted``: the ok ones, and for the final plan's success and
    episodes to goal those whose goal is reachable); a mean's interval is clipped to the metric's range
    (F1 in [0, 1], else >= 0)."""
    values = [r.get(field) for r in _counted(records, field)]
    if kind == "rate":
        return rate_interval(values)
    return clipped(mean_interval(values), field)


def clipped(est: Estimate, field: str) -> Estimate:
    """A mean's interval clipped to the metric's range (F1 and accuracy in [0, 1], else >= 0)."""
    if est.low is None or est.high is None:
        return est
    low, high = _RANGE.get(field, (0.0, math.inf))
    return Estimate(est.value, max(low, est.low), min(high, est.high), est.n)


REACHABLE_ONLY = ("final_plan_succeeded", "episodes_to_goal")
"""Metrics about reaching the goal: a run whose goal is unreachable (``goal_reachable`` false) has no plan
to succeed and no goal to reach, so it is no failure of them; its cells read "unreachable"."""


def _counted(records: Sequence[dict[str, Any]], field: str) -> list[dict[str, Any]]:
    """The runs a metric is taken over: the ok ones, less those whose goal is unreachable for a metric of
    ``REACHABLE_ONLY`` (a run that reached the goal in training all the same keeps its episodes to goal:
    a value is never hidden)."""
    ok = [r for r in records if r.get("status") == "ok"]
    if field not in REACHABLE_ONLY:
        return ok
    return [r for r in ok if r.get("goal_reachable") is not False
            or (field != "final_plan_succeeded" and r.get(field) is not None)]


def cell_text(records: Sequence[dict[str, Any]], field: str, kind: str, digits: int) -> str:
    """A report cell: the estimate, with how many runs it is over when some ok runs have no value
    ("149.0 (1 of 3)": trials to rules and episodes to goal count the runs that got there), and
    "unreachable" for the final plan and episodes to goal where no run's goal could be reached."""
    ok = [r for r in records if r.get("status") == "ok"]
    counted = _counted(records, field)
    if ok and not counted:
        return "unreachable"
    est = estimate(records, field, kind)
    if est.n == 0 and counted and field in GOT_THERE:
        return f"never (0 of {len(counted)})"
    text = est.text(digits)
    return f"{text} ({est.n} of {len(counted)})" if 0 < est.n < len(counted) else text


def groups(records: Sequence[dict[str, Any]]) -> dict[tuple[str, str], list[dict[str, Any]]]:
    """Records by (scenario, condition name), in the order they first appear."""
    out: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for record in records:
        out.setdefault((record["scenario"], record["condition"]["name"]), []).append(record)
    return out


def run_files(rerun: str) -> str:
    """The files each run folder holds (its recording only with ``--rerun save``)."""
    return ", ".join(["summary.json", "learned.lp", *(["run.rrd"] if rerun == "save" else []), "learning_curve.png"])


def summary_markdown(records: Sequence[dict[str, Any]], *, suite: str, planned: int, out: Path,
                     rerun: str = "save") -> str:
    """``summary.md``: one row per scenario and condition, one per condition over all scenarios, failures."""
    ok = sum(r["status"] == "ok" for r in records)
    lines = [f"# Benchmark `{suite}`", "",
             (f"{len(records)} of {planned} planned runs recorded: {ok} ok, {len(records) - ok} failed. "
              "Values are means (rates for plan success) with 95% intervals in brackets: Student-t for means, "
              "Wilson for rates; over the runs with status ok. Intervals are clipped to the metric's range (shares "
              "and rates within [0, 1], counts and times >= 0, a change against the baseline >= -100%), so a bound "
              "of exactly 0, 1 or -100% may be a clipped one. \"(all n alike)\": all n runs have the same value, "
              "so there is no spread to give an interval. \"(k of n)\": only k of the n runs have a value "
              "(trials to rules and episodes to goal: those that got there; outcome accuracy: those that "
              "learned a causal law). The first plan runs before any learning, on the scenario's incomplete "
              "KB, so it is expected to fail; the final plan and episodes to goal are counted over the runs whose goal "
              "is reachable (\"unreachable\" where none is). "
              "Columns without a value in any run are left out."), ""]
    by_condition: dict[str, list[dict[str, Any]]] = {}
    for record in records:
        by_condition.setdefault(record["condition"]["name"], []).append(record)
    lines += ["## Conditions", ""] + [f"- `{name}`: {describe_condition(rs)}" for name, rs in by_condition.items()]
    shown = [m for m in METRICS if any(r.get(m[0]) is not None for r in records if r.get("status") == "ok")]
    same = identical_metrics(records, shown)
    columns = [m for m in shown if m[0] not in same]
    lines += ["", "## Per scenario and condition", ""]
    if same:
        lines += [f"Identical in every one of the {ok} ok runs, so no column below: {', '.join(same.values())}.", ""]
    header = ["scenario", "condition", "runs ok"] + [title for _, title, _ in columns]
    lines += _table(header, [[scenario, condition, f"{_ok(rs)}/{len(rs)}", *_cells(rs, columns)]
                             for (scenario, condition), rs in groups(records).items()])
    lines += paired_section(records)
    lines += ["", "## Per condition, over all scenarios", "",
              ("Every ok run of every scenario pooled as one sample: the intervals hold the spread between "
               "scenarios too, and a value over fewer runs (\"k of n\") may come from other scenarios in each "
               "condition. Compare conditions within a scenario, above."
               + (" The metrics identical in every run are listed above." if same else "")), ""]
    lines += _table(["condition", "runs ok"] + [title for _, title, _ in columns],
                    [[name, f"{_ok(rs)}/{len(rs)}", *_cells(rs, columns)] for name, rs in by_condition.items()])
    lines += glossary(shown)
    failed = [r for r in records if r["status"] != "ok"]
    if failed:
        lines += ["", "## Failed runs", ""]
        lines += _table(["run id", "error"], [[r["run_id"], (r.get("error") or "").replace("|", "\\|")]
                                              for r in failed])
    lines += ["", (f"Every run's files ({run_files(rerun)}) are in "
                   f"`{out / 'runs'}/<run id>/`; every record is in `{out / 'results.jsonl'}` and "
                   f"`{out / 'results.parquet'}`."), ""]
    return "\n".join(lines)


GLOSSARY = {
    "rule_f1": "the final KB's rules against the probed truth: F1 over the attribute cells they forbid "
               "(higher is better)",
    "transition_f1": "the final KB's rules against the probed transitions, each put in its state (CONTRACT 6b): "
                     "F1 (higher is better)",
    "outcome_accuracy": "share of the probed transitions whose outcome the learned causal laws predict "
                        "(CONTRACT 6c), over the runs that learned one (higher is better)",
    "first_plan_succeeded": "the ASP planner's first plan, made before any learning on the scenario's incomplete "
                            "KB, succeeded in MuJoCo (a baseline: expected to fail)",
    "final_plan_succeeded": "the ASP planner's last plan, from the final KB, succeeded in MuJoCo; over the runs "
                            "whose goal is reachable (higher is better)",
    "physics_trials": "puts executed in MuJoCo during the run, by learning and by the plans executed (the "
                      "scoring probe's apart; lower is better)",
    "physics_failures": "of the physics trials, the puts that failed in MuJoCo (blocks dropped; lower is better)",
    "trials_to_rules": "physics trials until the learned rules first reached the run's final rule F1; over the "
                       "runs that got there (lower is better)",
    "episodes_to_goal": "Q-learning episodes on the scenario's own scene (first learning phase) until the goal "
                        "was reached 10 episodes in a row; over the runs that got there, of those whose goal is "
                        "reachable (lower is better)",
    "calibration_error": "trial-weighted mean |KB's success rate - probed rate| over the probe's uncertain cells "
                         "(CONTRACT 6d; lower is better)",
    "transition_calibration_error": "trial-weighted mean |KB's success rate - probed rate| over the probed "
                                    "transitions neither always nor never succeeding (CONTRACT 6b); with the "
                                    "default 2 probe trials (a third on a tie) such a transition reads 1/3 or "
                                    "2/3, so it is coarse (lower is better)",
    "episodes": "Q-learning episodes over every scene (the scenario's and its variations) and every "
                "learn-revise-replan round (a cost: lower is cheaper)",
    "feedback_signals": "trainer feedback events the learner used (a cost to the trainer: lower is cheaper)",
    "wall_time_s": "seconds of the closed loop, the scoring probe apart (lower is better)",
}
"""Per report column: what it counts and which direction is better, for ``summary.md``'s glossary."""


def glossary(metrics: Sequence[tuple[str, str, str]]) -> list[str]:
    """The glossary under the tables, one line per metric the report shows (in its columns or its line of
    identical ones): a column's title alone does not say what it counts nor whether lower is better. A
    metric without an entry in ``GLOSSARY`` gets its field's meaning from ``RunSummary``."""
    lines = ["", "## What the columns count", ""]
    return lines + [f"- {title}: {GLOSSARY.get(field) or _MEANINGS[field]}" for field, title, _ in metrics]


def identical_metrics(records: Sequence[dict[str, Any]],
                      metrics: Sequence[tuple[str, str, str]] = METRICS) -> dict[str, str]:
    """The metrics with one and the same value in every ok run of the sweep (two runs at least), each as
    ``summary.md``'s line of them prints it ("rule F1 1.00"): a column of them repeats that value on every
    row and tells no scenario or condition apart, so the report states it once. A metric stays a column
    when it differs anywhere: a run without a value (None: "never") differs from one with a value, and a
    metric some run is not counted for (``_counted``: "unreachable") keeps its column to say so."""
    ok = [r for r in records if r.get("status") == "ok"]
    if len(ok) < 2:
        return {}
    same: dict[str, str] = {}
    for field, title, kind in metrics:
        first = ok[0].get(field)
        if first is None or any(r.get(field) != first for r in ok) or len(_counted(ok, field)) < len(ok):
            continue
        digits = DIGITS.get(field, 1)
        same[field] = (f"{title} {float(first):.{digits}f} ({len(ok) if first else 0} of {len(ok)})" if kind == "rate"
                       else f"{title} {float(first):.{digits}f}")
    return same


PAIRED = (("physics_trials", "physics trials"), ("physics_failures", "physics failures"),
          ("trials_to_rules", "trials to rules"))
"""The costs ``summary.md`` compares between conditions, seed by seed."""


def paired_section(records: Sequence[dict[str, Any]]) -> list[str]:
    """Per scenario, each condition against the suite's first, paired by seed (``paired_change``: the ratio
    of the means less one, Fieller's 95% interval); nothing with one condition."""
    grouped = groups(records)
    conditions = list(dict.fromkeys(c for _, c in grouped))
    if len(conditions) < 2:
        return []
    first = conditions[0]
    rows = []
    for (scenario, condition), runs in grouped.items():
        base = grouped.get((scenario, first))
        if condition == first or not base:
            continue
        by_seed = {r["seed"]: r for r in runs if r.get("status") == "ok"}
        base_by_seed = {r["seed"]: r for r in base if r.get("status") == "ok"}
        rows.append([scenario, condition, *(paired_change(by_seed, base_by_seed, field)[0] for field, _ in PAIRED)])
    return ["", f"## Against `{first}`, seed by seed", "",
            (f"Per scenario, the change of each condition's mean against `{first}`'s (the suite's first condition) "
             "over the seeds both ran: the ratio of the means less one, with Fieller's 95% interval for a ratio of "
             "paired means, its lower bound clipped at -100%; \"(all n alike)\": the ratio is the same on all n "
             "seeds; \"unbounded\" where the baseline's mean is not clear of 0, \"-\" with fewer than two seeds "
             "to pair or a baseline mean of 0. Each is a cost: lower is better."), "",
            *_table(["scenario", "condition", *(title for _, title in PAIRED)], rows)]


def _ok(records: Sequence[dict[str, Any]]) -> int:
    return sum(r["status"] == "ok" for r in records)


DIGITS = {"rule_f1": 2, "transition_f1": 2, "outcome_accuracy": 2, "calibration_error": 3,
          "transition_calibration_error": 3, "first_plan_succeeded": 2, "final_plan_succeeded": 2}
"""Digits of a report column (1 for the others)."""


def _cells(records: Sequence[dict[str, Any]], metrics: Sequence[tuple[str, str, str]] = METRICS) -> list[str]:
    return [cell_text(records, field, kind, DIGITS.get(field, 1)) for field, _, kind in metrics]


def describe_condition(records: Sequence[dict[str, Any]]) -> str:
    """What a condition ran, for a reader: its combiner, the trainer that took part (as the runs report
    it: a combiner that uses feedback gets the ``non-expert`` preset unless one is named) and the
    choices it makes beyond the defaults."""
    condition = records[0]["condition"]
    combiners = sorted({str(r.get("combiner") or condition.get("combiner")) for r in records})
    trainers = sorted({str(r["trainer"]) for r in records if r.get("status") == "ok" and r.get("trainer")})
    parts = [f"combiner {', '.join(combiners)}", f"trainer {', '.join(trainers)}" if trainers else "no trainer"]
    for key in ("physics", "learn", "learner", "rule_source", "rule_language", "physics_budget", "success_rates"):
        if condition.get(key) not in (None, "cached"):
            parts.append(f"{key} {condition[key]}")
    for key in ("learning", "trainer_params", "combiner_params"):
        if condition.get(key):
            parts.append(f"{key} " + ", ".join(f"{k}={v}" for k, v in sorted(condition[key].items())))
    if condition.get("plugins"):  # a researcher's own pieces, by the names the suite gives them
        parts.append("plugins " + ", ".join(f"{k}={v}" for k, v in sorted(condition["plugins"].items())))
    if isinstance(condition.get("kb"), dict):
        parts.append("kb " + ", ".join(condition["kb"].get("files", [])))
    return "; ".join(parts)


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return lines


BAR_PLOTS: tuple[tuple[str, str, str], ...] = (
    ("rule_f1", "rule F1", "mean"), ("transition_f1", "transition F1", "mean"),
    ("physics_trials", "physics trials", "mean"),
    ("final_plan_succeeded", "final plan success rate", "rate"),
    # what a robot's owner pays: trials until the rules, blocks dropped, episodes until the goal holds
    ("trials_to_rules", "physics trials to the rules", "mean"), ("physics_failures", "physics failures", "mean"),
    ("episodes_to_goal", "episodes until the goal is reached reliably", "mean"),
)


def write_plots(records: Sequence[dict[str, Any]], folder: Path) -> list[Path]:
    """Learning curves per scenario and bar charts per condition; returns the files written."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    grouped = groups(records)
    scenarios = list(dict.fromkeys(s for s, _ in grouped))
    conditions = list(dict.fromkeys(c for _, c in grouped))
    colors = {c: plt.get_cmap("tab10" if len(conditions) <= 10 else "tab20")(i % 20)
              for i, c in enumerate(conditions)}
    sheet = _Sheet(plt, grouped, scenarios, conditions, colors)
    written = [path for scenario in scenarios
               if (path := sheet.curves(scenario, folder / f"learning_curve_{_slug(scenario)}.png")) is not None]
    written += [sheet.bars(field, title, kind, folder / f"{field}.png") for field, title, kind in BAR_PLOTS]
    bins = {condition: reliability_bins([r for s in scenarios for r in grouped.get((s, condition), [])])
            for condition in conditions}
    if any(bins.values()):
        written.append(_reliability_plot(plt, bins, colors, folder / "reliability.png"))
    return written


@dataclass(frozen=True)
class _Sheet:
    """What every figure of a sweep shares: the runs by (scenario, condition), their order, and a colour
    per condition."""

    plt: Any
    grouped: dict[tuple[str, str], list[dict[str, Any]]]
    scenarios: list[str]
    conditions: list[str]
    colors: dict[str, Any]

    def curves(self, scenario: str, path: Path) -> Path | None:
        """The scenario's learning curve per condition: the mean over seeds with its 95% band; None when no
        run has a curve."""
        fig, ax = self.plt.subplots(figsize=(7, 4), dpi=100)
        drawn: dict[str, np.ndarray] = {}  # condition -> its mean curve, so identical curves are named so
        for condition in self.conditions:
            runs = [r for r in self.grouped.get((scenario, condition), []) if r["status"] == "ok"]
            curves = [np.asarray(r["learning_curve"], dtype=float) for r in runs if r.get("learning_curve")]
            if not curves:
                continue
            grid = np.linspace(0.0, 1.0, CURVE_POINTS)
            resampled = np.stack([np.interp(grid, np.linspace(0.0, 1.0, len(c)), c) if len(c) > 1
                                  else np.full(CURVE_POINTS, c[0]) for c in curves])
            x = grid * float(np.median([r.get("learning_curve_episodes") or r.get("episodes") or 0 for r in runs]))
            mean = resampled.mean(axis=0)
            same = next((c for c, other in drawn.items() if np.array_equal(other, mean)), None)
            label = f"{condition} (n={len(curves)})" + (f", the same as {same}" if same else "")
            ax.plot(x, mean, color=self.colors[condition], lw=1.6, label=label, ls="--" if same else "-")
            if len(curves) > 1:
                half = t95(len(curves) - 1) * resampled.std(axis=0, ddof=1) / math.sqrt(len(curves))
                ax.fill_between(x, mean - half, mean + half, color=self.colors[condition], alpha=0.2, lw=0)
            drawn[condition] = mean
        if not drawn:
            self.plt.close(fig)
            return None
        ax.set_xlabel("episode (the scenario's own scene, first learning phase)")
        ax.set_ylabel("env reward per episode")  # short: a longer label was cut off at the top
        ax.set_title(f"learning curves: {scenario}, mean and 95% band over seeds\n"
                     "the environment's reward (without the trainer's H), at most 50 chunk means a run",
                     fontsize=9)
        ax.legend(fontsize=7, loc="lower right")
        return self._done(fig, path)

    def bars(self, field: str, title: str, kind: str, path: Path) -> Path:
        """Bars per scenario and condition with 95% intervals as error bars, none where there is no interval
        (one run, or all alike: a zero-length bar with caps reads as a very tight interval). A bar over fewer
        runs than its group's is marked k/n above its interval, a missing bar says why at its foot
        (``_Mark``); a metric with one value in every run says so in the title, as its bars compare nothing."""
        scenarios, conditions = self.scenarios, self.conditions
        fig, ax = self.plt.subplots(figsize=(max(6.0, 1.2 * len(scenarios) * max(1, len(conditions)) / 3) + 1.6, 4),
                                    dpi=100)
        width = 0.8 / max(1, len(conditions))
        marks: list[_Mark] = []
        for j, condition in enumerate(conditions):
            bars, errors = [], []  # (x, height); (x, value, below, above)
            for i, scenario in enumerate(scenarios):
                x = i - 0.4 + width * (j + 0.5)
                records_here = self.grouped.get((scenario, condition), [])
                est, mark = self._bar(records_here, field, kind, x)
                if mark is not None:
                    marks.append(mark)
                if est.n == 0:
                    continue
                bars.append((x, est.value))
                if est.low is not None and est.high is not None and est.high > est.low:
                    errors.append((x, est.value, max(0.0, est.value - est.low), max(0.0, est.high - est.value)))
            if bars:
                xs, heights = zip(*bars)
                ax.bar(xs, heights, width=width, color=self.colors[condition], label=condition)
            if errors:
                xs, ys, below, above = zip(*errors)
                ax.errorbar(xs, ys, yerr=[below, above], fmt="none", ecolor="black", elinewidth=1, capsize=2)
        _draw_marks(ax, marks)
        ax.set_xticks(range(len(scenarios)), scenarios, rotation=20, ha="right", fontsize=8)
        ax.set_xlim(-0.5, len(scenarios) - 0.5)  # every slot, so a mark beside the last bar is drawn too
        ax.set_ylabel(title)
        ax.set_title(f"{title} per condition " + self._caption(field, kind, marks), fontsize=10)
        if ax.get_legend_handles_labels()[0]:  # no bar at all (every run failed): no legend, and no warning
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
        return self._done(fig, path)

    @staticmethod
    def _bar(records: Sequence[dict[str, Any]], field: str, kind: str, x: float) -> tuple[Estimate, _Mark | None]:
        """A bar's estimate, and the mark it needs: "unreachable" or "0/n" at the foot of a missing bar (a
        missing bar is no zero), "k/n" above one over fewer runs than its group counts."""
        counted = len(_counted(records, field))
        est = estimate(records, field, kind)
        if not counted:
            return est, _Mark(x, 0.0, "unreachable", foot=True) if _ok(records) else None
        if est.n == counted:
            return est, None
        top = est.high if est.high is not None else est.value
        return est, _Mark(x, 0.0 if est.n == 0 else top, f"{est.n}/{counted}", foot=est.n == 0)

    def _caption(self, field: str, kind: str, marks: Sequence[_Mark]) -> str:
        """The title's parenthesis: the intervals and marks drawn, or the one value every run has (its
        bars all alike, with no interval to draw)."""
        counted = [r for runs in self.grouped.values() for r in _counted(runs, field)]
        values = [r.get(field) for r in counted]
        if len(values) >= 2 and values[0] is not None and all(v == values[0] for v in values):
            some_unreachable = len(counted) < sum(_ok(runs) for runs in self.grouped.values())
            where = "wherever the goal is reachable" if some_unreachable else "in every run"
            digits = DIGITS.get(field, 1) if kind == "mean" else 2
            wilson = "; Wilson 95% intervals" if kind == "rate" else ""  # a rate's interval has width all the same
            return f"({float(values[0]):.{digits}f} {where}{wilson})"
        return "(95% intervals)" + ("; k/n: over k of n runs" if any("/" in m.text for m in marks) else "")

    def _done(self, fig: Any, path: Path) -> Path:
        fig.tight_layout()
        _save(fig, path)
        self.plt.close(fig)
        return path


@dataclass(frozen=True)
class _Mark:
    """Text on a bar plot: at ``(x, y)`` in data units, above a bar's interval, or at its foot (``foot``) for
    a missing bar, where "unreachable" runs upwards."""

    x: float
    y: float
    text: str
    foot: bool = False


def _draw_marks(ax: Any, marks: Sequence[_Mark]) -> None:
    """The marks, 8 pt and black so they read on any bar: above a bar's interval (not on the bar, where an
    error bar covers them) with head room made for them, or at a missing bar's foot."""
    for mark in marks:
        ax.annotate(mark.text, (mark.x, mark.y), xytext=(0, 3), textcoords="offset points", ha="center",
                    va="bottom", fontsize=8, color="black", rotation=90 if len(mark.text) > 5 else 0)
    above = [m.y for m in marks if not m.foot]
    if above:
        low, high = ax.get_ylim()
        ax.set_ylim(low, max(high, max(above) + 0.12 * (high - low)))


RELIABILITY_BINS = 10


def reliability_bins(records: Sequence[dict[str, Any]],
                     n_bins: int = RELIABILITY_BINS) -> list[tuple[float, float, int]]:
    """The ok runs' ``calibration_cells`` pooled into ``n_bins`` equal bins of the predicted rate (0..1, the
    last bin closed): ``(mean predicted, mean probed, trials)`` per non-empty bin in bin order, the means
    weighted by trials."""
    sums = [[0.0, 0.0, 0] for _ in range(n_bins)]
    for record in records:
        if record.get("status") != "ok":
            continue
        for predicted, probed, trials in record.get("calibration_cells") or ():
            if not trials or trials <= 0:
                continue
            acc = sums[min(n_bins - 1, max(0, int(float(predicted) * n_bins)))]
            acc[0] += trials * float(predicted)
            acc[1] += trials * float(probed)
            acc[2] += int(trials)
    return [(x / n, y / n, n) for x, y, n in sums if n]


def _reliability_plot(plt: Any, bins: dict[str, list[tuple[float, float, int]]], colors: dict[str, Any],
                      path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(5.5, 5.5), dpi=100)
    ax.plot([0.0, 1.0], [0.0, 1.0], ls="--", color="grey", lw=1, label="perfect calibration")
    largest = max(n for points in bins.values() for _, _, n in points)
    for condition, points in bins.items():
        if not points:
            continue
        xs, ys, ns = zip(*points)
        ax.plot(xs, ys, color=colors[condition], lw=1, alpha=0.6)
        ax.scatter(xs, ys, s=[20 + 180 * n / largest for n in ns], color=colors[condition], zorder=3,
                   label=f"{condition} ({sum(ns)} trials)")
        for x, y, n in points:
            ax.annotate(str(n), (x, y), textcoords="offset points", xytext=(5, 4), fontsize=6,
                        color=colors[condition])
    ax.set_xlim(-0.02, 1.02)
    ax.set_ylim(-0.02, 1.02)
    ax.set_aspect("equal")
    ax.set_xlabel(f"predicted success rate (the KB's; {RELIABILITY_BINS} bins)")
    ax.set_ylabel("probed success rate (trial-weighted mean of the bin)")
    ax.set_title("Reliability diagram (calibration, CONTRACT 6d)")
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
    return path


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def _save(fig: Any, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return path
