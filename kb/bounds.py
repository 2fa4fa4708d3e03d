"""Lower bounds on the length of blocks-world plans: the horizons the planner may skip.

Pure Python, no clingo. The bounds hold for the plain blocks world (a put needs a
clear block and a clear target), so they hold under any rule set as well: rules only
forbid puts. The planner starts its incremental search at :func:`moves_lower_bound`
instead of at step 0; a bound that is too high would cost optimality, which the
breadth-first tests in ``tests/kb`` guard.

For ``on`` and ``tower`` goals (Gupta & Nau 1992; Slaney & Thiebaux 2001):

* every block in :func:`must_move` moves at least once;
* a block that moves exactly once moves straight to its final place. Among such
  blocks, "u's move comes before v's" holds when u starts above v, when u starts
  above v's goal support, and when v's goal support is u (it must be in place first).
  A cycle of these precedences is impossible, so one block of every cycle moves twice:
  each of a set of vertex-disjoint cycles adds one move to the bound.
"""

from __future__ import annotations

from collections.abc import Iterable

from kb.types import TABLE, State


def moves_lower_bound(state: State, relations: Iterable[tuple[str, str]], one_tower: bool) -> int:
    """How many puts any plan from ``state`` needs at least.

    ``relations`` are the goal's ``on(B,L)`` pairs; ``one_tower`` is ``stack_all``,
    for which every block outside the tallest tower must move.
    """
    towers = state.towers()
    if one_tower:
        return len(state.on) - max((len(t) for t in towers), default=0)
    goal = dict(relations)
    movers = must_move(state, goal)
    return len(movers) + _disjoint_cycles(_precedence(towers, goal, movers))


def must_move(state: State, goal: dict[str, str]) -> set[str]:
    """The blocks every plan moves at least once.

    A block must move when its goal relation does not hold, when it stands on a block
    that another block must rest on, or when it stands above a block that must move.
    """
    where = state.as_dict()
    top_of = {loc: b for b, loc in state.on if loc != TABLE}
    seeds: set[str] = set()
    for block, loc in goal.items():
        if where[block] != loc:
            seeds.add(block)
        if loc != TABLE and top_of.get(loc, block) != block:
            seeds.add(top_of[loc])
    movers: set[str] = set()
    for tower in state.towers():
        for height, block in enumerate(tower):
            if block in seeds:
                movers.update(tower[height:])
                break
    return movers


def _precedence(towers: list[list[str]], goal: dict[str, str], movers: set[str]) -> dict[str, set[str]]:
    """u -> v: if both move once, u's only move comes before v's (see the module text)."""
    above: dict[str, list[str]] = {}  # block -> the blocks above it at the start
    for tower in towers:
        for height, block in enumerate(tower):
            above[block] = tower[height + 1:]
    edges: dict[str, set[str]] = {b: set() for b in movers}
    for v in movers:
        for u in above[v]:  # u must be gone before v can move
            edges[u].add(v)
        support = goal.get(v, TABLE)
        if support == TABLE:
            continue
        for u in above[support]:  # support must be clear when v lands (u may be v itself)
            if u in movers:
                edges[u].add(v)
        if support in movers:  # support must be in its final place before v lands on it
            edges[support].add(v)
    return edges


def _disjoint_cycles(edges: dict[str, set[str]]) -> int:
    """The size of a set of vertex-disjoint cycles (greedy: a shortest cycle first, each time)."""
    alive = set(edges)
    count = 0
    while True:
        cycle = _shortest_cycle(edges, alive)
        if cycle is None:
            return count
        alive -= cycle
        count += 1


def _shortest_cycle(edges: dict[str, set[str]], alive: set[str]) -> set[str] | None:
    best: list[str] | None = None
    for start in sorted(alive):
        # breadth-first from start back to start, inside alive
        parent: dict[str, str] = {}
        frontier = [start]
        found = None
        while frontier and found is None:
            nxt = []
            for u in frontier:
                for v in sorted(edges[u] & alive):
                    if v == start:
                        found = u
                        break
                    if v not in parent:
                        parent[v] = u
                        nxt.append(v)
                if found is not None:
                    break
            frontier = nxt
        if found is None:
            continue
        cycle = [found]
        while cycle[-1] != start:
            cycle.append(parent[cycle[-1]])
        if best is None or len(cycle) < len(best):
            best = cycle
            if len(best) == 1:
                break
    return None if best is None else set(best)
