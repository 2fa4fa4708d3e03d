"""Uncertain outcomes (issue 16): does the success-rate learner plan for reliability, and are its rates right?

For each condition (``--conditions``) and run seed (``--seeds``) on a scenario with stochastic
physics (``--scenario``, default ``noisy-towers``), one closed-loop run in this process
(``tabletop.closed_loop.run_scene``, ``rerun = "off"``, scored against a probe of ``--probe-trials``
trials per cell, finer than the run default of 2; for calibration the cells and transitions that
probe finds neither always nor never succeeding, the only ones CONTRACT 6d reads, are tried again,
``--refine-trials`` in all, so calibration is measured against rates that are worth comparing with):

* ``rates``: ``[learning] success_rates = "on"``: ``p_success`` rules (CONTRACT 2d), planning for
  reliability, rate trials, execution monitoring;
* ``majority``: ``success_rates = "off"``: the majority-vote learner (a put is allowed or forbidden);
* ``survey``: as ``rates``, with ``survey_trials`` (``--survey-trials``, default 6000) physics trials of
  puts anywhere in the attribute space where the rates are least known (``learner.survey``), whose
  rates a tree over the put's literals learns (``rate_model = "auto"``, ``learner.rate_tree``): the
  price of knowing the rates of puts the goal never needs, which calibration reads.

Then the run's ``final_plan`` is executed ``--executions`` times from the initial state in the
scenario's own seeded stochastic physics (``[physics]``: jitter, friction and mass drawn anew at
every reset), each execution in a fresh simulator with its own seed derived from the run seed
(``probe_noise.plan_rate`` with one trial). The execution seeds do not depend on the condition, so
the conditions' plans (and the scenario's ``first_plan``, a reference row) meet the same physics:
the comparison is paired. "with monitoring" executes the final plan again under the same seeds,
replanning from the observed state after a failed put whose success rate in the run's final KB
(the known rules that survived plus the learned ones) is under 100, at most ``[learning] replans``
times per execution, as the loop does (``learner.loop.ClosedLoop._execute``; the loop replans only
with success rates on, so the majority rows equal their plain ones). The goal counts when it holds
at the end.

``--deterministic`` scenes are run with ``success_rates = "auto"`` and ``"off"`` per seed (at the run
default of probe trials): on a scene whose physics does not vary, auto must change nothing, so their
summaries must agree on learned_rules, physics_trials, final_plan and rule_f1.

Printed: a table per run (final plan, successes / executions with a Wilson 95% interval, with
monitoring, calibration_error, rule_f1, physics trials and failures, rate trials, learned
``p_success`` rules, loop seconds), the learned rules per run, per condition the median and pooled
success rate and the median calibration error, the deterministic check, then one line per target
of the issue: "Calibration error at most 0.05 on noisy-towers; the final plan succeeds in at least
90% of 50 seeded executions, against the majority-vote learner's plan on the same scene; the
deterministic scenes keep their results". Under the calibration verdict, the probe's own noise: the
error a learner that knew the true rates would expect against a probe of that many trials per cell
(the binomial spread of the probed rates; about 0.06 at 20 trials on noisy-towers, too coarse for the
0.05 target, hence the refined puts: about 0.02 at 200). With the ``survey`` condition, one line
more: the calibration target as the survey meets it, with its physics trials beside the rates
condition's.

The scoring probe is cached per process and keyed by (scene, trials, seed): every run seed probes
once (about 30 s at 20 trials per cell on noisy-towers, and as long again for the refined probes,
whose first passes are the same), shared by the conditions of that seed, which run in one worker. A
default run takes about 6 minutes on 2 cores (``--jobs 2``; 328 s measured with 4,000 survey trials).

    .venv/bin/python benchmarks/bench_noise.py [--scenario noisy-towers] [--seeds 0,1,2]
        [--executions 50] [--probe-trials 20] [--refine-trials 200] [--survey-trials 6000]
        [--conditions rates,majority,survey]
        [--deterministic seed-triangle] [--jobs 2] [--time-cap-s 1800] [--quick]
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the sibling scripts, also when imported
from probe_noise import plan_rate  # a sibling script: executes a plan in the scene's physics

# condition: its [learning] success_rates and the other [learning] choices it makes (``survey``'s
# survey_trials come from --survey-trials)
CONDITIONS: dict[str, tuple[str, dict]] = {"rates": ("on", {}), "majority": ("off", {}), "survey": ("on", {})}
REFERENCE = "first plan"  # the scenario's first_plan, executed under the same seeds
TARGET_PLAN = 0.90         # the final plan succeeds in at least 90% of the executions
TARGET_CALIBRATION = 0.05  # calibration error at most 0.05
AGREE = ("learned_rules", "physics_trials", "final_plan", "rule_f1")  # what a deterministic scene keeps
EXECUTION_TAG = 16  # issue 16: mixed into the execution seeds, apart from the loop's own streams
QUICK = {"seeds": "0", "executions": 10, "probe_trials": 2, "refine_trials": 0, "survey_trials": 200}
DEFAULTS = {"seeds": "0,1,2", "executions": 50, "probe_trials": 20, "refine_trials": 200, "survey_trials": 6000}


class BadOption(Exception):
    pass


@dataclass
class Row:
    """One executed plan: a condition's final plan, or the scenario's first plan (the reference)."""

    condition: str
    seed: int
    plan: list[str] | None
    successes: int = 0
    executions: int = 0
    monitored: int | None = None    # goal reached with replanning (None: not executed so)
    replans_used: int = 0           # replans over the monitored executions
    monitored_by: str = ""          # the reference row: the condition whose final KB monitored it
    alternatives: list = field(default_factory=list)  # (shortest plan the KB allows, successes) for each
    summary: dict = field(default_factory=dict)  # the run's summary.json fields (none for the reference)
    error: str = ""

    @property
    def rate(self) -> float | None:
        return self.successes / self.executions if self.executions else None


# -- executions ----------------------------------------------------------------------------------

def execution_seeds(seed: int, n: int) -> list[int]:
    """The seeds of the ``n`` executions of a run seed: the same for every condition (paired)."""
    return [int(np.random.SeedSequence((EXECUTION_TAG, seed, k)).generate_state(1)[0]) for k in range(n)]


def parse_plan(plan: list[str]):
    from kb.types import Action

    return [Action.parse(a) for a in plan]


def execute(scene, plan: list[str], seeds: list[int]) -> int:
    """How many of the executions of ``plan`` from the initial state, one per seed, succeed."""
    actions = parse_plan(plan)
    return sum(plan_rate(scene, actions, 1, s)[0] for s in seeds)


def execute_monitored(scene, plan: list[str], kb, replans: int, seed: int) -> tuple[bool, int]:
    """One execution of ``plan`` with execution monitoring: (goal reached, replans used).

    The simulator is made and reset as ``probe_noise.plan_rate`` does, so up to the first failure the
    execution is the plain one of the same seed. After a failed put (no fault) the robot replans as the
    loop does (``learner.monitoring.replan_after_failure``: only a failure the KB expected), at most
    ``replans`` times."""
    from kb.types import put_error
    from learner.monitoring import replan_after_failure
    from tabletop.sim.params import physics_params
    from tabletop.sim.simulator import Simulator

    p = physics_params(scene.params.get("physics"), scene.source)
    sim = Simulator(scene, seed=seed, jitter=p.jitter, settle_cap_s=p.settle_cap_s, early_settle=p.early_settle)
    state = sim.reset()
    todo, left, used = parse_plan(plan), replans, 0
    while todo:
        action = todo.pop(0)
        if put_error(state, action) is not None or not sim.possible(action):
            return False, used  # the plan does not fit the observed state
        outcome = sim.execute(action)
        if not outcome.succeeded:
            if left <= 0 or outcome.fault:
                return False, used
            rest, _fault = replan_after_failure(kb, state, action, outcome.state_after, scene.goal)
            if rest is None:
                return False, used
            left, used, todo = left - 1, used + 1, rest
        state = outcome.state_after
    return scene.goal.satisfied(state), used


# -- runs ----------------------------------------------------------------------------------------

SUMMARY_KEYS = ("final_plan", "calibration_error", "transition_calibration_error", "calibration_cells",
                "transition_calibration_cells", "rule_f1", "physics_trials",
                "physics_failures", "rate_trials", "survey_trials", "replans", "success_rates", "learned_rules", "wall_time_s",
                "probe_time_s", "first_plan", "first_plan_succeeded", "final_plan_succeeded")


def load(scenario: str):
    import tabletop

    return tabletop.load(scenario)


def run_seed(task: tuple[str, int, tuple[str, ...], int, int, int, int]) -> list[Row]:
    """The conditions' runs of one seed, their final plans executed, and the first-plan reference row."""
    from kb.knowledge_base import KnowledgeBase
    from tabletop.closed_loop import run_scene
    from tabletop.settings import RunOptions, resolve

    scenario, seed, conditions, executions, probe_trials, refine_trials, survey_trials = task
    scene = load(scenario)
    seeds = execution_seeds(seed, executions)
    rows = []
    if scene.first_plan is not None:
        plan = [str(a) for a in scene.first_plan]
        rows.append(Row(REFERENCE, seed, plan, execute(scene, plan, seeds), executions))
    for condition in conditions:
        success_rates, params = CONDITIONS[condition]
        if condition == "survey":
            params = {**params, "survey_trials": survey_trials}
        settings = resolve(scene, RunOptions(seed=seed, success_rates=success_rates, learning_params=params,
                                             probe_trials=probe_trials, rerun="off"))
        result = run_scene(scene, settings)
        summary = {k: result.summary.get(k) for k in SUMMARY_KEYS}
        if refine_trials > probe_trials:  # calibration against the probes with their uncertain puts refined
            (summary["calibration_error"], summary["calibration_cells"], summary["transition_calibration_error"],
             summary["transition_calibration_cells"]) = refined_calibration(
                scene, list(result.loop.final_known) + list(result.learned_rules), probe_trials, refine_trials, seed)
        plan = summary["final_plan"]
        row = Row(condition, seed, plan, summary=summary)
        if plan is None:
            row.error = "no final plan"
            rows.append(row)
            continue
        row.successes, row.executions = execute(scene, plan, seeds), executions
        kb = KnowledgeBase(scene.blocks, list(result.loop.final_known) + list(result.learned_rules))
        replans = settings.config.replans if settings.config.success_rates == "on" else 0
        row.monitored, row.replans_used = monitored(scene, plan, kb, replans, seeds)
        row.alternatives = [(p, p == plan and row.successes or execute(scene, p, seeds))
                            for p in shortest_plans(scene, kb)]
        if replans and rows and rows[0].condition == REFERENCE and rows[0].monitored is None:
            # the first plan too, monitored with the first KB that replans: what monitoring does on its own
            rows[0].monitored, rows[0].replans_used = monitored(scene, rows[0].plan, kb, replans, seeds)
            rows[0].monitored_by = condition
        rows.append(row)
    return rows


