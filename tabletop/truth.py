"""What is really so: scoring rules against the probed truth, and the trainer's world model.

Scoring (CONTRACT section 6): a cell is forbidden by rules R when R derives
``-occurs(put(x,y),0)`` for two blocks with the cell's attributes
(``kb.cells.forbidden_pairs``); truly forbidden when the physics probe found
that the put does not leave x on y. Precision and recall are over forbidden
cells; with none on either side both are 1.0.

The simulated trainer is a person who has watched blocks before: it knows what
physics alone does (a probe with the hidden rules switched off) and the hidden
rules it was told (``TrainerParams.knowledge``), not the others. From that model
it computes the optimal distance to the goal by breadth-first search.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable, Sequence

from kb.cells import forbidden_pairs
from kb.types import TABLE, Action, Attributes, Block, Goal, Rule, State

Combo = Attributes  # the name earlier releases used here
_key = Attributes.from_dict


def truth_cells(truth: dict) -> set[tuple[Combo, Combo]]:
    return {(_key(c["moved"]), _key(c["target"])) for c in truth["cells"] if c["forbidden"]}


def rule_cells(rules: Iterable[Rule], combos: Sequence[dict[str, str]]) -> set[tuple[Combo, Combo]]:
    rules = list(rules)
    if not rules:
        return set()
    return {(_key(combos[i]), _key(combos[j])) for i, j in forbidden_pairs(rules, list(combos))}


def precision_recall_f1(predicted: set, actual: set) -> tuple[float, float, float]:
    if not predicted and not actual:
        return 1.0, 1.0, 1.0
    hits = len(predicted & actual)
    precision = hits / len(predicted) if predicted else 1.0
    recall = hits / len(actual) if actual else 1.0
    f1 = 0.0 if precision + recall == 0 else 2 * precision * recall / (precision + recall)
    return round(precision, 4), round(recall, 4), round(f1, 4)


def score_rules(rules: Iterable[Rule], scene, truth: dict) -> tuple[float, float, float]:
    """Precision, recall, F1 of ``rules`` over the scene's space against the probe."""
    predicted = rule_cells(rules, scene.space.combinations())
    return precision_recall_f1(predicted, truth_cells(truth))


class TrainerWorld:
    """The simulated person's model of the domain, for its judgments."""

    def __init__(self, scene, physical_truth: dict, known_indices: Iterable[int]) -> None:
        """``physical_truth``: the probe of the scene without its hidden rules."""
        combos = scene.space.combinations()
        hidden = list(scene.hidden_rules)
        self.known_cells = rule_cells([hidden[i] for i in known_indices], combos)
        self.believed = truth_cells(physical_truth) | self.known_cells
        self.goal: Goal = scene.goal

    def for_blocks(self, blocks: tuple[Block, ...]
                   ) -> tuple[Callable[[State], int | None], Callable[[Action, State], bool]]:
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

        return distance, forbidden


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
