"""Failure-focused exploration against epsilon-greedy on the bundled scenes (issue 12), in one run.

For each scenario (by default the scaling scenes of 6, 8 and 10 blocks, towers-two-high, and three
3-block scenes) and seed, the relational learner runs twice with the same seed, no trainer
(``env-only``), MuJoCo physics as ``tabletop run`` has it: once with ``[learning] exploration =
"focused"``, once with ``"epsilon"``. It prints, per scenario and mode, the means over seeds with
Student-t 95% intervals of the physics trials until the learned rules first reach their final F1
(``trials_to_rules``), the physics trials and failures of the whole run, rule F1 and final-plan
successes; then focused's paired change against epsilon (same seeds) with its 95% interval, and
over all scenarios together.

    .venv/bin/python benchmarks/bench_exploration.py [--seeds 6] [--jobs 2]
        [--scenarios scale-6 scale-8 ...] [--records runs/bench_exploration.jsonl]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from kb.errors import InputError
from tabletop.bench.report import interval_cell, paired_change
from tabletop.bench.results import logged_map
from tabletop.closed_loop import RunOptions, run_scene
from tabletop.scenario import load_scene, resolve_scene_path

SCENARIOS = ("scale-6", "scale-8", "scale-10", "towers-two-high", "seed-triangle", "hidden-color", "fig2-shapes")
MODES = ("focused", "epsilon")
METRICS = ("trials_to_rules", "physics_trials", "physics_failures", "rule_f1")


def run_one(task: tuple[str, str, int]) -> tuple[str, str, int, dict]:
    scenario, mode, seed = task
    scene = load_scene(resolve_scene_path(scenario))
    options = RunOptions(seed=seed, rerun="off", learning_params={"exploration": mode})
    summary = run_scene(scene, options).summary
    return scenario, mode, seed, {m: summary.get(m) for m in (*METRICS, "final_plan_succeeded")}


def report(results: dict[tuple[str, str], dict[int, dict]], scenarios: list[str]) -> None:
    print("\n| scenario | mode | trials to rules | physics trials | physics failures | rule F1 | final ok |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for scenario in scenarios:
        for mode in MODES:
            records = results[(scenario, mode)]
            cells = [interval_cell([r[m] for r in records.values()], 2 if m == "rule_f1" else 1, m) for m in METRICS]
            ok = sum(bool(r["final_plan_succeeded"]) for r in records.values())
            print(f"| {scenario} | {mode} | {' | '.join(cells)} | {ok}/{len(records)} |")
    print("\nFocused against epsilon, paired by seed (the ratio of the means less one, Fieller 95% interval; negative: focused spends fewer)\n")
    print("| scenario | trials to rules | physics trials | physics failures |")
    print("| --- | --- | --- | --- |")
    pooled: dict[str, dict[tuple[str, int], dict]] = {mode: {} for mode in MODES}  # paired by (scene, seed)
    for scenario in scenarios:
        focused, epsilon = results[(scenario, "focused")], results[(scenario, "epsilon")]
        for mode, records in (("focused", focused), ("epsilon", epsilon)):
            pooled[mode].update({(scenario, seed): r for seed, r in records.items()})
        changes = [paired_change(focused, epsilon, m)[0] for m in METRICS[:3]]
        print(f"| {scenario} | {' | '.join(changes)} |")
    changes = [paired_change(pooled["focused"], pooled["epsilon"], m)[0] for m in METRICS[:3]]
    print(f"| all {len(scenarios)} together | {' | '.join(changes)} |")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=6, help="seeds 0 to N-1 (at least 2: 95%% intervals)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--scenarios", nargs="*", default=list(SCENARIOS))
    parser.add_argument("--records", type=Path, default=Path("runs/bench_exploration.jsonl"),
                        help="each finished run is appended here (one JSON line), so none is lost")
    args = parser.parse_args()
    if args.seeds < 2:
        parser.error("--seeds must be at least 2 (95% intervals)")
    for scenario in args.scenarios:
        try:
            resolve_scene_path(scenario)  # a bad name fails here, before any run
        except InputError as exc:
            parser.error(str(exc))
    tasks = [(scenario, mode, seed) for scenario in args.scenarios for seed in range(args.seeds) for mode in MODES]
    print(f"{len(tasks)} runs ({len(args.scenarios)} scenarios x {len(MODES)} modes x {args.seeds} seeds), "
          f"{args.jobs} workers", flush=True)
    started = time.perf_counter()
    results: dict[tuple[str, str], dict[int, dict]] = {}
    line = lambda r: {"scenario": r[0], "exploration": r[1], "seed": r[2], **r[3]}
    for scenario, mode, seed, record in logged_map(run_one, tasks, args.jobs, args.records, line):
        results.setdefault((scenario, mode), {})[seed] = record
    report(results, args.scenarios)
    print(f"\nwall time {time.perf_counter() - started:.0f} s for {len(tasks)} runs; records in {args.records}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
