"""Exploration where uncertainty is (issue 16): physics trials for the goal's least certain puts.

With success rates on (``LearningConfig.success_rates``), each learning phase ends, before rule
induction, with up to ``rate_trials`` physics trials chosen so that they inform the choice of plan:

1. *The puts that matter for the goal* (``goal_puts``): every put of every plan the knowledge base
   allows from the scenario's initial state to its goal with at most the shortest length plus the
   reliability slack (the plans ``KnowledgeBase.plan`` chooses among), found by depth-first search
   over the KB's legal actions, at most ``MAX_EXPANDED`` states expanded (then the puts found so far).
2. *The least certain of them*: each put's cell (``kb.types.Cell``: the moved block's and the
   target's attributes and, when rules may read the state, where the target stands) has the
   posterior ``Beta(1+s, 1+f)`` of all physics trials of that cell so far; the next trial goes to the
   put whose cell's posterior has the largest standard deviation (ties: the first in search order).
3. *Stop* when every such cell's standard deviation is below ``rate_std`` (``LearningConfig``;
   default ``TARGET_STD``, 0.1: 7 trials of a put that always succeeds, 24 of one that succeeds half
   of the time; 0.05 takes 17 and 98), when ``rate_trials`` are spent, or when the
   physics budget is reached.

The trials are learning trials (the physics budget bounds them) and filed as every other trial:
``learner.success_rates`` then learns the ``p_success`` rules from them, and a put that always
fails stays an executability rule's evidence.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping

from kb.types import Action, Block, Cell, Goal, State
from learner.posterior import beta_std

TARGET_STD = 0.1
MAX_EXPANDED = 400

Put = tuple[State, Action]


def goal_puts(legal: Callable[[State], Iterable[Action]], initial: State, goal: Goal, max_length: int,
              *, max_expanded: int = MAX_EXPANDED) -> list[Put]:
    """Every (state, put) on a plan of at most ``max_length`` puts from ``initial`` that reaches
    ``goal``, each once, in depth-first order (``legal`` gives the KB's legal puts of a state). The
    search expands at most ``max_expanded`` states; past that, the puts of the plans found so far."""
    found: dict[Put, None] = {}
    expanded = 0
    reaches: dict[tuple[State, int], bool] = {}  # (state, steps left) -> whether a plan from it reaches the goal

    def search(state: State, left: int) -> bool:
        nonlocal expanded
        if goal.satisfied(state):
            return True
        if left == 0 or expanded >= max_expanded:
            return False
        key = (state, left)
        if key in reaches:
            return reaches[key]
        expanded += 1
        ok = False
        for action in legal(state):
            if search(state.apply(action), left - 1):
                found.setdefault((state, action))
                ok = True
        reaches[key] = ok
        return ok

    search(initial, max(0, int(max_length)))
    return list(found)


def goal_plans(legal: Callable[[State], Iterable[Action]], initial: State, goal: Goal, length: int,
               *, max_plans: int = 100) -> list[list[Action]]:
    """The plans of exactly ``length`` puts from ``initial`` that reach ``goal`` first at their last put,
    over the KB's legal puts (``legal``), in depth-first order, at most ``max_plans`` of them: the
    plans a KB without success rates cannot tell apart when ``length`` is the shortest."""
    plans: list[list[Action]] = []

    def search(state: State, prefix: list[Action]) -> None:
        if len(plans) >= max_plans:
            return
        if len(prefix) == length:
            if goal.satisfied(state):
                plans.append(list(prefix))
            return
        if goal.satisfied(state):
            return
        for action in legal(state):
            search(state.apply(action), [*prefix, action])

    search(initial, [])
    return plans


def least_certain(puts: Iterable[Put], cell_of: Callable[[Put], Cell],
                  counts: Mapping[Cell, tuple[int, int]]) -> tuple[Put, float] | None:
    """The put whose cell's posterior is widest, with its standard deviation; None without puts."""
    best: tuple[Put, float] | None = None
    for put in puts:
        s, f = counts.get(cell_of(put), (0, 0))
        std = beta_std(s, f)
        if best is None or std > best[1]:
            best = (put, std)
    return best


def spend_trials(puts: Iterable[Put], cell_of: Callable[[Put], Cell], counts: Mapping[Cell, tuple[int, int]],
                 limit: int, attempt: Callable[[Put], tuple[bool, bool] | None],
                 more: Callable[[], bool] = lambda: True, *, target_std: float = TARGET_STD) -> int:
    """Up to ``limit`` trials, each of the least certain put (``least_certain``) until every put's cell
    is below ``target_std`` or ``more()`` says stop (the physics budget); the number made.

    ``attempt(put)`` makes one trial: ``(physical, succeeded)``, or None when the put's layout does not
    hold in physics (the put is dropped); ``counts`` (successes, failures per cell) are not changed."""
    todo = list(puts)
    tally = {c: (int(s), int(f)) for c, (s, f) in counts.items()}
    made = 0
    while made < limit and todo and more():
        put, std = least_certain(todo, cell_of, tally)
        if std < target_std:
            break
        result = attempt(put)
        if result is None:
            todo.remove(put)
            continue
        made += 1
        physical, succeeded = result
        if physical:
            s, f = tally.get(cell_of(put), (0, 0))
            tally[cell_of(put)] = (s + 1, f) if succeeded else (s, f + 1)
    return made


def put_cell(blocks: tuple[Block, ...], state_literals: bool) -> Callable[[Put], Cell]:
    """The cell of a put among ``blocks`` (with where its target stands when ``state_literals``)."""
    by_name = {b.name: b for b in blocks}

    def cell(put: Put) -> Cell:
        state, action = put
        return Cell.of(action, by_name, state if state_literals else None)

    return cell
