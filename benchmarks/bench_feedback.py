"""What a simulated trainer adds, against env-only in the same run: combiners, teachers and ablations.

For each scenario (by default the 6-, 8- and 10-block scaling scenes, the ones issue 14 measures on;
``--scenarios scale-6 scale-8`` leaves out the 10-block one, the slowest: about 30 s a run) and seed it
runs:

* ``env-only`` (no trainer), the baseline every other row is compared with, seed by seed;
* every combiner in ``--combiners`` with the ``--trainer`` preset (default ``non-expert``);
* every combiner with the ``adversarial`` trainer: feedback must never make the robot adopt a
  wrong rule (rule precision must stay 1.0);
* the rule-learner ablations with env-only: rules from physics alone (``rule_source = physics``)
  and Algorithm 1 as the paper writes it (``rule_source = utility``), on these scenarios and on
  ``--ablation-scenarios`` (by default two 3-block scenes, where the sources differ; on the scaling
  scenes the relational learner's candidates are exactly the cells physics saw fail, so they tie).

It prints, per row, the means over seeds with Student-t 95% intervals of physics trials until the
learned rules first reach their final F1 (``trials_to_rules``), physics failures during the run,
physics trials, feedback signals (button presses and vetoes: the human's effort), episodes until
the goal is reached reliably in training (over the runs that got there: "(k of n)", or "never (0 of n)"),
rule precision and F1, and final-plan successes; then, per row, the paired change against env-only (same seeds)
of trials-to-rules and physics failures (the ratio of the means less one, with Fieller's 95% interval),
and whether the issue's target is met: at least 30% fewer by the mean change, at most 100 feedback
signals per run, a mean rule F1 no lower than env-only's, over at least 5 seeds (``met, sure``: the
interval's upper bound is below -30% too). The last lines name the rows that met it, and say how many
comparisons they were chosen from, and the scenes where none did.

``--report-only`` runs nothing: it prints the tables from the ``--records`` an earlier run with the same
options wrote.

    .venv/bin/python benchmarks/bench_feedback.py [--seeds 5] [--jobs 2] [--scenarios scale-6 scale-8 scale-10]
        [--trainer non-expert] [--trainer-param knowledge=[1] ...] [--combiners policy-shaping ...]
        [--no-adversarial] [--no-ablations] [--learning-param adopt_rules=at-checkpoints ...]
        [--records FILE] [--report-only]

``--learning-param KEY=VALUE`` (repeatable) sets a ``[learning]`` parameter of every row, env-only's
too (``adopt_rules=at-checkpoints``: the learner's own rules restrict its puts as soon as induced).
``--trainer-param NAME=VALUE`` (repeatable) changes the ``--trainer`` preset's parameters (not the
adversarial trainer's), as ``tabletop run --trainer-param`` does: ``knowledge=[1]`` is a non-expert
told the scene's second hidden rule, what feedback and advice could add when the person knows more.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import NoReturn

from feedback import COMBINERS, PRESETS, make_trainer_params
from kb.errors import InputError
from learner.config import learning_config, parse_assignments
from learner.loop import DENSE_TRIALS
from tabletop.bench.report import change_estimate, change_text
from tabletop.bench.report import interval_cell as cell
from tabletop.bench.results import logged_map
from tabletop.closed_loop import RunOptions, run_scene
from tabletop.scenario import load_scene, resolve_scene_path
from tabletop.settings import resolve

SCENARIOS = ("scale-6", "scale-8", "scale-10")
ABLATION_SCENARIOS = ("seed-triangle", "hidden-color")  # 3-block scenes where the rule sources differ
FEEDBACK_COMBINERS = [c for c in COMBINERS if c != "env-only"]
METRICS = ("trials_to_rules", "physics_failures", "physics_trials", "feedback_signals", "episodes_to_goal",
           "rule_precision", "rule_f1")
TARGET = 0.30          # the target: at least 30% fewer trials to the rules or physics failures
MAX_SIGNALS = 100      # ... using at most 100 feedback signals per run
MIN_SEEDS = 5          # ... means over at least 5 seeds
CHANGES = {"trials_to_rules": "trials to rules", "physics_failures": "physics failures"}  # the target's metrics
REQUIRED = ("physics_failures", "physics_trials", "feedback_signals", "rule_precision", "rule_f1")  # never None


@dataclass(frozen=True)
class Row:
    label: str
    combiner: str
    trainer: str | None
    rule_source: str | None = None
    trainer_params: tuple[tuple[str, str], ...] = ()
    learning_params: tuple[tuple[str, object], ...] = ()  # ``--learning-param``: every row's


def rows(args: argparse.Namespace, scenario: str) -> list[Row]:
    return [replace(row, learning_params=args.learning_params) for row in _rows(args, scenario)]


def _rows(args: argparse.Namespace, scenario: str) -> list[Row]:
    out = [Row("env-only", "env-only", None)]
    ablations = [Row(f"env-only, rules from {s}", "env-only", None, s) for s in ("physics", "utility")]
    if scenario not in args.scenarios:  # an ablation scenario
        return out + ablations
    given = tuple(args.trainer_params.items())
    named = args.trainer + "".join(f", {k}={v}" for k, v in given)
    out += [Row(f"{c} / {named}", c, args.trainer, trainer_params=given) for c in args.combiners]
    if args.adversarial:
        out += [Row(f"{c} / adversarial", c, "adversarial") for c in args.combiners]
    return out + (ablations if args.ablations else [])


def run_one(task: tuple[str, Row, int]) -> tuple[str, Row, int, dict]:
    scenario, row, seed = task
    scene = load_scene(resolve_scene_path(scenario))
    options = RunOptions(seed=seed, combiner=row.combiner, trainer=row.trainer, rule_source=row.rule_source,
                         trainer_params=row.trainer_params, learning_params=row.learning_params, rerun="off")
    summary = run_scene(scene, options).summary
    return scenario, row, seed, {m: summary.get(m) for m in (*METRICS, "final_plan_succeeded")}


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The options, checked (a bad one exits 2 with argparse's ``error:`` line)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--scenarios", nargs="*", default=list(SCENARIOS))
    parser.add_argument("--trainer", default="non-expert")
    parser.add_argument("--trainer-param", dest="trainer_param", action="append", default=[], metavar="NAME=VALUE",
                        help="a parameter of the --trainer preset (repeatable), e.g. knowledge=[1]")
    parser.add_argument("--learning-param", dest="learning_param", action="append", default=[], metavar="KEY=VALUE",
                        help="a [learning] parameter of every run (repeatable), e.g. adopt_rules=at-checkpoints")
    parser.add_argument("--combiners", nargs="*", default=["policy-shaping", "action-biasing", "q-augmentation",
                                                         "reward-shaping", "adaptive"])
    parser.add_argument("--no-adversarial", dest="adversarial", action="store_false")
    parser.add_argument("--no-ablations", dest="ablations", action="store_false")
    parser.add_argument("--ablation-scenarios", nargs="*", default=list(ABLATION_SCENARIOS))
    parser.add_argument("--records", type=Path, default=Path("runs/bench_feedback.jsonl"),
                        help="each finished run is appended here (one JSON line), so none is lost")
    parser.add_argument("--report-only", dest="report_only", action="store_true",
                        help="run nothing: print the tables from the --records of an earlier run with the same options")
    args = parser.parse_args(argv)
    if args.trainer not in PRESETS:
        parser.error(f"unknown trainer {args.trainer!r}; known: {', '.join(PRESETS)}")
    bad = [c for c in args.combiners if c not in FEEDBACK_COMBINERS]
    if bad:
        parser.error(f"unknown or feedback-free combiners {bad}; choose from {', '.join(FEEDBACK_COMBINERS)}")
    args.trainer_params = {}
    for item in args.trainer_param:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            parser.error(f"--trainer-param: expected NAME=VALUE, got {item!r}")
        args.trainer_params[name.strip()] = value.strip()
    try:
        learning = parse_assignments(args.learning_param, "--learning-param")
        learning_config(learning, source="--learning-param")
        args.learning_params = tuple(learning.items())
        make_trainer_params(args.trainer, args.trainer_params, source="--trainer-param")
        for scenario in args.scenarios:  # what depends on the scene (the hidden rules a trainer may know)
            resolve(load_scene(resolve_scene_path(scenario)),
                    RunOptions(combiner=args.combiners[0] if args.combiners else "adaptive", trainer=args.trainer,
                               trainer_params=tuple(args.trainer_params.items()),
                               learning_params=args.learning_params, rerun="off"))
    except InputError as exc:
        parser.error(str(exc))
    if args.seeds < 2:
        parser.error("--seeds must be at least 2 (95% intervals)")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)

    scenarios = list(dict.fromkeys([*args.scenarios, *(args.ablation_scenarios if args.ablations else [])]))
    plans = {scenario: rows(args, scenario) for scenario in scenarios}
    tasks = [(scenario, row, seed) for scenario in scenarios for row in plans[scenario]
             for seed in range(1, args.seeds + 1)]
    results: dict[tuple[str, Row], dict[int, dict]] = {}
    if args.report_only:
        for scenario, row, seed, record in recorded(args.records, tasks):
            results.setdefault((scenario, row), {})[seed] = record
        report(results, plans, args.seeds, args.trainer)
        return 0
    print(f"{len(tasks)} runs ({len(scenarios)} scenarios, {args.seeds} seeds), {args.jobs} workers", flush=True)
    started = time.perf_counter()
    for scenario, row, seed, record in logged_map(run_one, tasks, args.jobs, args.records, line):
        results.setdefault((scenario, row), {})[seed] = record
    wall = time.perf_counter() - started
    report(results, plans, args.seeds, args.trainer)
    print(f"wall time {wall:.0f} s for {len(tasks)} runs; records in {args.records}")
    return 0


def line(result: tuple[str, Row, int, dict]) -> dict:
    """A finished run as one JSON line of the records."""
    scenario, row, seed, record = result
    return {"scenario": scenario, **asdict(row), "seed": seed, **record}


def recorded(path: Path, tasks: list[tuple[str, Row, int]]) -> list[tuple[str, Row, int, dict]]:
    """The records of ``tasks`` in the JSON lines at ``path`` (the last line of each, if a run was
    repeated); exits 2 with one ``error:`` line naming the file and the first task it has no record of."""
    try:
        lines = [json.loads(text) for text in path.read_text(encoding="utf-8").splitlines() if text.strip()]
    except (OSError, ValueError) as exc:
        bad_input(f"--records {path}: cannot read its JSON lines ({exc})")
    found = {}
    for number, item in enumerate(lines, start=1):
        try:
            row = Row(item["label"], item["combiner"], item["trainer"], item.get("rule_source"),
                      tuple(tuple(p) for p in item.get("trainer_params") or ()),
                      tuple(tuple(p) for p in item.get("learning_params") or ()))
            found[(item["scenario"], row, item["seed"])] = {m: item.get(m) for m in (*METRICS, "final_plan_succeeded")}
        except (KeyError, TypeError, AttributeError) as exc:
            bad_input(f"--records {path}: line {number} is no record of this benchmark ({type(exc).__name__}: {exc})")
        unset = [m for m in REQUIRED if not isinstance(item.get(m), (int, float)) or isinstance(item.get(m), bool)]
        if unset:
            bad_input(f"--records {path}: line {number}: {unset[0]} must be a number, got {item.get(unset[0])!r}")
    out = []
    for task in tasks:
        if task not in found:
            scenario, row, seed = task
            bad_input(f"--records {path}: no run of {scenario}, row {row.label!r}, seed {seed} "
                      "(--report-only takes the options of the run that wrote it)")
        out.append((*task, found[task]))
    return out


def bad_input(message: str) -> NoReturn:
    """One ``error:`` line on stderr and exit 2, as the command line's bad input does."""
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(2)


