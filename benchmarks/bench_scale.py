"""How learning scales with the number of blocks (issue 12): physics trials, failures, time, F1, memory.

For each size (``--sizes``, default 3,4,6,8,10) one scenario is generated from a single
template: the same hidden rules and the same ``[space]`` at every size, block attributes
drawn from a seeded generator (``--scene-seed``; the scene of a size does not change with the
run seeds), nothing known, goal ``stack_all``, no ``first_plan`` (the KB's first plan is run):

* hidden, declared: a red block may not be put on a blue one (an attribute rule);
* hidden, declared: no block may be put on a smaller one (a relational rule, ``smaller/2``);
* physics alone, undeclared: nothing rests on a triangle;
* ``[space]``: red, blue, green, yellow x square, rectangle, triangle x small, medium, large.

Every generated scene has a tower that obeys all three (so the goal stays reachable: one
triangle, on top; sizes not growing upwards; no red right above a blue), and for each of the
three rules a put of two of its blocks that breaks that rule alone (so each can be learned
apart). The scenes are written to ``OUT/scenes/``.

Conditions, each one ``tabletop run SCENE --out DIR --seed S --rerun off --physics cached``
process per size and seed, run one after another by default (``--jobs 1``: on 2 cores,
parallel runs would spoil the time and memory figures):

* ``relational-focused``: ``--learner relational``, ``[learning] exploration = "focused"``;
* ``relational-epsilon``: ``--learner relational``, ``[learning] exploration = "epsilon"``;
* ``relational-attributes`` (not run unless named): focused, ``[learning] rule_language =
  "attributes"``: the paper's rule language, the baseline of rules about the state (issue 15);
* ``tabular``: ``--learner tabular`` (the paper's Q-learning over concrete states). It is
  skipped at a size ("skipped (cap)") once a tabular run at the previous size took longer than
  ``--tabular-cap-s`` seconds (process wall time) or hit ``--timeout-s``, since its cost grows
  with the state space (and at every size after a skipped one).

Per run, from ``summary.json``: ``physics_trials``, ``physics_failures`` ("-" where the
summary lacks it), ``wall_time_s`` (the closed loop's own time; the scoring probe is apart),
``rule_f1``, ``transition_f1`` ("tF1"), ``probe_time_s`` (the cell and transition probes that score
the run, apart from the loop's time), ``final_plan_succeeded``; and the child process's peak RSS (``os.wait4``'s
``ru_maxrss``: that process alone, not cumulative). Printed: one table, a row per size and a
group of columns per condition (medians over seeds; "plan" counts the seeds whose final plan
succeeded), then the issue's targets beside the figures. Every run's folder (summary.json,
learned.lp, run.log) is kept under ``OUT/runs/``; ``OUT/results.jsonl`` has one line per run.

    .venv/bin/python benchmarks/bench_scale.py [--sizes 3,4,6,8,10] [--seeds 1] [--jobs 1]
        [--tabular-cap-s 300] [--timeout-s 1800] [--out DIR] [--scene-seed 0]
        [--physics-budget N] [--learning-param KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

COLORS = ("red", "blue", "green", "yellow")
SHAPES = ("square", "rectangle", "triangle")
SIZES = ("small", "medium", "large")
RANK = {"small": 0, "medium": 1, "large": 2}
HIDDEN = (
    "-occurs(put(X,Y),I) :- block(X), block_color(X,red), block_color(Y,blue), step(I).",
    "-occurs(put(X,Y),I) :- block(X), block(Y), block_size(X,Z1), block_size(Y,Z2), smaller(Z2,Z1), step(I).",
)
CONDITIONS = ("relational-focused", "relational-epsilon", "tabular")
# the baseline of rules about the state (issue 15): the paper's attribute language, focused exploration
EXTRA_CONDITIONS = ("relational-attributes",)
MAX_BLOCKS = 16  # the table arena's slots

# issue 12's targets
TARGET_TRIALS_8, TARGET_WALL_8, TARGET_TRIALS_10, TARGET_GROWTH, TARGET_MB_10 = 300, 60.0, 400, 2.0, 400.0


class BadOption(Exception):
    pass


class Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2 (argparse prints usage too)
        print(f"error: {message}", file=sys.stderr)
        sys.exit(2)


# -- scenes ------------------------------------------------------------------------------------

Attrs = tuple[str, str, str]  # color, shape, size


def _breaks(x: Attrs, y: Attrs) -> set[str]:
    """The true rules (hidden + physical) that putting x on y breaks."""
    broken = set()
    if y[1] == "triangle":
        broken.add("triangle")
    if x[0] == "red" and y[0] == "blue":
        broken.add("colour")
    if RANK[x[2]] > RANK[y[2]]:
        broken.add("size")
    return broken


def scene_blocks(n: int, scene_seed: int) -> tuple[list[Attrs], list[int]]:
    """Block attributes (b1..bn) and a tower that obeys every rule (block indices, bottom first).

    Rejection sampling from a generator seeded by (scene_seed, n): deterministic across runs
    and machines (``random.Random`` seeded with a str hashes it with SHA-512)."""
    rng = random.Random(f"bench-scale:{scene_seed}:{n}")
    for _ in range(100_000):
        sizes = sorted((rng.choice(SIZES) for _ in range(n)), key=RANK.__getitem__, reverse=True)
        shapes = [rng.choice(SHAPES[:2]) for _ in range(n - 1)] + ["triangle"]
        colors = [rng.choice(COLORS) for _ in range(n)]
        tower = list(zip(colors, shapes, sizes))  # bottom to top
        if any(_breaks(tower[i + 1], tower[i]) for i in range(n - 1)):
            continue
        alone = {frozenset(_breaks(x, y)) for i, x in enumerate(tower) for j, y in enumerate(tower) if i != j}
        if not all(frozenset({r}) in alone for r in ("triangle", "colour", "size")):
            continue
        order = list(range(n))
        rng.shuffle(order)  # names do not give the tower away: tower[k] is block b<order[k]+1>
        blocks: list[Attrs] = [("", "", "")] * n
        for k, idx in enumerate(order):
            blocks[idx] = tower[k]
        return blocks, order
    raise BadOption(f"no scene of {n} blocks satisfies the generator's constraints")


def scene_toml(n: int, scene_seed: int, learning: dict[str, object]) -> str:
    blocks, order = scene_blocks(n, scene_seed)
    tower = ", ".join(f"b{i + 1}" for i in order)
    lines = [f'name = "bench-scale-{n}"',
             (f'description = "bench_scale.py, {n} blocks (scene seed {scene_seed}); a tower that obeys every '
             f'rule: {tower} from the bottom."'), ""]
    for i, (color, shape, size) in enumerate(blocks, 1):
        lines += ["[[block]]", f'name = "b{i}"', f'color = "{color}"', f'shape = "{shape}"',
                  f'size = "{size}"', ""]
    lines += ["[goal]", "stack_all = true", "", "[rules]", "known = []", "hidden = ["]
    lines += [f'    "{rule}",' for rule in HIDDEN]
    lines += ["]   # and physics alone: nothing rests on a triangle", "", "[space]",
              "colors = [" + ", ".join(f'"{c}"' for c in COLORS) + "]",
              "shapes = [" + ", ".join(f'"{s}"' for s in SHAPES) + "]",
              "sizes = [" + ", ".join(f'"{z}"' for z in SIZES) + "]"]
    if learning:
        lines += ["", "[learning]"] + [f"{k} = {json.dumps(v)}" for k, v in learning.items()]
    return "\n".join(lines) + "\n"


# -- runs --------------------------------------------------------------------------------------

@dataclass
class Run:
    condition: str
    size: int
    seed: int
    status: str = "ok"          # ok | failed (rc=N) | timeout | skipped (cap) | skipped (prev. size failed)
    proc_wall_s: float = 0.0    # the child process, start to exit
    peak_mb: float | None = None
    summary: dict = field(default_factory=dict)
    error: str = ""

    def value(self, key: str):
        return self.summary.get(key) if self.status == "ok" else None


def run_child(cmd: list[str], run_dir: Path, timeout_s: float) -> tuple[int | None, float, float]:
    """(exit code or None on timeout, wall seconds, peak RSS in MB) of one child process."""
    run_dir.mkdir(parents=True, exist_ok=True)
    with open(run_dir / "run.log", "wb") as log:
        start = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        timed_out = threading.Event()

        def kill() -> None:
            timed_out.set()
            proc.kill()

        timer = threading.Timer(timeout_s, kill) if timeout_s > 0 else None
        if timer:
            timer.start()
        try:
            _, status, usage = os.wait4(proc.pid, 0)
        finally:
            if timer:
                timer.cancel()
        wall = time.perf_counter() - start
        proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here: Popen must not wait again
    peak_mb = usage.ru_maxrss / 1024.0  # Linux: KiB
    return (None if timed_out.is_set() else proc.returncode), wall, peak_mb


@dataclass(frozen=True)
class Setup:
    tabletop: str
    out: Path
    scene_seed: int
    timeout_s: float
    physics_budget: int | None
    learning: dict[str, object]


def scene_file(setup: Setup, condition: str, n: int) -> Path:
    learning = dict(setup.learning)
    if condition == "relational-attributes":
        learning.update(exploration="focused", rule_language="attributes")
    elif condition.startswith("relational-"):
        learning["exploration"] = condition.removeprefix("relational-")
    path = setup.out / "scenes" / f"bench-scale-{n}-{condition}.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(scene_toml(n, setup.scene_seed, learning))
    return path


def do_run(setup: Setup, condition: str, n: int, seed: int) -> Run:
    run = Run(condition, n, seed)
    run_dir = setup.out / "runs" / condition / f"n{n:02d}" / f"s{seed}"
    (run_dir / "summary.json").unlink(missing_ok=True)  # an older sweep's summary would mislead
    cmd = [setup.tabletop, "run", str(scene_file(setup, condition, n)), "--out", str(run_dir),
           "--seed", str(seed), "--rerun", "off", "--physics", "cached",
           "--learner", "tabular" if condition == "tabular" else "relational"]
    if setup.physics_budget is not None:
        cmd += ["--physics-budget", str(setup.physics_budget)]
    rc, run.proc_wall_s, run.peak_mb = run_child(cmd, run_dir, setup.timeout_s)
    if rc is None:
        run.status, run.error = "timeout", f"killed after {setup.timeout_s:g} s"
    elif rc != 0:
        tail = (run_dir / "run.log").read_text(errors="replace").strip().splitlines()
        run.status, run.error = f"failed (rc={rc})", tail[-1] if tail else ""
    else:
        try:
            run.summary = json.loads((run_dir / "summary.json").read_text())
        except (OSError, ValueError) as exc:
            run.status, run.error = "failed (no summary)", str(exc)
    if run.status == "ok":
        want = "tabular" if condition == "tabular" else "relational"
        if run.summary.get("learner", want) != want:
            run.error = f"summary says learner {run.summary.get('learner')!r}, asked for {want!r}"
    return run


# -- report ------------------------------------------------------------------------------------

def _median(values: list) -> float | None:
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def _cell(runs: list[Run]) -> list[str]:
    """trials, fails, loop s, F1, transition F1, probe s, plan, MB for one size and condition."""
    if not runs:
        return [""] * 8
    if all(r.status.startswith("skipped") for r in runs):
        return [runs[0].status] + [""] * 7
    ok = [r for r in runs if r.status == "ok"]
    if not ok:
        return [runs[0].status] + [""] * 7

    def fmt(key: str, spec: str) -> str:
        m = _median([r.value(key) for r in ok])
        return "-" if m is None else format(m, spec)

    plans = sum(bool(r.value("final_plan_succeeded")) for r in ok)
    mb = _median([r.peak_mb for r in ok])
    return [fmt("physics_trials", ".0f"), fmt("physics_failures", ".0f"), fmt("wall_time_s", ".1f"),
            fmt("rule_f1", ".2f"), fmt("transition_f1", ".2f"), fmt("probe_time_s", ".1f"),
            f"{plans}/{len(runs)}", "-" if mb is None else f"{mb:.0f}"]


def print_table(results: dict[tuple[str, int], list[Run]], conditions: list[str], sizes: list[int]) -> None:
    widths = [7, 6, 6, 5, 5, 7, 4, 5]
    heads = ["trials", "fails", "loop s", "F1", "tF1", "probe s", "plan", "MB"]
    group = sum(widths) + len(widths) - 1
    print(f"{'':>6} | " + " | ".join(f"{c:^{group}}" for c in conditions))
    head = " ".join(f"{h:>{w}}" for h, w in zip(heads, widths))
    print(f"{'blocks':>6} | " + " | ".join(head for _ in conditions))
    print("-" * (9 + (group + 3) * len(conditions)))
    for n in sizes:
        groups = []
        for c in conditions:
            cells = _cell(results.get((c, n), []))
            if cells[0].startswith(("skipped", "failed", "timeout")):
                groups.append(f"{cells[0]:<{group}}")
            else:
                groups.append(" ".join(f"{v:>{w}}" for v, w in zip(cells, widths)))
        print(f"{n:>6} | " + " | ".join(groups))


def print_targets(results: dict[tuple[str, int], list[Run]], conditions: list[str]) -> None:
    def med(c: str, n: int, key: str):
        ok = [r for r in results.get((c, n), []) if r.status == "ok"]
        if key == "peak_mb":
            return _median([r.peak_mb for r in ok])
        if key == "final_plan_succeeded":
            return (all(r.value(key) for r in ok)) if ok else None
        return _median([r.value(key) for r in ok])

    def check(value, good: bool, spec: str = "") -> str:
        if value is None:
            return "n/a"
        text = ("yes" if value else "no") if isinstance(value, bool) else format(value, spec)
        return f"{text} {'ok' if good else 'MISSED'}"

    rows = []
    for label, fn in [
        (f"8 blocks: trials <= {TARGET_TRIALS_8}",
         lambda c: (v := med(c, 8, "physics_trials"), v is not None and v <= TARGET_TRIALS_8, ".0f")),
        (f"8 blocks: loop time <= {TARGET_WALL_8:.0f} s",
         lambda c: (v := med(c, 8, "wall_time_s"), v is not None and v <= TARGET_WALL_8, ".1f")),
        ("8 blocks: rule F1 = 1.0",
         lambda c: (v := med(c, 8, "rule_f1"), v is not None and v >= 1.0, ".2f")),
        ("8 blocks: final plan succeeds",
         lambda c: (v := med(c, 8, "final_plan_succeeded"), bool(v), "")),
        (f"10 blocks: trials <= {TARGET_TRIALS_10}",
         lambda c: (v := med(c, 10, "physics_trials"), v is not None and v <= TARGET_TRIALS_10, ".0f")),
        (f"trials(10) / trials(4) <= {TARGET_GROWTH:g}",
         lambda c: (v := (None if not (med(c, 10, "physics_trials") and med(c, 4, "physics_trials"))
                          else med(c, 10, "physics_trials") / med(c, 4, "physics_trials")),
                    v is not None and v <= TARGET_GROWTH, ".2f")),
        (f"10 blocks: peak RSS <= {TARGET_MB_10:.0f} MB",
         lambda c: (v := med(c, 10, "peak_mb"), v is not None and v <= TARGET_MB_10, ".0f")),
    ]:
        rows.append((label, [check(*fn(c)[:2], fn(c)[2]) for c in conditions]))
    width = max(len(c) for c in conditions) + 2
    print(f"\n{'issue 12 targets':<34}" + "".join(f"{c:>{width}}" for c in conditions))
    for label, cells in rows:
        print(f"{label:<34}" + "".join(f"{v:>{width}}" for v in cells))


# -- main --------------------------------------------------------------------------------------

def _parse_sizes(text: str) -> list[int]:
    try:
        sizes = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise BadOption(f"--sizes: {text!r} is not a comma-separated list of integers") from None
    if not sizes or any(not 3 <= n <= MAX_BLOCKS for n in sizes):
        raise BadOption(f"--sizes: {text!r}: each size must be 3..{MAX_BLOCKS}")
    return sorted(set(sizes))


def _parse_learning(items: list[str]) -> dict[str, object]:
    from kb.errors import InputError
    from learner.config import parse_assignments

    try:
        learning = parse_assignments(items, "--learning-param")
    except InputError as exc:
        raise BadOption(str(exc)) from None
    if "exploration" in learning:
        raise BadOption("--learning-param: exploration is set by the condition")
    return learning


def main() -> int:
    parser = Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="3,4,6,8,10", help="block counts, comma-separated (3..16)")
    parser.add_argument("--seeds", type=int, default=1,
                        help="run seeds 0..K-1 per size and condition (medians)")
    parser.add_argument("--jobs", type=int, default=1,
                        help="runs at once (default 1: honest time and memory)")
    parser.add_argument("--tabular-cap-s", type=float, default=300.0,
                        help="skip tabular at a size once a tabular run at the previous size took longer")
    parser.add_argument("--timeout-s", type=float, default=1800.0,
                        help="kill a run after this long (0: never)")
    parser.add_argument("--out", type=Path, default=None,
                        help="folder for scenes and runs (default: a temp dir)")
    parser.add_argument("--scene-seed", type=int, default=0, help="seed of the scene generator")
    parser.add_argument("--conditions", default=",".join(CONDITIONS),
                        help="a subset of " + ",".join(CONDITIONS + EXTRA_CONDITIONS))
    parser.add_argument("--physics-budget", type=int, default=None, help="passed to tabletop run")
    parser.add_argument("--learning-param", action="append", default=[], metavar="KEY=VALUE",
                        help="written into every scene's [learning] table (e.g. episodes=100)")
    parser.add_argument("--tabletop", default=None, help="the tabletop command (default: beside this python)")
    args = parser.parse_args()

    try:
        sizes = _parse_sizes(args.sizes)
        if args.seeds < 1:
            raise BadOption(f"--seeds: must be >= 1, got {args.seeds}")
        if args.jobs < 1:
            raise BadOption(f"--jobs: must be >= 1, got {args.jobs}")
        if args.tabular_cap_s <= 0:
            raise BadOption(f"--tabular-cap-s: must be > 0, got {args.tabular_cap_s:g}")
        if args.timeout_s < 0:
            raise BadOption(f"--timeout-s: must be >= 0, got {args.timeout_s:g}")
        if args.physics_budget is not None and args.physics_budget < 0:
            raise BadOption(f"--physics-budget: must be >= 0, got {args.physics_budget}")
        conditions = [c.strip() for c in args.conditions.split(",") if c.strip()]
        known = CONDITIONS + EXTRA_CONDITIONS
        if not conditions or any(c not in known for c in conditions):
            raise BadOption(f"--conditions: {args.conditions!r}: choose from {','.join(known)}")
        conditions = [c for c in known if c in conditions]
        learning = _parse_learning(args.learning_param)
        tabletop = args.tabletop or str(Path(sys.executable).with_name("tabletop"))
        if not (Path(tabletop).is_file() or shutil.which(tabletop)):
            raise BadOption(f"--tabletop: {tabletop} not found")
        out = args.out or Path(tempfile.mkdtemp(prefix="bench_scale."))
        if out.exists() and not out.is_dir():
            raise BadOption(f"--out: {out} is not a folder")
        for n in sizes:
            scene_blocks(n, args.scene_seed)
    except BadOption as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2

    out.mkdir(parents=True, exist_ok=True)
    setup = Setup(tabletop, out, args.scene_seed, args.timeout_s, args.physics_budget, learning)
    print(f"sizes {','.join(map(str, sizes))}; seeds 0..{args.seeds - 1}; jobs {args.jobs}; "
          f"tabular cap {args.tabular_cap_s:g} s (process wall time of the previous size); "
          f"timeout {args.timeout_s:g} s; runs in {out}")
    if learning:
        print(f"[learning] overrides: {learning}")
    sys.stdout.flush()

    results: dict[tuple[str, int], list[Run]] = {}
    futures: dict[tuple[str, int, int], Future] = {}
    lock = threading.Lock()
    log = open(out / "results.jsonl", "w")  # noqa: SIM115 - closed in the finally below, written by worker threads

    def record(run: Run) -> Run:
        with lock:
            results.setdefault((run.condition, run.size), []).append(run)
            log.write(json.dumps({"condition": run.condition, "size": run.size, "seed": run.seed,
                                  "status": run.status, "error": run.error,
                                  "proc_wall_s": round(run.proc_wall_s, 3),
                                  "peak_rss_mb": None if run.peak_mb is None else round(run.peak_mb, 1),
                                  "summary": run.summary}) + "\n")
            log.flush()
            if not run.status.startswith("skipped"):
                trials = run.summary.get("physics_trials", "-")
                print(f"  {run.condition:<19} {run.size:>2} blocks seed {run.seed}: {run.status}"
                      f"{', ' + run.error if run.error else ''}; {run.proc_wall_s:.1f} s, "
                      f"{run.peak_mb or 0:.0f} MB, {trials} trials", flush=True)
        return run

    def task(condition: str, n: int, seed: int, previous: list[Future]) -> Run:
        if previous:  # tabular: the previous size's runs decide (submitted earlier, so no deadlock)
            prev = [f.result() for f in previous]
            if any((r.status == "ok" and r.proc_wall_s > args.tabular_cap_s)
                   or r.status in ("timeout", "skipped (cap)") for r in prev):
                return record(Run(condition, n, seed, status="skipped (cap)"))
            if any(r.status != "ok" for r in prev):
                return record(Run(condition, n, seed, status="skipped (prev. size failed)"))
        return record(do_run(setup, condition, n, seed))

    try:
        with ThreadPoolExecutor(max_workers=args.jobs) as pool:
            for i, n in enumerate(sizes):
                for condition in conditions:
                    for seed in range(args.seeds):
                        previous = ([futures[(condition, sizes[i - 1], s)] for s in range(args.seeds)]
                                    if condition == "tabular" and i > 0 else [])
                        futures[(condition, n, seed)] = pool.submit(task, condition, n, seed, previous)
            for f in futures.values():
                f.result()
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        os._exit(130)  # the pool's threads wait on children that got the same SIGINT
    finally:
        log.close()

    print()
    print(f"medians over {args.seeds} seed(s); trials = physics_trials, fails = physics_failures, "
          "loop s = wall_time_s (closed loop, not the scoring probe), plan = final plans that succeeded, "
          "MB = peak RSS of the run's process")
    print_table(results, conditions, sizes)
    print_targets(results, conditions)
    return 0


if __name__ == "__main__":
    sys.exit(main())
