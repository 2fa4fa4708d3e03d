"""The simulated trainer's model of the domain, for its judgments.

The simulated trainer is a person who has watched blocks before: it knows what physics alone does
(a probe with the hidden rules switched off) and the hidden rules it was told
(``TrainerParams.knowledge``), not the others. From that model it computes the optimal distance to
the goal, which puts a rule it knows forbids, and which puts it believes will fail (physics or a
known rule), the ones its advice says "no" to.

The distance is the length of a shortest plan under that model, at most twice the number of blocks
(None beyond: the goal is out of the trainer's reach), found by A* search over states with an
admissible lower bound (``_Bound``), so it is exact. Breadth-first search, its first form, visits up
to the whole state space per query: 394,353 states at eight blocks, 58 million at ten (a feedback
run on ``scale-10`` grew past 12 GB in about half an hour and was stopped). For one tower of every
block (``stack_all``) the bound also proves in one step that no plan exists, which a search proves
only by exhausting the states.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable, Iterable
from typing import NamedTuple

from kb.types import TABLE, Action, Block, Goal, State
from tabletop.truth import rule_cells, truth_cells


class TrainerView(NamedTuple):
    """What the trainer judges a put by, for one scene: its distance to the goal, whether a rule it
    knows forbids it (``feedback.judgment``), and whether it believes the put will fail (its advice)."""

    distance: Callable[[State], int | None]
    forbidden: Callable[[Action, State], bool]
    foresee: Callable[[Action, State], bool]


class TrainerWorld:
    """The simulated person's model of the domain, for its judgments."""

    def __init__(self, scene, physical_truth: dict, known_indices: Iterable[int]) -> None:
        """``physical_truth``: the probe of the scene without its hidden rules."""
        combos = scene.space.combinations()
        hidden = list(scene.hidden_rules)
        self.known_cells = rule_cells([hidden[i] for i in known_indices], combos)
        self.believed = truth_cells(physical_truth) | self.known_cells
        self.goal: Goal = scene.goal

    def for_blocks(self, blocks: tuple[Block, ...]) -> TrainerView:
        """The trainer's judgments for one assignment of attributes to the blocks."""
        attrs = {b.name: b.attrs for b in blocks}

        def fails(action: Action) -> bool:
            return action.target != TABLE and (attrs[action.block], attrs[action.target]) in self.believed

        def forbidden(action: Action, state: State) -> bool:
            return action.target != TABLE and (attrs[action.block], attrs[action.target]) in self.known_cells

        memo: dict[State, int | None] = {}
        bound = _Bound(self.goal, [b.name for b in blocks], lambda x, y: not fails(Action(x, y)))

        def distance(state: State) -> int | None:
            if state not in memo:
                memo[state] = _shortest(state, self.goal, fails, bound, limit=2 * len(blocks))
            return memo[state]

        return TrainerView(distance, forbidden, lambda action, _state: fails(action))


