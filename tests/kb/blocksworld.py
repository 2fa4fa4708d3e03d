"""Reference semantics for the kb tests, written independently of the ASP encoding.

A breadth-first search over blocks-world states with the plain domain conditions
(block clear, target clear, not onto itself, not where it already is) and an
optional Python predicate for extra rules; and a seeded random state generator.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from kb.types import TABLE, Action, Goal, State

Allowed = Callable[[Action, State, int], bool]


_MOVES: dict[State, list[tuple[Action, State]]] = {}


def domain_moves(state: State) -> list[Action]:
    return [a for a, _ in _successors(state)]


def _successors(state: State) -> list[tuple[Action, State]]:
    """Every put the plain domain allows, with its result (memoised: it depends on the state only)."""
    found = _MOVES.get(state)
    if found is None:
        where = state.as_dict()
        covered = set(where.values())
        clear = [b for b in where if b not in covered]
        found = []
        for b in clear:
            for loc in (TABLE, *clear):
                if loc != b and where[b] != loc:
                    after = dict(where)
                    after[b] = loc
                    found.append((Action(b, loc), State.from_mapping(after)))
        found.sort()
        _MOVES[state] = found
    return found


def shortest_horizon(start: State, goal: Goal, bound: int, allowed: Allowed | None = None) -> int | None:
    """The fewest steps (idle steps allowed) to a state satisfying ``goal``, or None within ``bound``."""
    frontier = {start}
    for t in range(bound + 1):
        if any(goal.satisfied(s) for s in frontier):
            return t
        nxt = set(frontier)  # idling keeps a state (matters only for step-dependent rules)
        for s in frontier:
            for a, after in _successors(s):
                if allowed is None or allowed(a, s, t):
                    nxt.add(after)
        frontier = nxt
    return None


def fewest_puts(start: State, goal: Goal, horizon: int, allowed: Allowed | None = None) -> int | None:
    """The fewest puts of a plan of ``horizon`` steps (idle steps allowed), or None if there is none."""
    best = {start: 0}  # state -> fewest puts to be in it after t steps
    for t in range(horizon):
        nxt = dict(best)  # idling keeps a state and costs no put
        for s, puts in best.items():
            for a, after in _successors(s):
                if (allowed is None or allowed(a, s, t)) and puts + 1 < nxt.get(after, puts + 2):
                    nxt[after] = puts + 1
        best = nxt
    found = [puts for s, puts in best.items() if goal.satisfied(s)]
    return min(found) if found else None


def replay(start: State, actions: tuple[Action, ...], allowed: Allowed | None = None) -> State | None:
    """The state after ``actions`` (one per step, no idling), or None if one is not allowed."""
    state = start
    for t, a in enumerate(actions):
        if a not in domain_moves(state) or (allowed is not None and not allowed(a, state, t)):
            return None
        state = state.apply(a)
    return state


def random_state(names: list[str], rng: np.random.Generator) -> State:
    """Blocks in random order, each started on the table or put on a random tower top."""
    mapping: dict[str, str] = {}
    towers: list[list[str]] = []
    for b in rng.permutation(names):
        b = str(b)
        k = int(rng.integers(0, len(towers) + 1))
        if k == len(towers):
            towers.append([b])
            mapping[b] = TABLE
        else:
            mapping[b] = towers[k][-1]
            towers[k].append(b)
    return State.from_mapping(mapping)
