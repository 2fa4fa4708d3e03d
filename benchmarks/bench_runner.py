"""The bench runner's speed: parallel speed-up and its own overhead per run, measured in one go.

Runs a fixed small suite (below) three ways, each ``--repeats`` times, and prints medians:

* baseline: ``tabletop.closed_loop.run_scene`` called directly in a loop in this process;
* ``tabletop bench`` (the Python API ``tabletop.bench.runner.bench``) with 1 job;
* the same with 2 jobs.

Printed: wall times; CPU seconds used (this process and its workers) and the cores they kept
busy on average (CPU s / wall s: ideally the job count); the speed-up 1 -> 2 jobs (ideal 2.00 on
an otherwise idle machine; the load average at the start says how idle it was); and the
runner's overhead per run, (1-job sweep - baseline) / runs, which covers spawning the worker
and importing MuJoCo in it, writing each run's files (summary.json, learned.lp,
learning_curve.png), the fsynced results lines, and the table, parquet file and plots.

    .venv/bin/python benchmarks/bench_runner.py [--repeats 3] [--seeds 6] [--episodes 300] [--variations 8]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

SUITE = """
name = "bench-runner"
description = "Fixed small suite for benchmarks/bench_runner.py."
scenarios = ["seed-triangle", "hidden-color"]
seeds = {seeds}

[defaults]
learning = {{ episodes = {episodes}, variations = {variations} }}

[[condition]]
name = "env-only"
"""


@dataclass(frozen=True)
class Timing:
    wall_s: float        # the whole call
    cpu_s: float         # user + system CPU of this process and of its finished children
    phase_s: float       # the sweep's runs phase (equal to wall_s for the baseline)
    inside_s: float      # the runs' own wall_time_s, summed


def _cpu() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def direct_loop(suite_path: Path) -> tuple[Timing, int]:
    """The baseline: every run of the suite through ``run_scene``, one after another, in this process."""
    from tabletop.bench.suite import load_suite
    from tabletop.closed_loop import run_scene
    from tabletop.scenario import load_scene

    specs = load_suite(str(suite_path)).runs()
    cpu, start = _cpu(), time.perf_counter()
    inside = sum(run_scene(load_scene(s.scenario_path), s.options("off")).summary["wall_time_s"] for s in specs)
    wall = time.perf_counter() - start
    return Timing(wall, _cpu() - cpu, wall, inside), len(specs)


def sweep(suite_path: Path, jobs: int, out: Path) -> Timing:
    """One ``tabletop bench`` sweep with ``jobs`` local workers, telemetry off."""
    from tabletop.bench.runner import BenchOptions, bench

    cpu, start = _cpu(), time.perf_counter()
    outcome = bench(BenchOptions(suite=str(suite_path), jobs=jobs, out=out, rerun="off", progress=False))
    wall = time.perf_counter() - start
    if outcome.failed:
        raise SystemExit(f"{outcome.failed} runs failed in the {jobs}-job sweep: {outcome.report}")
    return Timing(wall, _cpu() - cpu, outcome.wall_time_s, sum(r["wall_time_s"] for r in outcome.records))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--seeds", type=int, default=6)
    parser.add_argument("--episodes", type=int, default=300, help="per scene and learning phase (paper: 300)")
    parser.add_argument("--variations", type=int, default=8, help="scene variations per learning phase")
    args = parser.parse_args()

    load = os.getloadavg()
    results: dict[str, list[Timing]] = {"baseline": [], "1 job": [], "2 jobs": []}
    runs = 0
    with tempfile.TemporaryDirectory(prefix="bench_runner_") as tmp:
        root = Path(tmp)
        suite_path = root / "suite.toml"
        suite_path.write_text(SUITE.format(seeds=args.seeds, episodes=args.episodes, variations=args.variations),
                              encoding="utf-8")
        for repeat in range(args.repeats):
            timing, runs = direct_loop(suite_path)
            results["baseline"].append(timing)
            for jobs, key in ((1, "1 job"), (2, "2 jobs")):
                results[key].append(sweep(suite_path, jobs, root / f"sweep-{jobs}-{repeat}"))

    def med(key: str, attr: str) -> float:
        return statistics.median(getattr(t, attr) for t in results[key])

    print(f"suite: 2 scenarios x 1 condition x {args.seeds} seeds = {runs} runs ({args.episodes} episodes, "
          f"{args.variations} variations, as the standard suite); "
          f"medians of {args.repeats} repeat(s); {os.cpu_count()} CPUs, load average at start "
          f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    print(f"{'':28}{'wall s':>8}{'s/run':>7}{'CPU s':>8}{'cores':>7}{'runs phase s':>14}{'in run_scene s':>16}")
    labels = {"baseline": "run_scene loop (baseline)", "1 job": "tabletop bench --jobs 1",
              "2 jobs": "tabletop bench --jobs 2"}
    for key, label in labels.items():
        wall = med(key, "wall_s")
        print(f"{label:28}{wall:8.1f}{wall / runs:7.2f}{med(key, 'cpu_s'):8.1f}{med(key, 'cpu_s') / wall:7.2f}"
              f"{med(key, 'phase_s'):14.1f}{med(key, 'inside_s'):16.1f}")
    print(f"speed-up 1 -> 2 jobs: {med('1 job', 'wall_s') / med('2 jobs', 'wall_s'):.2f}x whole sweep, "
          f"{med('1 job', 'phase_s') / med('2 jobs', 'phase_s'):.2f}x runs phase (ideal 2.00x on an idle machine)")
    overhead = (med("1 job", "wall_s") - med("baseline", "wall_s")) / runs
    print(f"runner overhead vs. the baseline: {overhead:+.2f} s per run "
          f"({100 * (med('1 job', 'wall_s') / med('baseline', 'wall_s') - 1):+.1f}% of the baseline's wall time)")


if __name__ == "__main__":
    main()
