"""Trainer presets x combiners on three bundled scenarios, against ``env-only`` in the same run.

For each (preset, combiner) and scenario, over ``--seeds`` seeds it prints the
mean rule precision (feedback must never make the robot adopt a wrong rule) and the
median episodes until the (epsilon-greedy) learner reaches the goal reliably in
training (the first episode after which 10 episodes in a row reach the goal), physics
trials, feedback signals (the human's effort) and rule F1.

    .venv/bin/python benchmarks/bench_feedback.py [--seeds 5] [--episodes 150] [--variations 4]
        [--presets non-expert adversarial ...] [--combiners env-only reward-shaping ...]
"""

from __future__ import annotations

import argparse
import statistics

from feedback import COMBINERS, PRESETS
from tabletop.closed_loop import RunOptions, run_scene
from tabletop.scenario import load_scene, resolve_scene_path

SCENARIOS = ("seed-triangle", "hidden-color", "hidden-same-color")


def episodes_to_goal(rewards: list[float], window: int = 10) -> int | None:
    """First episode from which ``window`` consecutive episodes end at the goal (positive return)."""
    run = 0
    for i, r in enumerate(rewards):
        run = run + 1 if r > 0 else 0
        if run == window:
            return i - window + 2
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--episodes", type=int, default=150)
    parser.add_argument("--variations", type=int, default=4)
    parser.add_argument("--scenarios", nargs="*", default=list(SCENARIOS))
    parser.add_argument("--presets", nargs="*", default=["non-expert", "noisy", "adversarial"])
    parser.add_argument("--combiners", nargs="*", default=list(COMBINERS))
    args = parser.parse_args()
    unknown = [p for p in args.presets if p not in PRESETS]
    if unknown:
        parser.error(f"unknown presets {unknown}; known: {sorted(PRESETS)}")
    params = {"episodes": args.episodes, "variations": args.variations}

    header = (f"{'scenario':<18} {'trainer':<12} {'combiner':<16} {'ep->goal':>8} {'trials':>7} "
              f"{'signals':>8} {'prec':>5} {'F1':>5} {'final ok':>8}")
    print(header)
    print("-" * len(header))
    conditions = [(None, "env-only")] + [(p, c) for p in args.presets for c in args.combiners if c != "env-only"]
    for name in args.scenarios:
        scene = load_scene(resolve_scene_path(name))
        for preset, combiner in conditions:
            eps, trials, signals, precs, f1s, oks = [], [], [], [], [], []
            for seed in range(args.seeds):
                run = run_scene(scene, RunOptions(seed=seed, trainer=preset, combiner=combiner, rerun="off",
                                                  learning_params=params))
                s = run.summary
                reached = episodes_to_goal(run.loop.episode_rewards[: args.episodes])
                eps.append(reached if reached is not None else args.episodes + 1)
                trials.append(s["physics_trials"])
                signals.append(s["feedback_signals"])
                precs.append(s["rule_precision"])
                f1s.append(s["rule_f1"])
                oks.append(s["final_plan_succeeded"])
            print(f"{name:<18} {preset or '-':<12} {combiner:<16} {statistics.median(eps):>8.0f} "
                  f"{statistics.median(trials):>7.0f} {statistics.median(signals):>8.0f} "
                  f"{statistics.mean(precs):>5.2f} {statistics.mean(f1s):>5.2f} {sum(oks):>4}/{len(oks)}")
    print(f"ep->goal: median over {args.seeds} seeds of the first episode of the scenario's own scene after which "
          f"10 episodes in a row reach the goal ({args.episodes + 1} = never).")


if __name__ == "__main__":
    main()
