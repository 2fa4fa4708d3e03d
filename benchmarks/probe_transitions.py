"""What the transition probe of CONTRACT 6b costs and covers, per scenario and seed.

For each scenario and seed: ``tabletop.transition_probe.probe_transitions`` with the run's default
trials (2), after one warm-up probe (imports, MuJoCo's first model); then the cell probe of
CONTRACT 6 for comparison, and the time to score the hidden rules against the transitions.

    .venv/bin/python benchmarks/probe_transitions.py [--seeds 3] [SCENARIO ...]

Prints one row per scenario and seed: block sets, states kept / dropped (towers that do not stand)
/ skipped (caps), transitions and the truly forbidden among them, physics keys, MuJoCo puts and
tower layouts, compiled models, seconds for the transition probe, for the cell probe, and to score.
"""

from __future__ import annotations

import argparse
import time

from tabletop.probe import probe
from tabletop.scenario import load_scene, resolve_scene_path
from tabletop.transition_probe import probe_transitions, score_transitions

SCENARIOS = ("seed-triangle", "hidden-same-color", "scale-6", "scale-8", "scale-10")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", default=list(SCENARIOS))
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--trials", type=int, default=2)
    args = parser.parse_args()
    probe_transitions(load_scene(resolve_scene_path("seed-triangle")), trials=1, seed=99)  # warm-up
    print("| scenario | seed | block sets | states kept / dropped / skipped | transitions (forbidden) | keys "
          "| puts | layouts | models | transition probe s | cell probe s | scoring s |")
    print("| --- | ---: | ---: | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name in args.scenarios:
        scene = load_scene(resolve_scene_path(name))
        for seed in range(args.seeds):
            truth = probe_transitions(scene, trials=args.trials, seed=seed)
            start = time.perf_counter()
            cells = probe(scene, trials=args.trials, seed=seed)
            cell_s = time.perf_counter() - start
            start = time.perf_counter()
            score_transitions(list(scene.hidden_rules), truth)
            score_s = time.perf_counter() - start
            rows = truth["rows"]
            print(f"| {name} | {seed} | {len(truth['block_sets'])} | {truth['states']} / {truth['states_dropped']} / "
                  f"{truth['states_skipped']} | {len(rows)} ({sum(r['forbidden'] for r in rows)}) | {truth['keys']} | "
                  f"{truth['physics_trials']} | {truth['layouts']} | {truth['models']} | {truth['wall_time_s']:.2f} | "
                  f"{cell_s:.2f} | {score_s:.2f} |", flush=True)
            del cells


if __name__ == "__main__":
    main()
