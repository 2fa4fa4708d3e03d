"""Planning and legal-action benchmark for the knowledge base (issue 3).

Part 1, shortest plans on random blocks-world instances (random start, random
complete goal configuration) of 6 to 14 blocks, side by side:

* ``kb``: ``KnowledgeBase.plan`` in this process (grounding + incremental solving);
* ``tabletop``: the whole ``tabletop plan FILE --json`` process (interpreter start,
  imports, scenario loading, grounding, solving);
* ``fd``: the whole Fast Downward process, A* with LM-cut (``astar(lmcut())``, the
  ``up-fast-downward`` wheel's driver, translator and search), on the same instance
  written as PDDL by ``unified-planning``.

Each instance runs both processes alternately ``--repeats`` times (a tool whose run takes
longer than ``--repeat-budget`` seconds runs once) and compares medians. Both must report
the same optimal length; each plan is also replayed and checked against the goal. The
goal of issue 3: ``tabletop`` at most 0.5x Fast Downward. Printed: per-instance and
per-size ratios, the median ratio over all instances, and the ratio of the totals.

Part 2, legal-action latency: ``KnowledgeBase.legal_actions`` on distinct states of a
random walk (median after a warm-up, per-state cache disabled) against a fresh clingo
``Control`` per query (``legal_actions_one_shot``, on every 20th state, interleaved), and
their ratio. Goal: median
<= 1 ms and >= 10x faster.

Run: ``.venv/bin/python benchmarks/bench_plan.py`` (needs the ``bench`` extra:
``pip install -e '.[bench]'``). Options: ``--sizes 6,8,10,12,14 --instances 3 --seed 0 --repeats 5``.
Medians are quoted; timings are wall-clock on whatever machine runs this.
"""

from __future__ import annotations

import argparse
import compileall
import importlib.util
import itertools
import json
import math
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from kb.knowledge_base import KnowledgeBase, legal_actions_one_shot
from kb.rules import parse_rules
from kb.types import TABLE, Action, Block, Goal, State

TABLETOP = Path(sys.executable).parent / "tabletop"


@dataclass(frozen=True)
class Instance:
    blocks: tuple[Block, ...]
    initial: State
    goal: State