def report(results: dict[tuple[str, Row], dict[int, dict]], plans: dict[str, list[Row]], seeds: int,
           trainer: str) -> list[str]:
    """Print the tables; return the rows that met the target."""
    met: list[str] = []
    missed: list[tuple[str, str]] = []  # (scenario, its row nearest the target) where no row of the trainer meets it
    for scenario, plan in plans.items():
        print(f"\n## {scenario}: means over seeds 1-{seeds} [95% interval]\n")
        header = f"| row | {' | '.join(METRICS)} | final ok |"
        print(header)
        print("|" + " --- |" * (len(METRICS) + 2))
        for row in plan:
            records = results[(scenario, row)]
            cells = [cell([r[m] for r in records.values()], 3 if m.startswith("rule") else 1, m) for m in METRICS]
            ok = sum(bool(r["final_plan_succeeded"]) for r in records.values())
            print(f"| {row.label} | {' | '.join(cells)} | {ok}/{len(records)} |")
        if len(plan) == 1:
            continue  # env-only alone (``--combiners`` without names): nothing to compare
        base = results[(scenario, plan[0])]
        base_f1 = mean_of(base, "rule_f1")
        closest: tuple[float, str] | None = None  # the trainer's row nearest the target, where none meets it
        tried = met_here = False  # rows of the trainer here; one of them met the target
        print(f"\nPaired change against env-only (same seeds; ratio of the means, Fieller 95% interval; target: "
              f"<= -{100 * TARGET:.0f}% with at most {MAX_SIGNALS} signals per run and a rule F1 no lower than "
              f"env-only's, judged by the mean change; \"sure\": the interval's upper bound is below it too; trials "
              f"to rules are read after every trial up to {DENSE_TRIALS}, beyond at the next reading)\n")
        print("| row | trials to rules | physics failures | max signals | target |")
        print("| --- | --- | --- | --- | --- |")
        for row in plan[1:]:
            records = results[(scenario, row)]
            changes = {m: change_estimate(records, base, m) for m in CHANGES}
            signals = max(r["feedback_signals"] or 0 for r in records.values())
            ours = row.trainer == trainer
            worse_rules = mean_of(records, "rule_f1") < base_f1 - 1e-9
            # a change counts over at least MIN_SEEDS paired seeds (a run that never reached its rules pairs with none)
            hits = [m for m, est in changes.items() if est is not None and est.n >= MIN_SEEDS and est.value <= -TARGET]
            hit = ours and signals <= MAX_SIGNALS and not worse_rules and bool(hits)
            sure = hit and any(changes[m].high is not None and changes[m].high <= -TARGET for m in hits)
            worse = [CHANGES[m] for m, est in changes.items()
                     if m not in hits and est is not None and est.low is not None and est.low > 0]
            tried |= ours
            met_here |= hit
            if hit:
                met.append(f"{scenario}: {row.label}" + (" (sure)" if sure else ""))
            elif ours:
                over = f", {signals} signals" if signals > MAX_SIGNALS else ""
                over += ", rule F1 below env-only's" if worse_rules else ""
                for m, est in changes.items():
                    if est is not None and (closest is None or est.value < closest[0]):
                        closest = (est.value, f"{row.label}, {CHANGES[m]} {change_text(est, len(records))}{over}")
            verdict = "-"
            if hit:
                verdict = ("met, sure" if sure else "met") + "".join(f"; {w} worse" for w in worse)
            elif ours and worse_rules:
                verdict = "- (rule F1 below env-only's)"
            cells = " | ".join(change_text(est, len(records)) for est in changes.values())
            print(f"| {row.label} | {cells} | {signals} | {verdict} |")
        if tried and not met_here:
            missed.append((scenario, closest[1] if closest else "no row with a change to compare"))
        adversarial = [r for r in plan if r.trainer == "adversarial"]
        if adversarial:
            worst = min(min(rec["rule_precision"] for rec in results[(scenario, r)].values()) for r in adversarial)
            lowered = [f"{r.label} seed {s}" for r in adversarial for s, rec in results[(scenario, r)].items()
                       if rec["rule_precision"] < base[s]["rule_precision"]]
            below = [f"{r.label} seed {s}" for r in adversarial for s, rec in results[(scenario, r)].items()
                     if rec["rule_precision"] < 1.0]
            print(f"\nUnder the adversarial trainer: lowest rule precision {worst:.2f}; target (1.0 on every run): "
                  f"{'met' if not below else 'not met, ' + ', '.join(below)}; runs whose precision is below "
                  f"env-only's on the same seed: {', '.join(lowered) if lowered else 'none'}")
    if any(len(plan) > 1 for plan in plans.values()) and seeds < MIN_SEEDS:
        print(f"\nTarget: no verdict with {seeds} seeds (the issue asks for means over at least {MIN_SEEDS})")
        if missed:
            print(f"Nearest the target: {'; '.join(f'{scene}: {row}' for scene, row in missed)}")
    elif any(len(plan) > 1 for plan in plans.values()):
        compared = max(sum(r.trainer == trainer for r in plan) for plan in plans.values())
        print(f"\nTarget met by: {', '.join(met) if met else 'no combiner'} (the best of {compared} combiners x 2 "
              f"metrics per scene, by the mean change: a choice after the fact, so read the intervals)")
        if missed:
            print(f"Target not met on: {'; '.join(f'{scene} (closest: {row})' for scene, row in missed)}")
    else:
        print("\nTarget: no combiner ran (env-only rows only)")
    return met


def mean_of(records: dict[int, dict], metric: str) -> float:
    """The mean of a metric over the runs (``recorded`` and the runs themselves give every run one)."""
    values = [r[metric] for r in records.values()]
    return sum(values) / len(values)


if __name__ == "__main__":
    sys.exit(main())
