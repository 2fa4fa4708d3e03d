"""Physics throughput of the tabletop task, next to its baselines, in one run.

Prints, side by side:

* put actions per second through the task (``Simulator.execute``) on the seed
  scene, cycling the paper's two plans (the first fails on the triangle);
* the same number of raw ``mujoco.mj_step`` calls on the same model, replaying
  exactly the same puts: every put's inputs (mocap targets per chunk, weld
  switches, release spin) are recorded while it runs and played back right
  after it with one bare Python ``mj_step`` call per step from a copy of the
  ``MjData`` at the put's start (the replay reproduces the task's final poses
  bit for bit, which the script checks). That is the physical limit; the ratio
  task / raw is the task's overhead (goal <= 1.3), the task's time including
  the recording. Batched ``mj_step(m, d, nstep)`` replay is shown for reference;
* median physics steps per put with early settle vs the fixed settle cap
  (goal: early settle <= 60% of the cap);
* probe speed (cells per second) on the seed scene.

Usage: ``.venv/bin/python benchmarks/bench_physics.py [--rounds N] [--trials K]``
"""

from __future__ import annotations

import argparse
import copy
import statistics
import time

import numpy as np

from kb.types import Action
from tabletop.probe import probe
from tabletop.scenario import load_scene, resolve_scene_path
from tabletop.sim.physics_loop import replay
from tabletop.sim.simulator import Simulator

PLANS = (("put(b3,b2)", "put(b1,b3)"), ("put(b3,b1)", "put(b2,b3)"))


def run_puts(sim: Simulator, rounds: int, compare: bool = False) -> dict:
    """Execute the plans ``rounds`` times; with ``compare``, replay every put right after it.

    Each put runs through the task with its inputs recorded; then the same put is
    replayed from a copy of the ``MjData`` at its start, with one bare ``mj_step``
    per step and again batched. Timing each put and its replay back to back keeps
    both under the same load on a shared machine. Returns wall times, steps per
    put and whether every replay reproduced the task's final qpos exactly.
    """
    data, model = sim.physics.data.ptr, sim.physics.model.ptr
    loop = sim.task.loop
    totals = {"task": 0.0, "raw": 0.0, "batched": 0.0}
    ratios, steps, exact = [], [], True
    for _ in range(rounds):
        for plan in PLANS:
            sim.reset()
            for text in plan:
                start = copy.copy(data) if compare else None
                loop.log = [] if compare else None
                t0 = time.perf_counter()
                outcome = sim.execute(Action.parse(text))
                task = time.perf_counter() - t0
                loop.log, log = None, loop.log
                steps.append(outcome.physics_steps)
                totals["task"] += task
                if not compare:
                    continue
                for kind in ("raw", "batched"):
                    replayed = copy.copy(start)
                    t0 = time.perf_counter()
                    n = replay(model, replayed, log, batched=kind == "batched")
                    wall = time.perf_counter() - t0
                    totals[kind] += wall
                    exact &= n == outcome.physics_steps and bool(np.array_equal(replayed.qpos, data.qpos))
                    if kind == "raw":
                        ratios.append(task / wall)
    return {"wall": totals, "steps": steps, "ratios": ratios, "exact": exact}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=10, help="repetitions of the two seed plans")
    parser.add_argument("--trials", type=int, default=3, help="probe trials per cell")
    args = parser.parse_args()
    scene = load_scene(resolve_scene_path("seed-triangle"))

    run_puts(Simulator(scene), 1)  # warm up
    sim = Simulator(scene)
    result = run_puts(sim, args.rounds, compare=True)
    task_wall, raw_wall, batched_wall = (result["wall"][k] for k in ("task", "raw", "batched"))
    steps = result["steps"]
    puts, total = len(steps), sum(steps)

    fixed = run_puts(Simulator(scene, early_settle=False), max(1, args.rounds // 2))
    early_median = statistics.median(steps)
    fixed_median = statistics.median(fixed["steps"])

    t0 = time.perf_counter()
    truth = probe(scene, trials=args.trials)
    probe_wall = time.perf_counter() - t0
    cells = len(truth["cells"])

    timestep_ms = sim.physics.model.opt.timestep * 1e3
    print(f"seed scene, {puts} puts, {total} physics steps ({timestep_ms:.0f} ms each); "
          f"replays reproduce the task's poses exactly: {result['exact']}")
    print(f"{'':30} {'task':>12} {'raw mj_step':>12} {'task/raw':>9} {'raw batched':>12}")
    print(f"{'wall time (s)':30} {task_wall:12.3f} {raw_wall:12.3f} {task_wall / raw_wall:9.2f} "
          f"{batched_wall:12.3f}")
    print(f"{'puts per second':30} {puts / task_wall:12.1f} {puts / raw_wall:12.1f} {'':9} "
          f"{puts / batched_wall:12.1f}")
    print(f"{'physics steps per second':30} {total / task_wall:12.0f} {total / raw_wall:12.0f} {'':9} "
          f"{total / batched_wall:12.0f}")
    print(f"{'ms per put':30} {task_wall / puts * 1e3:12.2f} {raw_wall / puts * 1e3:12.2f} {'':9} "
          f"{batched_wall / puts * 1e3:12.2f}")
    print(f"{'median task/raw over puts':30} {statistics.median(result['ratios']):12.2f}")
    print("goal: task/raw <= 1.30")
    print()
    print(f"{'':30} {'early settle':>12} {'fixed cap':>12} {'ratio':>9}")
    print(f"{'median physics steps per put':30} {early_median:12.0f} {fixed_median:12.0f} "
          f"{early_median / fixed_median:9.2f}")
    print("goal: early/fixed <= 0.60")
    print()
    forbidden = sum(c["forbidden"] for c in truth["cells"])
    print(f"probe seed scene: {cells} cells x {args.trials} trials ({truth['physics_trials']} puts in physics) "
          f"in {probe_wall:.2f} s = {cells / probe_wall:.1f} cells/s; {forbidden} forbidden")


if __name__ == "__main__":
    main()