def random_state(names: list[str], rng: np.random.Generator) -> State:
    """A uniformly random blocks-world state (as in Slaney & Thiebaux's bwstates).

    The number of towers k is drawn with probability proportional to the Lah number
    L(n,k) = C(n-1,k-1) n!/k!; a random permutation cut at k-1 random places gives
    k towers, and every set of towers arises from the same number of (permutation, cuts).
    """
    n = len(names)
    weights = [math.comb(n - 1, k - 1) * math.factorial(n) // math.factorial(k) for k in range(1, n + 1)]
    total = sum(weights)
    k = int(rng.choice(np.arange(1, n + 1), p=[w / total for w in weights]))
    order = [str(b) for b in rng.permutation(names)]
    cuts = sorted(int(c) for c in rng.choice(np.arange(1, n), size=k - 1, replace=False)) if k > 1 else []
    mapping: dict[str, str] = {}
    for lo, hi in zip([0, *cuts], [*cuts, n]):
        tower = order[lo:hi]
        mapping[tower[0]] = TABLE
        for below, above in itertools.pairwise(tower):
            mapping[above] = below
    return State.from_mapping(mapping)


def random_instance(n: int, rng: np.random.Generator) -> Instance:
    names = [f"b{i}" for i in range(1, n + 1)]
    blocks = tuple(Block(name, "red", "square") for name in names)
    initial = random_state(names, rng)
    goal = random_state(names, rng)
    while goal == initial:
        goal = random_state(names, rng)
    return Instance(blocks, initial, goal)


def scenario_toml(inst: Instance, name: str) -> str:
    lines = [f'name = "{name}"', ""]
    for b in inst.blocks:
        lines += ["[[block]]", f'name = "{b.name}"', f'color = "{b.color}"', f'shape = "{b.shape}"', ""]
    lines.append("[initial]")
    lines += [f'{b} = "{loc}"' for b, loc in inst.initial.on]
    lines += ["", "[goal]", "on = { " + ", ".join(f'{b} = "{loc}"' for b, loc in inst.goal.on) + " }", ""]
    return "\n".join(lines)


def pddl_files(inst: Instance, folder: Path) -> tuple[Path, Path]:
    """The instance as a unified-planning problem, written as PDDL (3-operator blocks world)."""
    from unified_planning.io import PDDLWriter
    from unified_planning.shortcuts import (
        BoolType,
        Equals,
        Fluent,
        InstantaneousAction,
        Not,
        Object,
        Problem,
        UserType,
    )

    block_t = UserType("block")
    on = Fluent("on", BoolType(), x=block_t, y=block_t)
    on_table = Fluent("ontable", BoolType(), x=block_t)
    clear = Fluent("clear", BoolType(), x=block_t)

    b_to_b = InstantaneousAction("move_b_to_b", b=block_t, src=block_t, dst=block_t)
    b, src, dst = b_to_b.parameters
    b_to_b.add_precondition(clear(b))
    b_to_b.add_precondition(clear(dst))
    b_to_b.add_precondition(on(b, src))
    b_to_b.add_precondition(Not(Equals(b, dst)))
    b_to_b.add_precondition(Not(Equals(src, dst)))
    b_to_b.add_effect(on(b, dst), True)
    b_to_b.add_effect(on(b, src), False)
    b_to_b.add_effect(clear(src), True)
    b_to_b.add_effect(clear(dst), False)

    b_to_t = InstantaneousAction("move_b_to_t", b=block_t, src=block_t)
    b, src = b_to_t.parameters
    b_to_t.add_precondition(clear(b))
    b_to_t.add_precondition(on(b, src))
    b_to_t.add_effect(on_table(b), True)
    b_to_t.add_effect(on(b, src), False)
    b_to_t.add_effect(clear(src), True)

    t_to_b = InstantaneousAction("move_t_to_b", b=block_t, dst=block_t)
    b, dst = t_to_b.parameters
    t_to_b.add_precondition(clear(b))
    t_to_b.add_precondition(clear(dst))
    t_to_b.add_precondition(on_table(b))
    t_to_b.add_precondition(Not(Equals(b, dst)))
    t_to_b.add_effect(on(b, dst), True)
    t_to_b.add_effect(on_table(b), False)
    t_to_b.add_effect(clear(dst), False)

    problem = Problem("blocks")
    for fluent in (on, on_table, clear):
        problem.add_fluent(fluent, default_initial_value=False)
    problem.add_actions([b_to_b, b_to_t, t_to_b])
    objects = {blk.name: Object(blk.name, block_t) for blk in inst.blocks}
    problem.add_objects(list(objects.values()))
    covered = {loc for _, loc in inst.initial.on}
    for name, loc in inst.initial.on:
        problem.set_initial_value(on_table(objects[name]) if loc == TABLE else on(objects[name], objects[loc]), True)
        if name not in covered:
            problem.set_initial_value(clear(objects[name]), True)
    for name, loc in inst.goal.on:
        problem.add_goal(on_table(objects[name]) if loc == TABLE else on(objects[name], objects[loc]))
    writer = PDDLWriter(problem)
    domain, task = folder / "domain.pddl", folder / "problem.pddl"
    writer.write_domain(str(domain))
    writer.write_problem(str(task))
    return domain, task


def fd_driver() -> Path:
    return Path(str(resources.files("up_fast_downward") / "downward" / "fast-downward.py"))


def fd_command(domain: Path, task: Path, plan_file: Path) -> list[str]:
    return [sys.executable, str(fd_driver()), "--plan-file", str(plan_file), "--log-level", "warning",
            str(domain), str(task), "--search", "astar(lmcut())"]


def run_fast_downward(domain: Path, task: Path, folder: Path, timeout: float) -> tuple[float, list[Action] | None]:
    """Wall time of the whole Fast Downward process and its plan (as puts), or None on timeout."""
    plan_file = folder / "fd.plan"
    plan_file.unlink(missing_ok=True)
    start = time.perf_counter()
    try:
        proc = subprocess.run(fd_command(domain, task, plan_file), check=False, capture_output=True, text=True,
                              timeout=timeout, cwd=folder)
    except subprocess.TimeoutExpired:
        return time.perf_counter() - start, None
    elapsed = time.perf_counter() - start
    if proc.returncode != 0 or not plan_file.exists():
        raise RuntimeError(f"Fast Downward failed ({proc.returncode}): {proc.stdout[-400:]} {proc.stderr[-400:]}")
    actions = []
    for line in plan_file.read_text().splitlines():
        line = line.strip()
        if not line.startswith("("):
            continue
        parts = line.strip("()").split()
        op, args = parts[0], parts[1:]
        if op == "move_b_to_t":
            actions.append(Action(args[0], TABLE))
        else:
            actions.append(Action(args[0], args[-1]))
    return elapsed, actions


def run_tabletop(toml: Path) -> tuple[float, dict]:
    start = time.perf_counter()
    proc = subprocess.run([str(TABLETOP), "plan", str(toml), "--json"], capture_output=True, text=True, check=True)
    elapsed = time.perf_counter() - start
    return elapsed, json.loads(proc.stdout)


def process_time(cmd: list[str], repeats: int) -> float:
    """Median wall time of ``repeats`` runs of a short command."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def replay(inst: Instance, actions: list[Action]) -> bool:
    """Check a plan with the plain semantics of the domain (clear block, clear target)."""
    state = inst.initial
    for a in actions:
        if a.block == a.target or state.location(a.block) == a.target:
            return False
        if not state.is_clear(a.block) or not state.is_clear(a.target):
            return False
        state = state.apply(a)
    return Goal("on", relations=inst.goal.on).satisfied(state)


def bench_startup(repeats: int) -> None:
    """What a process costs before it plans: the interpreter, clingo, and both tools on a 1-block task."""
    one = Instance((Block("b1", "red", "square"),), State.from_mapping({"b1": TABLE}), State.from_mapping({"b1": TABLE}))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        toml = folder / "one.toml"
        toml.write_text(scenario_toml(one, "one-block"))
        domain, task = pddl_files(one, folder)
        rows = [
            ("python -c pass (interpreter + site)", process_time([sys.executable, "-c", "pass"], repeats)),
            ("python -c 'import clingo'", process_time([sys.executable, "-c", "import clingo"], repeats)),
            ("tabletop plan, 1 block", process_time([str(TABLETOP), "plan", str(toml), "--json"], repeats)),
            ("Fast Downward, 1 block", process_time(fd_command(domain, task, folder / "fd.plan"), repeats)),
        ]
    print(f"Part 0: start-up floors (median of {repeats} processes)")
    for label, seconds in rows:
        print(f"  {label:<38} {seconds * 1000:7.1f} ms")
    print(f"  floor ratio tabletop/fd on 1 block: {rows[2][1] / rows[3][1]:.2f}")
    print()


def bench_planning(sizes: list[int], instances: int, seed: int, fd_timeout: float, repeats: int,
                   repeat_budget: float) -> None:
    """Each instance: ``tabletop plan`` and Fast Downward alternately, ``repeats`` times (a tool
    whose single run takes longer than ``repeat_budget`` seconds runs once), medians compared."""
    rng = np.random.default_rng(seed)
    print(f"Part 1: shortest plans, random instances (random start, random complete goal); "
          f"median of up to {repeats} runs per process")
    print(f"{'n':>3} {'#':>2} {'len kb':>6} {'len fd':>6} {'kb in-proc':>10} {'tabletop':>9} {'fd proc':>9}"
          f" {'ratio':>6}")
    ratios: list[float] = []
    per_size: dict[int, list[tuple[float, float, float]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for n in sizes:
            for i in range(instances):
                inst = random_instance(n, rng)
                kb = KnowledgeBase(inst.blocks, time_limit_s=max(60.0, fd_timeout))
                result = kb.plan(inst.initial, Goal("on", relations=inst.goal.on))
                assert result.reachable and replay(inst, list(result.actions)), "kb plan does not reach the goal"
                toml = folder / f"inst-{n}-{i}.toml"
                toml.write_text(scenario_toml(inst, f"random-{n}-{i}"))
                domain, task = pddl_files(inst, folder)
                cli_times: list[float] = []
                fd_times: list[float] = []
                fd_plan: list[Action] | None = []
                for _ in range(repeats):
                    if not cli_times or cli_times[0] < repeat_budget:
                        cli_time, payload = run_tabletop(toml)
                        assert payload["horizon"] == result.horizon, (payload, result)
                        cli_times.append(cli_time)
                    if fd_plan is not None and (not fd_times or fd_times[0] < repeat_budget):
                        fd_time, fd_plan = run_fast_downward(domain, task, folder, fd_timeout)
                        fd_times.append(fd_time)
                cli_time, fd_time = statistics.median(cli_times), statistics.median(fd_times)
                ratio = cli_time / fd_time
                if fd_plan is None:
                    fd_len = "t/o"
                    note = f" (fd timed out after {fd_timeout:g} s: ratio is an upper bound)"
                else:
                    assert replay(inst, fd_plan), "Fast Downward plan does not reach the goal"
                    fd_len = str(len(fd_plan))
                    if len(fd_plan) != len(result.actions):
                        raise AssertionError(f"optimal lengths differ: kb {len(result.actions)}, fd {len(fd_plan)}")
                    note = ""
                ratios.append(ratio)
                per_size.setdefault(n, []).append((result.solve_time_s, cli_time, fd_time))
                print(f"{n:>3} {i:>2} {len(result.actions):>6} {fd_len:>6} {result.solve_time_s:>9.3f}s"
                      f" {cli_time:>8.3f}s {fd_time:>8.3f}s {ratio:>6.2f}{note}", flush=True)
    print("medians per size (kb in-process / tabletop process / fd process, seconds; ratio tabletop/fd):")
    for n, rows in per_size.items():
        kb_m = statistics.median(r[0] for r in rows)
        cli_m = statistics.median(r[1] for r in rows)
        fd_m = statistics.median(r[2] for r in rows)
        print(f"  n={n:>2}: {kb_m:.3f} / {cli_m:.3f} / {fd_m:.3f}   ratio {cli_m / fd_m:.2f}")
    cli_total = sum(r[1] for rows in per_size.values() for r in rows)
    fd_total = sum(r[2] for rows in per_size.values() for r in rows)
    print(f"median ratio over all instances: {statistics.median(ratios):.2f} (goal <= 0.50)")
    print(f"whole benchmark: tabletop {cli_total:.2f} s, fd {fd_total:.2f} s, ratio {cli_total / fd_total:.2f}")
    print()


def bench_legal(sizes: list[int], seed: int, warmup: int = 200, queries: int = 2000, fresh: int = 100) -> None:
    rng = np.random.default_rng(seed + 1)
    triangle = parse_rules("-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I).\n"
                           "-occurs(put(X,Y),I) :- block(X), block(Y), holds(on(Y,Z),I), block_size(Z,small), "
                           "step(I).", source="bench")
    print("Part 2: legal_actions latency (distinct states of a random walk; per-state cache off)")
    print(f"{'n':>3} {'ground once':>12} {'fresh Control':>14} {'ratio':>7}")
    shapes = ("square", "rectangle", "triangle")
    sizes_attr = ("small", "medium", "large")
    for n in sizes:
        blocks = tuple(Block(f"b{i}", "red", shapes[i % 3], sizes_attr[(i // 3) % 3]) for i in range(1, n + 1))
        kb = KnowledgeBase(blocks, triangle, legal_cache_size=0)
        state = State.all_on_table([b.name for b in blocks])
        states = []
        for _ in range(warmup + queries):
            states.append(state)
            moves = [a for a in _domain_moves(state)]
            state = state.apply(moves[int(rng.integers(0, len(moves)))])
        for s in states[:warmup]:
            kb.legal_actions(s)
        # Interleaved: every (queries // fresh)-th state is also asked of a fresh Control, so a
        # burst of load on this noisy machine falls on both columns alike.
        times, fresh_times = [], []
        every = max(1, queries // fresh)
        for k, s in enumerate(states[warmup:]):
            t0 = time.perf_counter()
            answer = kb.legal_actions(s)
            times.append(time.perf_counter() - t0)
            if k % every == 0:
                t0 = time.perf_counter()
                got = legal_actions_one_shot(blocks, triangle, s)
                fresh_times.append(time.perf_counter() - t0)
                assert got == answer
        med, med_fresh = statistics.median(times), statistics.median(fresh_times)
        print(f"{n:>3} {med * 1e3:>10.3f}ms {med_fresh * 1e3:>12.3f}ms {med_fresh / med:>6.1f}x")
    print("goal: ground-once median <= 1 ms and >= 10x faster than a fresh Control")


def _domain_moves(state: State) -> list[Action]:
    names = state.blocks
    return [Action(b, loc) for b in names for loc in (TABLE, *names)
            if loc != b and state.location(b) != loc and state.is_clear(b) and state.is_clear(loc)]


def bytecode() -> None:
    """Byte-compile the in-tree packages, as an installed wheel is (``make venv`` does the same):
    with PYTHONDONTWRITEBYTECODE set, an editable install would otherwise compile on every start."""
    root = Path(__file__).resolve().parent.parent
    for package in ("kb", "tabletop"):
        compileall.compile_dir(root / package, quiet=1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="6,8,10,12,14")
    parser.add_argument("--instances", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--fd-timeout", type=float, default=300.0)
    parser.add_argument("--repeats", type=int, default=5, help="process runs per instance and tool (median)")
    parser.add_argument("--repeat-budget", type=float, default=3.0,
                        help="a tool whose first run takes longer than this (seconds) runs once")
    parser.add_argument("--legal-sizes", default="6,10,14")
    parser.add_argument("--skip-planning", action="store_true")
    args = parser.parse_args()
    if not args.skip_planning and any(importlib.util.find_spec(m) is None
                                      for m in ("unified_planning", "up_fast_downward")):
        parser.exit(2, "error: the comparison with Fast Downward needs the bench extra: "
                       ".venv/bin/pip install -e '.[bench]' (or --skip-planning for the legal-action part)\n")
    if not args.skip_planning:
        bytecode()
        bench_startup(max(args.repeats, 10))
        bench_planning([int(x) for x in args.sizes.split(",")], args.instances, args.seed, args.fd_timeout,
                       args.repeats, args.repeat_budget)
    bench_legal([int(x) for x in args.legal_sizes.split(",")], args.seed)


if __name__ == "__main__":
    main()