class _Bound:
    """An admissible lower bound on the puts from a state to the goal, None when the goal is out of
    reach (exactly so for ``stack_all``), under the trainer's model: only the puts ``allowed(x, y)``
    (x onto block y) succeed, puts onto the table always do.

    ``stack_all``: the blocks that never move stand as they do and the final tower holds them at its
    bottom, so they are the bottom part of one tower of the state (or none: the base is moved to the
    table); every other block moves at least once and is put, last, onto the block below it in the
    final tower, so the others must form a chain of allowed puts on top of the kept part (a
    Hamiltonian path). ``_chains`` finds, once per scene, every set of blocks that can be chained on
    top of each block, by dynamic programming over sets (2^n x n entries); a state's bound is then the
    fewest blocks outside a keepable part, plus one when a block nothing rests on must move twice
    (``_cost``). ``tower`` and ``on``: the blocks that must move (``_fixed``), exact about
    reachability as well: a plan moves them to the table and builds the goal bottom-up."""

    def __init__(self, goal: Goal, names: list[str], allowed: Callable[[str, str], bool]) -> None:
        self.goal, self.names, self.allowed = goal, sorted(names), allowed
        self.index = {name: i for i, name in enumerate(self.names)}
        self.chains = _chains(self.names, allowed) if goal.kind == "stack_all" else []
        self.full = (1 << len(self.names)) - 1
        # whether some block, as the base, carries all the others (whatever the state)
        self.any_base = bool(self.chains) and any(self.chains[self.full & ~(1 << i)] >> i & 1
                                                  for i in range(len(self.names)))
        # blocks nothing can be put on: one ends the final tower, the last put
        self.tops = [name for name in self.names if not any(allowed(other, name) for other in self.names
                                                            if other != name)]

    def __call__(self, state: State) -> int | None:
        if self.goal.kind != "stack_all":
            return self._fixed(state)
        full = self.full
        best = None  # the fewest puts of any part that can stay; None: no tower can be built
        if self.any_base:
            best = self._cost(state, 0, None)  # some block as the base, every block moved
        for tower in state.towers():
            mask = 0
            for name in tower:
                i = self.index[name]
                mask |= 1 << i
                if self.chains[full & ~mask] >> i & 1:
                    cost = self._cost(state, mask, name)
                    best = cost if best is None else min(best, cost)
        return best

    def _fixed(self, state: State) -> int | None:
        """``tower`` and ``on``: the blocks that must move at least once, None when one of them has a
        goal support it is believed to fail on. A block moves when it is not on its goal support, when
        it stands on a block that moves or on one another block must be put on, and when it stands
        above such a block (bottom-up, per tower); it moves twice when a block under it that moves is
        its goal support or lies under that in the goal (it must leave first, its place cannot be
        ready: the classic deadlock)."""
        wanted = dict(self.goal.on_relations())  # block -> its goal support (a block or the table)
        to_clear = {y for x, y in wanted.items() if y != TABLE and state.location(x) != y}
        moves = 0
        for tower in state.towers():
            moving: list[str] = []  # the blocks of this tower that move, bottom-up so far
            for below, block in zip([TABLE, *tower], tower):
                if moving or below in to_clear or (block in wanted and wanted[block] != below):
                    support = wanted.get(block, TABLE)
                    if support != TABLE and not self.allowed(block, support):
                        return None
                    moves += 1
                    if support != TABLE and any(z in self._beneath(support, wanted) for z in moving):
                        moves += 1  # it leaves before a block its goal place rests on can be in place
                    moving.append(block)
        return moves

    @staticmethod
    def _beneath(block: str, wanted: dict[str, str]) -> list[str]:
        """``block`` and what the goal puts under it, down to the table or a block it says nothing of."""
        chain = [block]
        while chain[-1] in wanted and wanted[chain[-1]] != TABLE and len(chain) <= len(wanted):
            chain.append(wanted[chain[-1]])
        return chain

    def _cost(self, state: State, kept: int, top: str | None) -> int:
        """The puts of a plan that keeps the blocks of ``kept`` (``top`` the highest), at least: one
        per other block, and one more for a block nothing rests on that is not on the table: it must
        leave before what is under it moves (or before the first put onto ``top``, when it stands on
        it), yet its final put is the last one."""
        rest = len(self.names) - kept.bit_count()
        for name in self.tops:
            if kept >> self.index[name] & 1:
                continue
            support = state.location(name)
            if support != TABLE and (rest >= 2 or support == top):
                return rest + 1
        return rest


def _chains(names: list[str], allowed: Callable[[str, str], bool]) -> list[int]:
    """For each set of blocks (a bit mask over ``names``), the blocks it can be chained on top of, one
    allowed put after another (a bit mask; the empty set goes on top of any block)."""
    n = len(names)
    onto = [[allowed(names[r], names[t]) for t in range(n)] for r in range(n)]  # onto[r][t]: r onto t
    chains = [0] * (1 << n)
    chains[0] = (1 << n) - 1
    for mask in range(1, 1 << n):
        tops = 0
        for r in range(n):
            if mask >> r & 1:
                rest = chains[mask & ~(1 << r)]  # r goes on t first, the rest is chained on top of r
                if rest >> r & 1:
                    for t in range(n):
                        if onto[r][t] and not mask >> t & 1:
                            tops |= 1 << t
        chains[mask] = tops
    return chains


def _shortest(start: State, goal: Goal, fails: Callable[[Action], bool], bound: _Bound, *, limit: int
              ) -> int | None:
    """Fewest puts from ``start`` to the goal when the believed-failing puts are avoided (A*, ``bound``
    admissible), None when there is no plan of at most ``limit`` puts."""
    h = bound(start)
    if h is None or h > limit:
        return None
    best = {start: 0}
    frontier = [(h, 0, 0, start)]  # (f, -g: the deepest first among equals, insertion order, state)
    order = 0
    while frontier:
        _f, depth, _, state = heapq.heappop(frontier)
        g = -depth
        if g > best[state]:
            continue  # a shorter way here was found after this entry
        if goal.satisfied(state):
            return g
        for action in _moves(state):
            if fails(action):
                continue
            nxt = state.apply(action)
            if best.get(nxt, limit + 1) <= g + 1:
                continue
            h = bound(nxt)
            if h is None or g + 1 + h > limit:
                continue
            best[nxt] = g + 1
            order += 1
            heapq.heappush(frontier, (g + 1 + h, -(g + 1), order, nxt))
    return None


def _moves(state: State) -> list[Action]:
    blocks = state.blocks
    clear = [b for b in blocks if state.is_clear(b)]
    return [Action(b, loc) for b in clear for loc in (TABLE, *clear)
            if loc != b and state.location(b) != loc]
