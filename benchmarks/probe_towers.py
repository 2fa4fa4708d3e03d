"""How high MuJoCo lets a tower grow: build towers put by put and report the first put that fails.

Physical limits that no declared rule states (issue 15, item 2): for each tower SPEC (block kinds
from the bottom up) and each seed, the blocks start on the table and are stacked one by one with
the simulator the benchmark uses (``tabletop.sim.simulator.Simulator``, seeded placement jitter);
the height the first failing put would have made is printed, or ``ok`` when the tower stood.

    .venv/bin/python benchmarks/probe_towers.py [--jitter 0 0.002] [--seeds 10]
        [--spec square:small*16 cylinder:small*16 square:small*5,square:large ...]

SPEC: comma-separated ``shape:size`` from the bottom up, ``shape:size*N`` for N equal blocks.
"""

from __future__ import annotations

import argparse
import statistics
import time

from kb.types import Action, Block, Goal, State
from tabletop.scenario import Scene, Space
from tabletop.sim.simulator import Simulator

SPECS = ("square:small*16", "rectangle:small*16", "square:medium*16", "cylinder:small*16", "cylinder:medium*16",
         "square:small*5,square:large")


def parse(spec: str) -> list[tuple[str, str]]:
    kinds: list[tuple[str, str]] = []
    for part in spec.split(","):
        kind, _, count = part.partition("*")
        shape, size = kind.split(":")
        kinds += [(shape, size)] * int(count or 1)
    return kinds


def first_failure(kinds: list[tuple[str, str]], jitter: float, seed: int) -> int | None:
    """The tower height the first failing put would have made (None: every put succeeded)."""
    blocks = tuple(Block(f"b{k + 1}", "red", shape, size) for k, (shape, size) in enumerate(kinds))
    names = [b.name for b in blocks]
    scene = Scene(name="probe-towers", blocks=blocks, initial=State.all_on_table(names),
                  goal=Goal("on", relations=((names[1], names[0]),)),
                  space=Space(("red",), tuple(sorted({s for s, _ in kinds})), tuple(sorted({z for _, z in kinds}))))
    simulator = Simulator(scene, seed=seed, jitter=jitter)
    for k in range(1, len(names)):
        if not simulator.execute(Action(names[k], names[k - 1])).succeeded:
            return k + 1
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", nargs="*", default=list(SPECS))
    parser.add_argument("--jitter", nargs="*", type=float, default=[0.0, 0.002])
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args()
    print(f"| tower (bottom up) | jitter m | first failing height per seed 0-{args.seeds - 1} | median | stood | s |")
    print("| --- | --- | --- | --- | --- | --- |")
    for spec in args.spec:
        kinds = parse(spec)
        for jitter in args.jitter:
            started = time.perf_counter()
            heights = [first_failure(kinds, jitter, seed) for seed in range(args.seeds)]
            failed = [h for h in heights if h is not None]
            median = f"{statistics.median(failed):g}" if failed else "-"
            shown = " ".join("ok" if h is None else str(h) for h in heights)
            print(f"| {spec} | {jitter:g} | {shown} | {median} | {len(heights) - len(failed)}/{len(heights)} | "
                  f"{time.perf_counter() - started:.0f} |", flush=True)


if __name__ == "__main__":
    main()
