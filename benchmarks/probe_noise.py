"""Which puts succeed only sometimes: success rates of put kinds under seeded physics variation.

Issue 16, item 1 ("Stochastic physics"): for each put KIND (a moved block onto the top of a
support tower standing on the table) and each physics SETTING (placement jitter, friction and
mass variation, as the scenario keys ``[physics] jitter``, ``friction_variation``,
``mass_variation``), one seeded simulator (``tabletop.sim.simulator.Simulator``) lays the support
tower out, puts the moved block on its top and reads the state back, ``--trials`` times; each
trial's reset draws the blocks' friction and mass anew, each put its own jitter and release spin.
A trial succeeds when the put leaves exactly the intended state (the moved block on the top, the
tower standing). Prints a markdown table: successes / trials per kind and setting, ``*`` marking
the rates in [0.2, 0.8]. With ``--plan``, it also executes whole plans of the ``--scenario`` from
its initial state, under its own ``[physics]`` table, and prints how often each succeeds.

    .venv/bin/python benchmarks/probe_noise.py [--trials 30] [--seed 0]
        [--settings 0.004/0/0 0.006/0.3/0.3] [--scenario noisy-towers]
        [--kind ball:medium@square:small square:large@square:small*4 ...]
        [--plan "put(b3,b2);put(b1,b3)" "put(b2,b3);put(b1,b2)"]

KIND: ``moved@support`` with ``shape:size`` blocks, the support from the bottom up as in
``probe_towers.py`` (comma-separated, ``shape:size*N`` for N equal blocks). SETTING:
``jitter/friction_variation/mass_variation``; ``--scenario`` adds the ``[physics]`` table of a
scenario (a bundled name or a file) as one more setting.
"""

from __future__ import annotations

import argparse
import time

from probe_towers import parse as parse_blocks  # a sibling script: "shape:size*N,..." block specs

from kb.types import Action, Block, Goal, State
from tabletop.scenario import Scene, Space
from tabletop.sim.params import physics_params
from tabletop.sim.simulator import Simulator

KINDS = (
    # a large block onto a small one on the table
    "square:large@cylinder:small", "rectangle:large@cylinder:small", "cylinder:large@cylinder:small",
    "triangle:large@cylinder:small", "square:medium@cylinder:small", "square:large@square:small",
    "cylinder:small@square:large",
    # onto narrow towers
    "square:large@square:small*2", "square:large@square:small*3",
    "triangle:medium@square:large,cylinder:small", "triangle:medium@cylinder:small,square:large",
    # balls
    "ball:medium@square:small", "ball:medium@cylinder:small", "ball:small@cylinder:small",
    "ball:medium@square:medium", "ball:medium@square:medium,square:small",
    # onto a triangle (reference: never)
    "square:medium@triangle:medium",
)
# The probe's own jitter; jitter alone; with each variation; noisy-towers' table.
SETTINGS = ("0.004/0/0", "0.01/0/0", "0.01/0.5/0", "0.01/0/0.5", "0.01/0.5/0.5")
LOW, HIGH = 0.2, 0.8


def kind_scene(kind: str) -> tuple[Scene, State, Action]:
    """The scene of a KIND, the state its trials start from (the support stacked) and the put."""
    moved, _, support = kind.partition("@")
    (moved_geo,) = parse_blocks(moved)
    geos = parse_blocks(support)
    blocks = (*(Block(f"s{k + 1}", "blue", *g) for k, g in enumerate(geos)), Block("x", "red", *moved_geo))
    names = [b.name for b in blocks]
    where = {"x": "table", names[0]: "table", **{names[k]: names[k - 1] for k in range(1, len(geos))}}
    start = State.from_mapping(where)
    scene = Scene(name="probe-noise", blocks=blocks, initial=start, goal=Goal("on", relations=(("x", names[-2]),)),
                  space=Space(("red", "blue"), tuple(sorted({b.shape for b in blocks})),
                              tuple(sorted({b.size for b in blocks}))))
    return scene, start, Action("x", names[len(geos) - 1])


