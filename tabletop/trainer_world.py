"""The simulated trainer's model of the domain, for its judgments.

The simulated trainer is a person who has watched blocks before: it knows what physics alone does
(a probe with the hidden rules switched off) and the hidden rules it was told
(``TrainerParams.knowledge``), not the others. From that model it computes the optimal distance to
the goal by breadth-first search, which puts a rule it knows forbids, and which puts it believes
will fail (physics or a known rule), the ones its advice says "no" to.
"""

from __future__ import annotations

from collections import deque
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

        def distance(state: State) -> int | None:
            if state not in memo:
                memo[state] = _bfs(state, self.goal, fails, limit=2 * len(blocks))
            return memo[state]

        return TrainerView(distance, forbidden, lambda action, _state: fails(action))


def _bfs(start: State, goal: Goal, fails: Callable[[Action], bool], *, limit: int) -> int | None:
    """Fewest puts from ``start`` to the goal when the believed-failing puts are avoided."""
    if goal.satisfied(start):
        return 0
    frontier, seen = deque([(start, 0)]), {start}
    while frontier:
        state, depth = frontier.popleft()
        if depth >= limit:
            continue
        for action in _moves(state):
            if fails(action):
                continue
            nxt = state.apply(action)
            if nxt in seen:
                continue
            if goal.satisfied(nxt):
                return depth + 1
            seen.add(nxt)
            frontier.append((nxt, depth + 1))
    return None


def _moves(state: State) -> list[Action]:
    blocks = state.blocks
    clear = [b for b in blocks if state.is_clear(b)]
    return [Action(b, loc) for b in clear for loc in (TABLE, *clear)
            if loc != b and state.location(b) != loc]
