"""The cost of Rerun telemetry: the demo's wall time with ``--rerun off`` and ``--rerun save``.

Runs the seed scenario alternately in both modes (``--repeats`` times each, the
same seed), prints the median wall times, their ratio (goal: logging costs at
most 20% extra) and the recording's size (goal: well under 50 MB).

    .venv/bin/python benchmarks/bench_telemetry.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from tabletop.closed_loop import RunOptions, run_to_dir
from tabletop.scenario import load_scene, resolve_scene_path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--scenario", default="seed-triangle")
    args = parser.parse_args()
    scene = load_scene(resolve_scene_path(args.scenario))
    times: dict[str, list[float]] = {"off": [], "save": []}
    size = 0
    with tempfile.TemporaryDirectory() as tmp:
        run_to_dir(scene, Path(tmp) / "warmup", RunOptions(rerun="off"))  # imports, probe cache
        for i in range(args.repeats):
            for mode in ("off", "save"):
                out = Path(tmp) / f"{mode}{i}"
                start = time.perf_counter()
                run_to_dir(scene, out, RunOptions(rerun=mode))
                times[mode].append(time.perf_counter() - start)
                if mode == "save":
                    size = (out / "run.rrd").stat().st_size
    off, save = statistics.median(times["off"]), statistics.median(times["save"])
    print(f"{'mode':<6} {'median s':>9}  runs")
    for mode in ("off", "save"):
        print(f"{mode:<6} {statistics.median(times[mode]):>9.2f}  {' '.join(f'{t:.2f}' for t in times[mode])}")
    print(f"telemetry overhead: {save / off:.2f}x (goal <= 1.20x); recording {size / 1e6:.2f} MB (goal < 50 MB)")


if __name__ == "__main__":
    main()