def success_rate(kind: str, jitter: float, friction: float, mass: float, trials: int, seed: int
                 ) -> tuple[int, int]:
    """(successes, layouts that did not stand) over ``trials`` seeded trials of one kind."""
    scene, start, action = kind_scene(kind)
    sim = Simulator(scene, seed=seed, jitter=jitter, friction_variation=friction, mass_variation=mass)
    successes = fallen = 0
    for _ in range(trials):
        if sim.reset(start) != start:
            fallen += 1  # the support tower fell at layout: counts as a failed trial
            continue
        successes += sim.execute(action).succeeded
    return successes, fallen


def plan_rate(scene: Scene, plan: list[Action], trials: int, seed: int) -> tuple[int, list[int]]:
    """(plans that succeeded, failures per step) over ``trials`` executions of ``plan`` from the
    scene's initial state, under the scene's own ``[physics]`` table."""
    p = physics_params(scene.params.get("physics"), scene.source)
    sim = Simulator(scene, seed=seed, jitter=p.jitter, settle_cap_s=p.settle_cap_s, early_settle=p.early_settle)
    ok, failed_at = 0, [0] * len(plan)
    for _ in range(trials):
        sim.reset()
        for k, action in enumerate(plan):
            if not sim.possible(action) or not sim.execute(action).succeeded:
                failed_at[k] += 1
                break
        else:
            ok += 1
    return ok, failed_at


def parse_setting(text: str) -> tuple[float, float, float]:
    jitter, friction, mass = (float(v) for v in text.split("/"))
    return jitter, friction, mass


def load(name: str) -> Scene:
    from tabletop.scenario import bundled_scenarios, load_scene

    return load_scene(bundled_scenarios().get(name, name))


def scenario_setting(name: str) -> tuple[float, float, float]:
    scene = load(name)
    p = physics_params(scene.params.get("physics"), scene.source)
    return p.jitter, p.friction_variation, p.mass_variation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kind", nargs="*", default=list(KINDS))
    parser.add_argument("--settings", nargs="*", default=list(SETTINGS),
                        help="jitter/friction_variation/mass_variation, e.g. 0.004/0.3/0.3")
    parser.add_argument("--scenario", default=None, help="add this scenario's [physics] table as a setting")
    parser.add_argument("--plan", nargs="*", default=[], help='plans of --scenario, e.g. "put(b3,b2);put(b1,b3)"')
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.plan:
        if not args.scenario:
            parser.error("--plan needs --scenario")
        scene = load(args.scenario)
        print(f"| plan of {scene.name} | succeeded | failed at put 1, 2, ... | s |")
        print("| --- | --- | --- | --- |")
        for text in args.plan:
            started = time.perf_counter()
            plan = [Action.parse(a.strip()) for a in text.split(";") if a.strip()]
            ok, failed_at = plan_rate(scene, plan, args.trials, args.seed)
            print(f"| {text} | {ok}/{args.trials} = {ok / args.trials:.2f} | {' '.join(map(str, failed_at))} | "
                  f"{time.perf_counter() - started:.0f} |", flush=True)
        print()
        if not args.kind:
            return
    settings = [parse_setting(s) for s in args.settings]
    if args.scenario:
        settings.append(scenario_setting(args.scenario))
    header = [f"j {j:g} m, f {f:g}, m {m:g}" for j, f, m in settings]
    print(f"| put (moved @ support, bottom up) | {' | '.join(header)} | s |")
    print("| --- |" + " --- |" * (len(settings) + 1))
    uncertain = {h: 0 for h in header}
    for kind in args.kind:
        started = time.perf_counter()
        cells = []
        for (jitter, friction, mass), h in zip(settings, header):
            ok, fallen = success_rate(kind, jitter, friction, mass, args.trials, args.seed)
            rate = ok / args.trials
            mark = "*" if LOW <= rate <= HIGH else ""
            uncertain[h] += bool(mark)
            cells.append(f"{ok}/{args.trials} = {rate:.2f}{mark}" + (f" ({fallen} fell at layout)" if fallen else ""))
        print(f"| {kind} | {' | '.join(cells)} | {time.perf_counter() - started:.0f} |", flush=True)
    print()
    print("kinds with a success rate in [0.2, 0.8]: "
          + ", ".join(f"{h}: {n}" for h, n in uncertain.items()))


if __name__ == "__main__":
    main()