def refined_calibration(scene, rules, probe_trials: int, refine_trials: int, seed: int) -> tuple:
    """CONTRACT 6d's error and cells, over the cells and over the transitions, against the run's scoring
    probes of the same seed whose uncertain puts were tried again, ``refine_trials`` in all
    (``refine`` of ``tabletop.probe.probe`` and ``tabletop.transition_probe.probe_transitions``; cached
    per process)."""
    from tabletop.calibration import calibration, transition_calibration
    from tabletop.closed_loop import probe_truth, transition_truth

    cells = calibration(rules, probe_truth(scene, probe_trials, seed, refine_trials))
    transitions = transition_calibration(rules, transition_truth(scene, probe_trials, seed, refine_trials))
    return (*cells, *transitions)


def shortest_plans(scene, kb) -> list[list[str]]:
    """Every shortest plan the KB allows (``learner.uncertainty.goal_plans``): what a KB without success
    rates cannot tell apart (its planner returns one of them, by the solver's order)."""
    from learner.uncertainty import goal_plans

    shortest = kb.plan(scene.initial, scene.goal, reliability_slack=0)
    if not shortest.reachable:
        return []
    plans = goal_plans(kb.legal_actions, scene.initial, scene.goal, len(shortest.actions))
    return [[str(a) for a in p] for p in plans]


