"""The trainer's model of the domain: its distance to the goal is a shortest plan's length (A* with an
admissible bound), the same as breadth-first search finds, and fast where that search is hopeless."""

from __future__ import annotations

from collections import deque

import pytest

from kb.types import TABLE, Action, Block, Goal, State
from tabletop import trainer_world
from tabletop.transition_probe import all_states

BLOCKS = (Block("b1", "red", "square", "large"), Block("b2", "blue", "triangle", "medium"),
          Block("b3", "green", "cylinder", "small"), Block("b4", "red", "square", "small"),
          Block("b5", "blue", "rectangle", "large"))
NAMES = [b.name for b in BLOCKS]
ATTRS = {b.name: b.attrs for b in BLOCKS}
# believed to fail: anything onto the triangle, and the large square onto the small one
BELIEVED = ({(ATTRS[x], ATTRS["b2"]) for x in NAMES if x != "b2"} | {(ATTRS["b1"], ATTRS["b4"])})
TWO_TOPS = BELIEVED | {(ATTRS[x], ATTRS["b3"]) for x in NAMES if x != "b3"}  # nothing on b3 either


def view(goal: Goal, believed: set, blocks=BLOCKS) -> trainer_world.TrainerView:
    world = trainer_world.TrainerWorld.__new__(trainer_world.TrainerWorld)
    world.known_cells, world.believed, world.goal = set(), set(believed), goal
    return world.for_blocks(blocks)


def breadth_first(start: State, goal: Goal, believed: set, limit: int) -> int | None:
    """The reference: fewest puts by breadth-first search over every state (the distance's first form)."""
    frontier, seen = deque([(start, 0)]), {start}
    while frontier:
        state, depth = frontier.popleft()
        if goal.satisfied(state):
            return depth
        if depth >= limit:
            continue
        clear = [b for b in state.blocks if state.is_clear(b)]
        for b in clear:
            for loc in (TABLE, *clear):
                if loc == b or state.location(b) == loc or (loc != TABLE and (ATTRS[b], ATTRS[loc]) in believed):
                    continue
                nxt = state.apply(Action(b, loc))
                if nxt not in seen:
                    seen.add(nxt)
                    frontier.append((nxt, depth + 1))
    return None


@pytest.mark.parametrize("believed", [BELIEVED, TWO_TOPS, set()], ids=["one-top", "two-tops", "nothing-fails"])
@pytest.mark.parametrize("goal", [Goal("stack_all"), Goal("tower", blocks=("b4", "b1", "b3", "b5", "b2")),
                                  Goal("on", relations=(("b3", "b1"), ("b2", "b4")))], ids=["stack", "tower", "on"])
def test_the_distance_is_the_breadth_first_one_from_every_state(goal, believed) -> None:
    states = list(all_states(NAMES))
    assert len(states) == 501  # the 5-block states
    distance = view(goal, believed).distance
    found = [distance(s) for s in states]
    assert found == [breadth_first(s, goal, believed, 10) for s in states]
    bound = trainer_world._Bound(goal, NAMES, lambda x, y: (ATTRS[x], ATTRS[y]) not in believed)
    lower = [bound(s) for s in states]
    assert all(h is not None and h <= d for h, d in zip(lower, found) if d is not None)  # admissible
    assert [h is None for h in lower] == [d is None for d in found]  # exact about reachability
    assert sum(h == d for h, d in zip(lower, found)) > 0.6 * len(states)  # and tight, mostly
    assert 0 in found and (believed == TWO_TOPS or max(d for d in found if d is not None) >= 4)
    if goal.kind == "tower" and believed == BELIEVED:  # it needs b1 (large) on b4 (small): believed to fail
        standing = State.from_mapping({**{n: TABLE for n in NAMES}, "b1": "b4"})
        assert found[states.index(State.all_on_table(NAMES))] is None and distance(standing) == 3
    if goal.kind == "stack_all":  # two blocks nothing rests on: only where one already stands on the other
        assert (None in found) is (believed == TWO_TOPS)


def test_ten_blocks_take_moments_not_the_state_space() -> None:
    """Breadth-first search would visit up to 58 million states per query here."""
    blocks = (*(Block(f"c{k}", "red", "square", "medium") for k in range(9)), Block("t", "blue", "triangle", "medium"))
    names = [b.name for b in blocks]
    believed = {(b.attrs, blocks[-1].attrs) for b in blocks}  # nothing rests on the triangle
    distance = view(Goal("stack_all"), believed, blocks).distance
    assert distance(State.all_on_table(names)) == 9
    assert distance(State.from_mapping({**{n: TABLE for n in names}, "c1": "c0", "c2": "c1"})) == 7
    # the model forbids puts onto the triangle, not standing on it: c0 may stay, as the tower's base
    assert distance(State.from_mapping({**{n: TABLE for n in names}, "c0": "t"})) == 8
    # standing on the triangle is the model's business no more than it is c0's above: kept as it stands
    kept = State.from_mapping({**{n: TABLE for n in names}, "t": "c0", "c2": "t", "c3": "c2"})
    assert distance(kept) == 6
    # the triangle alone on c0: it must end on top, yet leave c0 before anything is put on c0 (or on
    # c0's tower elsewhere), so it moves twice: t -> table, eight squares, t: 10, one over the bound
    assert distance(State.from_mapping({**{n: TABLE for n in names}, "t": "c0"})) == 10


def test_ten_block_towers_are_planned_or_refused_at_once() -> None:
    blocks = (*(Block(f"c{k}", "red", "square", "medium") for k in range(9)), Block("t", "blue", "triangle", "medium"))
    names = [b.name for b in blocks]
    believed = {(b.attrs, blocks[-1].attrs) for b in blocks}  # nothing rests on the triangle
    tower = view(Goal("tower", blocks=(*names[:9], "t")), believed, blocks).distance
    assert tower(State.all_on_table(names)) == 9
    # c8 on c0 must leave before c1 can go on c0, and its place (on c7) is not ready then: it moves twice
    assert tower(State.from_mapping({**{n: TABLE for n in names}, "c8": "c0"})) == 10
    inside = view(Goal("tower", blocks=("c0", "t", *names[1:9])), believed, blocks).distance
    assert inside(State.all_on_table(names)) is None  # c1 would have to rest on the triangle
    assert inside(State.from_mapping({**{n: TABLE for n in names}, "t": "c0", "c1": "t"})) == 7  # unless it does
