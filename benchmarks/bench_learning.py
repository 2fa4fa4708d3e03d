"""Physics trials, episodes, wall time and rule F1: ``every-step`` vs ``cached`` physics.

Runs the closed loop on three scenarios with the same seed and learning
parameters in both modes, side by side in one run, and prints the ratio.
Goal (issue 4): at least 10x fewer physics trials in ``cached`` mode at equal F1.

    .venv/bin/python benchmarks/bench_learning.py [--episodes 300] [--variations 8] [--seed 0]

The defaults are the learner's own (``LearningConfig``), so the figures are those of a
plain ``tabletop run`` (its run time: docs/performance.md). Smaller budgets favour ``cached`` less:
the memory fills over the first episodes, which weigh more in a short run.
"""

from __future__ import annotations

import argparse
import time

from learner.config import LearningConfig
from tabletop.closed_loop import RunOptions, run_scene
from tabletop.scenario import load_scene, resolve_scene_path

SCENARIOS = ("seed-triangle", "hidden-color", "hidden-same-color")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=LearningConfig.episodes)
    parser.add_argument("--variations", type=int, default=LearningConfig.variations)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--scenarios", nargs="*", default=list(SCENARIOS))
    args = parser.parse_args()
    params = {"episodes": args.episodes, "variations": args.variations}

    header = (f"{'scenario':<20} {'mode':<11} {'trials':>7} {'episodes':>8} {'wall s':>8} {'F1':>5}  rules")
    print(header)
    print("-" * len(header))
    ratios = []
    for name in args.scenarios:
        scene = load_scene(resolve_scene_path(name))
        rows = {}
        for mode in ("every-step", "cached"):
            start = time.perf_counter()
            # both modes are the tabular learner's (the relational one keeps outcomes by features;
            # benchmarks/bench_scale.py compares it)
            run = run_scene(scene, RunOptions(seed=args.seed, physics=mode, rerun="off", learning_params=params,
                                              learner="tabular"))
            wall = time.perf_counter() - start
            s = run.summary
            rows[mode] = s
            print(f"{name:<20} {mode:<11} {s['physics_trials']:>7} {s['episodes']:>8} {wall:>8.1f} "
                  f"{s['rule_f1']:>5.2f}  {len(s['learned_rules'])}")
        ratio = rows["every-step"]["physics_trials"] / max(1, rows["cached"]["physics_trials"])
        ratios.append(ratio)
        print(f"{name:<20} {'ratio':<11} {ratio:>7.1f}x fewer physics trials in cached mode; "
              f"F1 every-step {rows['every-step']['rule_f1']:.2f} vs cached {rows['cached']['rule_f1']:.2f}")
    ratios.sort()
    print(f"median ratio of physics trials (every-step / cached): {ratios[len(ratios) // 2]:.1f}x")


if __name__ == "__main__":
    main()