def monitored(scene, plan: list[str], kb, replans: int, seeds: list[int]) -> tuple[int, int]:
    """(executions that reached the goal, replans used) over one monitored execution per seed."""
    reached = used = 0
    for s in seeds:
        ok, n = execute_monitored(scene, plan, kb, replans, s)
        reached, used = reached + ok, used + n
    return reached, used


def run_deterministic(task: tuple[str, int]) -> dict:
    """A deterministic scene's summaries with success_rates auto and off, on one seed."""
    from tabletop.closed_loop import run_scene
    from tabletop.settings import RunOptions

    scenario, seed = task
    scene = load(scenario)
    out: dict = {"scenario": scenario, "seed": seed}
    for mode in ("auto", "off"):
        summary = run_scene(scene, RunOptions(seed=seed, success_rates=mode, rerun="off")).summary
        out[mode] = {k: summary.get(k) for k in (*AGREE, "success_rates")}
    return out


# -- report --------------------------------------------------------------------------------------

def plan_text(plan: list[str] | None) -> str:
    return "none" if plan is None else "; ".join(plan) or "(empty)"


def interval(successes: int, n: int) -> str:
    from tabletop.bench.report import rate_interval

    if not n:
        return "-"
    est = rate_interval([True] * successes + [False] * (n - successes))
    if est.low is None:
        return f"{successes}/{n} = {est.value:.2f}"
    return f"{successes}/{n} = {est.value:.2f} [{est.low:.2f}, {est.high:.2f}]"


