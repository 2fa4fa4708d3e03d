"""The survey's tabletops (``learner.tabletops``) against one tabletop per colouring, in one run.

The survey of the attribute space (``[learning] survey_trials``, ``learner.survey``) tries puts of
one block onto another over hundreds of attribute cells, and building a tabletop (a PyMJCF model,
its compiled physics) costs far more than a put. This runs the survey itself (screening, then
batches where outcomes vary, every trial a put in MuJoCo) on a bundled scene twice per repeat, the
arms alternating, each in a fresh process (empty caches, its own peak memory):

* ``recolour``: the survey's tabletops as the loop keeps them, one per shapes and sizes (a tabletop
  recolours its blocks), up to ``learner.tabletops.size_for(blocks)``;
* ``per colouring`` (the baseline, as the survey before): one tabletop per assignment of
  attributes, the 64 used last kept (the survey before cleared all 64 when full).

Prints per arm the median wall time, tabletops built, puts per second, the survey's failed puts and
the growth of the process's peak resident memory during the survey, then the ratio. Same seeds in
both arms; the outcomes differ through the simulators' random streams (each tabletop is seeded in
the order it is built), and the later batches follow the outcomes.

Usage: ``.venv/bin/python benchmarks/bench_survey.py [--scenario noisy-towers] [--trials 1000]
[--repeats 3] [--seed 0]``
"""

from __future__ import annotations

import argparse
import multiprocessing
import resource
import statistics
import sys
import time

import numpy as np

from kb.types import Action, Attributes, Block, Cell, State
from learner.survey import survey
from learner.tabletops import DEFAULT_SIZE, Tabletops, size_for
from tabletop.scenario import load_scene, resolve_scene_path
from tabletop.seeding import next_seed
from tabletop.sim.params import physics_params
from tabletop.sim.simulator import Simulator


class PerColouring:
    """A simulator that does not offer ``recolour``: the tabletops keep one per colouring."""

    def __init__(self, sim: Simulator) -> None:
        self._sim = sim

    physics_trials = property(lambda self: self._sim.physics_trials)

    def reset(self, state=None):
        return self._sim.reset(state)

    def execute(self, action):
        return self._sim.execute(action)


def run_arm(scenario: str, trials: int, seed: int, recolour: bool) -> dict:
    """One survey of ``trials`` puts on the scene's first two blocks, all its blocks on the table
    (in a fresh process: its own caches, its own peak memory)."""
    scene = load_scene(resolve_scene_path(scenario))
    p = physics_params(scene.params.get("physics"), scene.source)  # the scene's physics, as a run has it
    physics = {"jitter": p.jitter, "settle_cap_s": p.settle_cap_s, "early_settle": p.early_settle}
    seeds = np.random.SeedSequence(seed)
    built = 0

    def make_env(blocks):
        nonlocal built
        built += 1
        sim = Simulator(scene.with_blocks(blocks), seed=next_seed(seeds), **physics)
        return sim if recolour else PerColouring(sim)

    tabletops = Tabletops(make_env, size_for(len(scene.blocks)) if recolour else DEFAULT_SIZE)
    combos = [Attributes(c, s, z) for c in scene.space.colors for s in scene.space.shapes for z in scene.space.sizes]
    cells = [Cell(m, t) for m in combos for t in combos if t.shape != "triangle"]  # as the learned rule leaves
    first, second, *rest = scene.blocks
    state = State.all_on_table([b.name for b in scene.blocks])
    action = Action(first.name, second.name)
    failed = 0

    def attempt(cell: Cell) -> bool | None:
        nonlocal failed
        blocks = (Block(first.name, *cell.moved), Block(second.name, *cell.target), *rest)
        env = tabletops(blocks)
        if env.reset(state) != state:
            return None
        ok = env.execute(action).succeeded
        failed += not ok
        return ok

    counts: dict[Cell, tuple[int, int]] = {}
    memory = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    start = time.perf_counter()
    made = survey(cells, counts, trials, attempt, np.random.default_rng(seed),
                  order=lambda c: (c.moved[1:], c.target[1:]))
    wall = time.perf_counter() - start
    return {"wall": wall, "built": built, "made": made, "failed": failed, "physics": tabletops.physics_trials,
            "memory": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - memory}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="noisy-towers")
    parser.add_argument("--trials", type=int, default=1000, help="survey trials per arm and repeat")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.trials < 1 or args.repeats < 1:
        print("error: bench_survey.py: --trials and --repeats must be >= 1", file=sys.stderr)
        raise SystemExit(2)
    scene = load_scene(resolve_scene_path(args.scenario))
    arms = {"recolour": True, "per colouring": False}
    runs: dict[str, list[dict]] = {name: [] for name in arms}
    context = multiprocessing.get_context("spawn")
    for repeat in range(args.repeats):
        for name, recolour in (arms.items() if repeat % 2 == 0 else reversed(arms.items())):
            with context.Pool(1) as pool:
                runs[name].append(pool.apply(run_arm, (args.scenario, args.trials, args.seed, recolour)))

    def median(name: str, key: str) -> float:
        return statistics.median(r[key] for r in runs[name])

    print(f"{args.scenario} ({len(scene.blocks)} blocks), a survey of {args.trials} trials, seed {args.seed}, "
          f"{args.repeats} repeats (medians; memory: the peak's growth during the survey)")
    print(f"{'':24} {'wall s':>8} {'built':>7} {'puts/s':>8} {'failed':>7} {'memory MB':>10}")
    for name in arms:
        wall = median(name, "wall")
        print(f"{name:24} {wall:8.1f} {median(name, 'built'):7.0f} {median(name, 'physics') / wall:8.1f} "
              f"{median(name, 'failed'):7.0f} {median(name, 'memory'):10.0f}")
    print(f"wall time recolour / per colouring: {median('recolour', 'wall') / median('per colouring', 'wall'):.2f}")


if __name__ == "__main__":
    main()