def _num(value, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def _median(values: list) -> float | None:
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def rate_rules(summary: dict) -> list[str]:
    return [r for r in summary.get("learned_rules") or [] if r.startswith("p_success")]


def noise_floor(cells: list | None) -> float | None:
    """The calibration error a learner that knew the true rates would expect against this probe: over the
    uncertain cells (``calibration_cells``: predicted, probed, trials), weighted by trials as the error is,
    the mean absolute deviation of a probed rate of ``trials`` binomial trials from its true rate, the
    probed rate standing in for the true one (a plug-in estimate)."""
    if not cells:
        return None
    total = weight = 0.0
    for _predicted, p, n in cells:
        n = int(n)
        mad = sum(math.comb(n, k) * p ** k * (1 - p) ** (n - k) * abs(k / n - p) for k in range(n + 1))
        total, weight = total + n * mad, weight + n
    return total / weight if weight else None


def print_runs(rows: list[Row]) -> None:
    print("| condition | seed | final plan | succeeded [95%] | with monitoring (replans) | calibration error | "
          "over transitions | rule F1 | physics trials (failed) | rate trials | survey trials | p_success rules | "
          "loop s |")
    print("| --- |" + " --- |" * 12)
    for r in rows:
        s = r.summary
        if r.error:
            print(f"| {r.condition} | {r.seed} | {plan_text(r.plan)} | {r.error} |" + " |" * 9)
            continue
        monitored = "-" if r.monitored is None else f"{interval(r.monitored, r.executions)} ({r.replans_used})"
        trials = "-" if not s else f"{s.get('physics_trials')} ({s.get('physics_failures')})"
        print(f"| {r.condition} | {r.seed} | {plan_text(r.plan)} | {interval(r.successes, r.executions)} | "
              f"{monitored} | {_num(s.get('calibration_error'), '.4f')} | "
              f"{_num(s.get('transition_calibration_error'), '.4f')} | {_num(s.get('rule_f1'), '.4f')} | "
              f"{trials} | {_num(s.get('rate_trials'), 'd')} | {_num(s.get('survey_trials'), 'd')} | "
              f"{len(rate_rules(s)) if s else '-'} | "
              f"{_num(s.get('wall_time_s'), '.1f')} |")


def print_rules(rows: list[Row]) -> None:
    print("\nLearned rules per run:")
    for r in rows:
        if r.summary:
            rules = r.summary.get("learned_rules") or []
            print(f"- {r.condition}, seed {r.seed} ({len(rules)}):" + ("" if rules else " none"))
            for rule in rules:
                print(f"    {rule}")


def pooled(rows: list[Row], monitored: bool = False) -> tuple[int, int]:
    done = [r for r in rows if r.executions and (not monitored or r.monitored is not None)]
    return sum(r.monitored if monitored else r.successes for r in done), sum(r.executions for r in done)


def print_conditions(rows: list[Row], labels: list[str]) -> None:
    print("\n| condition | runs | median success rate | pooled [95%] | pooled with monitoring | "
          "median calibration error | over transitions | final plans |")
    print("| --- |" + " --- |" * 7)
    for label in labels:
        mine = [r for r in rows if r.condition == label]
        if not mine:
            continue
        ok, n = pooled(mine)
        mok, mn = pooled(mine, monitored=True)
        plans: dict[str, int] = {}
        for r in mine:
            plans[plan_text(r.plan)] = plans.get(plan_text(r.plan), 0) + 1
        cal = _median([r.summary.get("calibration_error") for r in mine]) if label != REFERENCE else None
        over = _median([r.summary.get("transition_calibration_error") for r in mine]) if label != REFERENCE else None
        print(f"| {label} | {len(mine)} | {_num(_median([r.rate for r in mine]), '.2f')} | {interval(ok, n)} | "
              f"{interval(mok, mn)} | {_num(cal, '.4f')} | {_num(over, '.4f')} | "
              f"{', '.join(f'{p} x{k}' for p, k in plans.items())} |")


def print_alternatives(rows: list[Row]) -> None:
    """The shortest plans each final KB allows, each executed under the same seeds: a KB with success
    rates chooses among them by them; one without returns whichever the solver finds first."""
    runs = [r for r in rows if r.alternatives]
    if not runs:
        return
    print("\n| condition | seed | chooses by success rates | shortest plans the final KB allows: successes |")
    print("| --- | --- | --- | --- |")
    for r in runs:
        plans = "; ".join(f"{plan_text(p)}: {k}/{r.executions}" for p, k in r.alternatives)
        print(f"| {r.condition} | {r.seed} | {'yes' if rate_rules(r.summary) else 'no'} | {plans} |")


def worst_allowed(rows: list[Row]) -> str:
    """Over runs whose KB has no success rates: how often it allows a shortest plan under the target."""
    blind = [r for r in rows if r.alternatives and not rate_rules(r.summary)]
    if not blind:
        return ""
    risky = [r for r in blind if min(k for _, k in r.alternatives) < TARGET_PLAN * r.executions]
    worst = sum(min(k for _, k in r.alternatives) for r in blind)
    return (f"  (KBs without success rates: {len(risky)} of {len(blind)} allow a shortest plan that succeeds in "
            f"under {TARGET_PLAN:.0%} of the executions, and choose among their shortest plans by the solver's "
            f"order; their worst allowed plans: {interval(worst, sum(r.executions for r in blind))})")


def print_monitoring_note(rows: list[Row]) -> None:
    """Which KB monitored the first plan (the reference has no KB of its own)."""
    by = sorted({r.monitored_by for r in rows if r.condition == REFERENCE and r.monitored_by})
    if by:
        print(f"\n(first plan with monitoring: replanned with the final KB of condition {', '.join(by)} of the same "
              "seed, after a failure that KB expected)")


def print_deterministic(checks: list[dict]) -> bool:
    """The deterministic scenes' table; True when every scene and seed agrees."""
    if not checks:
        return True
    print(f"\n| deterministic scene | seed | success_rates auto -> on? | agree on {', '.join(AGREE)} |")
    print("| --- | --- | --- | --- |")
    agree = True
    for c in checks:
        if "error" in c:
            agree = False
            print(f"| {c['scenario']} | {c['seed']} | - | error: {c['error']} |")
            continue
        differ = [k for k in AGREE if c["auto"].get(k) != c["off"].get(k)]
        agree &= not differ
        print(f"| {c['scenario']} | {c['seed']} | {'yes' if c['auto'].get('success_rates') else 'no'} | "
              f"{'yes' if not differ else 'no: ' + ', '.join(differ)} |")
    return agree


def verdicts(rows: list[Row], checks: list[dict], deterministic_agree: bool, executions: int) -> list[str]:
    """One line per target of the issue (the targets as the issue states them, never weakened)."""
    lines = []
    rates = [r for r in rows if r.condition == "rates"]
    majority = [r for r in rows if r.condition == "majority"]
    against = ""
    if majority:
        ok, n = pooled(majority)
        against = f"; majority-vote learner's plans: {interval(ok, n)}"
    if rates:
        ok, n = pooled(rates)
        meeting = sum(r.rate is not None and r.rate >= TARGET_PLAN for r in rates)
        met = meeting == len(rates)
        lines.append(f"target: final plan >= {TARGET_PLAN:.0%} of {executions} executions: "
                     f"{'met' if met else 'not met'} (runs meeting it {meeting}/{len(rates)}, pooled "
                     f"{interval(ok, n)}{against})")
        if worst_allowed(rows):
            lines.append(worst_allowed(rows))
        cal = _median([r.summary.get("calibration_error") for r in rates])
        met = cal is not None and cal <= TARGET_CALIBRATION
        runs = ", ".join(_num(r.summary.get("calibration_error"), ".4f") for r in rates)
        lines.append(f"target: calibration error <= {TARGET_CALIBRATION}: {'met' if met else 'not met'} "
                     f"(median {_num(cal, '.4f')}, runs {runs})")
        over = _median([r.summary.get("transition_calibration_error") for r in rates])
        versus = _median([r.summary.get("transition_calibration_error") for r in majority]) if majority else None
        if over is not None:
            floor_over = _median([noise_floor(r.summary.get("transition_calibration_cells")) for r in rates])
            lines.append(f"  over the probed transitions (the scene's own puts, each in its state): median "
                         f"{_num(over, '.4f')}" + (f", majority-vote learner {_num(versus, '.4f')}" if majority else "")
                         + f" ({'within' if over <= TARGET_CALIBRATION else 'above'} the same bound"
                         + (f"; the probe's own noise there about {floor_over:.4f}" if floor_over is not None else "")
                         + ")")
        floor = _median([noise_floor(r.summary.get("calibration_cells")) for r in rates])
        if floor is not None:
            lines.append(f"  (the probe's own noise: a learner that knew the true rates would score about "
                         f"{floor:.4f} against it, median over the runs)")
    else:
        lines.append(f"target: final plan >= {TARGET_PLAN:.0%} of {executions} executions: n/a (condition rates not run)")
        lines.append(f"target: calibration error <= {TARGET_CALIBRATION}: n/a (condition rates not run)")
    survey = [r for r in rows if r.condition == "survey"]
    if survey:
        lines.append(survey_verdict(survey, rates, executions))
    if checks:
        lines.append(f"target: deterministic scenes keep their results: {'met' if deterministic_agree else 'not met'} "
                     f"({', '.join(sorted({c['scenario'] for c in checks}))})")
    return lines


def survey_verdict(survey: list[Row], rates: list[Row], executions: int) -> str:
    """The calibration target as the survey condition meets it, with what its trials cost beside the
    rates condition's (the survey is a choice of the robot's owner: physics trials of puts the goal
    never needs)."""
    cal = _median([r.summary.get("calibration_error") for r in survey])
    met = cal is not None and cal <= TARGET_CALIBRATION
    runs = ", ".join(_num(r.summary.get("calibration_error"), ".4f") for r in survey)
    ok = sum(r.rate is not None and r.rate >= TARGET_PLAN for r in survey)
    cost = _median([r.summary.get("physics_trials") for r in survey])
    versus = _median([r.summary.get("physics_trials") for r in rates]) if rates else None
    return (f"target: calibration error <= {TARGET_CALIBRATION} with the survey: {'met' if met else 'not met'} "
            f"(median {_num(cal, '.4f')}, runs {runs}; final plan >= {TARGET_PLAN:.0%} of {executions} executions "
            f"in {ok}/{len(survey)} runs; physics trials median {_num(cost, '.0f')}"
            + (f" against the rates condition's {_num(versus, '.0f')}" if versus is not None else "") + ")")


def report(rows: list[Row], checks: list[dict], conditions: list[str], executions: int) -> list[str]:
    """Print everything after the runs; returns the verdict lines (also printed)."""
    print_runs(rows)
    print_rules([r for r in rows if r.condition != REFERENCE])
    print_conditions(rows, [REFERENCE, *conditions])
    print_monitoring_note(rows)
    print_alternatives(rows)
    agree = print_deterministic(checks)
    lines = verdicts(rows, checks, agree, executions)
    print()
    for line in lines:
        print(line)
    return lines


# -- main ----------------------------------------------------------------------------------------

def _seeds(text: str) -> list[int]:
    try:
        seeds = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise BadOption(f"--seeds: {text!r} is not a comma-separated list of integers") from None
    if not seeds or any(s < 0 for s in seeds):
        raise BadOption(f"--seeds: {text!r}: give one or more seeds >= 0")
    return list(dict.fromkeys(seeds))


def _names(text: str) -> list[str]:
    return list(dict.fromkeys(s.strip() for s in text.split(",") if s.strip()))


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="noisy-towers", help="a bundled name or a scenario file")
    parser.add_argument("--seeds", default=None, help=f"run seeds, comma-separated (default {DEFAULTS['seeds']})")
    parser.add_argument("--executions", type=int, default=None,
                        help=f"executions of each final plan (default {DEFAULTS['executions']})")
    parser.add_argument("--probe-trials", type=int, default=None,
                        help=f"the scoring probe's trials per cell (default {DEFAULTS['probe_trials']})")
    parser.add_argument("--refine-trials", type=int, default=None,
                        help="cells and transitions uncertain in the scoring probe are tried again, this many "
                             f"trials in all, for calibration (0: not refined; default {DEFAULTS['refine_trials']})")
    parser.add_argument("--survey-trials", type=int, default=None,
                        help="the survey condition's [learning] survey_trials: trials of puts anywhere in the "
                             f"attribute space (default {DEFAULTS['survey_trials']})")
    parser.add_argument("--conditions", default=",".join(CONDITIONS), help="a subset of " + ",".join(CONDITIONS))
    parser.add_argument("--deterministic", default="seed-triangle",
                        help="deterministic scenes to check, comma-separated ('' for none)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (1: in this process)")
    parser.add_argument("--time-cap-s", type=float, default=1800.0,
                        help="start no further task after this many seconds (0: no cap)")
    parser.add_argument("--quick", action="store_true",
                        help="a smoke run: " + ", ".join(f"{k} {v}" for k, v in QUICK.items()) + " unless given")
    args = parser.parse_args(argv)
    for key, value in (QUICK if args.quick else DEFAULTS).items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        seeds = _seeds(args.seeds)
        conditions = _names(args.conditions)
        if not conditions or any(c not in CONDITIONS for c in conditions):
            raise BadOption(f"--conditions: {args.conditions!r}: choose from {','.join(CONDITIONS)}")
        if args.executions < 1:
            raise BadOption(f"--executions: must be >= 1, got {args.executions}")
        if args.probe_trials < 1:
            raise BadOption(f"--probe-trials: must be >= 1, got {args.probe_trials}")
        if args.refine_trials < 0:
            raise BadOption(f"--refine-trials: must be >= 0, got {args.refine_trials}")
        if args.survey_trials < 1:
            raise BadOption(f"--survey-trials: must be >= 1, got {args.survey_trials}")
        if args.jobs < 1:
            raise BadOption(f"--jobs: must be >= 1, got {args.jobs}")
        deterministic = _names(args.deterministic)
        scene = load(args.scenario)
        for name in deterministic:
            load(name)
    except (BadOption, ValueError, OSError) as exc:  # a bad option or scenario (InputError): one line, exit 2
        print(f"error: {exc}", file=sys.stderr)
        return 2

    print(f"# bench_noise.py --scenario {args.scenario} --seeds {','.join(map(str, seeds))} "
          f"--executions {args.executions} --probe-trials {args.probe_trials} --refine-trials {args.refine_trials} "
          f"--survey-trials {args.survey_trials} --conditions {','.join(conditions)} "
          f"--deterministic '{','.join(deterministic)}' --jobs {args.jobs}"
          + (" --quick" if args.quick else ""))
    print(f"{scene.name}: {len(seeds)} seeds x {len(conditions)} conditions, {args.executions} seeded executions "
          f"per plan (the same seeds for every condition), probe {args.probe_trials} trials per cell"
          + (f" (the uncertain puts {args.refine_trials} for calibration)" if args.refine_trials > args.probe_trials
             else "") + "; "
          f"deterministic check: {', '.join(deterministic) or 'none'}\n", flush=True)

    started = time.perf_counter()
    tasks = [("seed", (args.scenario, s, tuple(conditions), args.executions, args.probe_trials,
                        args.refine_trials, args.survey_trials)) for s in seeds]
    tasks += [("det", (name, s)) for name in deterministic for s in seeds]
    results: list[tuple[tuple, object]] = []
    skipped: list[str] = []

    def over_cap() -> bool:
        return args.time_cap_s > 0 and time.perf_counter() - started > args.time_cap_s

    def describe(kind: str, task: tuple) -> str:
        return f"{task[0]} seed {task[1]}" + (" (auto vs off)" if kind == "det" else "")

    def done(kind: str, task: tuple, value: object) -> None:
        results.append(((kind, task), value))
        print(f"  done {describe(kind, task)} at {time.perf_counter() - started:.0f} s", flush=True)

    if args.jobs == 1:
        for kind, task in tasks:
            if over_cap():
                skipped.append(describe(kind, task))
                continue
            done(kind, task, (run_seed if kind == "seed" else run_deterministic)(task))
    else:
        with ProcessPoolExecutor(args.jobs) as pool:
            futures: list[tuple[str, tuple, Future]] = [
                (kind, task, pool.submit(run_seed if kind == "seed" else run_deterministic, task))
                for kind, task in tasks]
            for kind, task, future in futures:
                while not future.done():
                    if over_cap() and future.cancel():
                        break
                    time.sleep(0.5)
                if future.cancelled():
                    skipped.append(describe(kind, task))
                    continue
                try:
                    value = future.result()
                except Exception as exc:  # noqa: BLE001 - one task's crash is reported, the others go on
                    value = ([Row(c, task[1], None, error=f"crashed: {exc}") for c in task[2]] if kind == "seed"
                             else {"scenario": task[0], "seed": task[1], "error": str(exc)})
                done(kind, task, value)
    wall = time.perf_counter() - started
    print(f"\nwall time {wall:.0f} s for {len(tasks) - len(skipped)} of {len(tasks)} tasks"
          + (f"; skipped at the time cap ({args.time_cap_s:g} s): {', '.join(skipped)}" if skipped else "") + "\n")

    order = {c: k for k, c in enumerate([REFERENCE, *conditions])}
    rows = sorted((r for (kind, _), value in results if kind == "seed" for r in value),
                  key=lambda r: (order[r.condition], r.seed))
    checks = sorted((value for (kind, _), value in results if kind == "det"),
                    key=lambda c: (deterministic.index(c["scenario"]), c["seed"]))
    report(rows, checks, conditions, args.executions)
    return 0


if __name__ == "__main__":
    sys.exit(main())
