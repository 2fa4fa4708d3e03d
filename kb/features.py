"""Relational features of a put in a state: the vocabulary the relational learner remembers outcomes by.

A put ``put(X,Y)`` in a state is described by what a rule of CONTRACT section 2 can read:

* the moved block's attributes and the target's (``None`` for the table); the relations
  between them (same or different colour, shape, size; the size order) follow from these;
* the local context of the target (section 2b): what it rests on (``table``, or the
  attributes of the block below it) and its level in its tower (1 = standing on the table,
  0 = the table itself);
* whether the target is where the goal wants the moved block (``goal_support``): a
  feature of the put's value, not of its outcome.

``put_features`` derives them from the symbolic state; the learner keys its outcome
memory and its Q-function by them, so one physics outcome informs every concrete state
that shares them. The rule language and these features use the same words
(``learner.induction.Literal``), so a rule that reads the state stays learnable.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache

from kb.types import TABLE, Action, Attributes, Block, Goal, State

Attrs = Attributes


def attrs(block: Block) -> Attributes:
    return block.attrs


@dataclass(frozen=True, order=True)
class Context:
    """Where the target stands: ``support`` is ``"table"``, the attributes of the block below
    it, or ``None`` for a put onto the table; ``level`` is the target's place in its tower
    (1 on the table, 0 for the table itself)."""

    support: Attrs | str | None
    level: int


@dataclass(frozen=True, order=True)
class PutFeatures:
    """A put described relationally; ``key`` is what its physics outcome is remembered by."""

    moved: Attrs
    target: Attrs | None          # None: the table
    context: Context
    goal_support: bool = False

    @property
    def key(self) -> tuple:
        """The abstract transition: the features physics can depend on (not the goal)."""
        return (self.moved, self.target, self.context)


class StateView:
    """What the features of every put in one state read, computed once per state."""

    def __init__(self, blocks: Mapping[str, Block | Attrs], state: State, goal: Goal | None) -> None:
        # attributes by name: pass them as tuples (``attributes(blocks)``) to share them between states
        self.attrs = blocks if all(isinstance(b, tuple) for b in blocks.values()) else attributes(blocks)
        self.state, self.goal = state, goal
        self.on = state.as_dict()
        self.levels: dict[str, int] = {}
        towers = state.towers()
        for tower in towers:
            for height, name in enumerate(tower, 1):
                self.levels[name] = height
        tallest = max((len(t) for t in towers), default=0)
        self._tops = {t[-1] for t in towers if len(t) == tallest} if tallest > 1 else None
        self._wanted = dict(goal.on_relations()) if goal is not None and goal.kind != "stack_all" else {}

    def goal_support(self, action: Action) -> bool:
        """Whether ``action`` builds the goal: for ``tower``/``on`` goals ``on(X,Y)`` is asked for and
        everything below Y already stands as the goal wants; for ``stack_all`` Y tops the tallest
        tower (any block when every block stands alone)."""
        if self.goal is None:
            return False
        if self.goal.kind == "stack_all":
            return action.target != TABLE and (self._tops is None or action.target in self._tops)
        if self._wanted.get(action.block) != action.target:
            return False
        below = action.target
        while below != TABLE:
            if below in self._wanted and self.on[below] != self._wanted[below]:
                return False
            below = self.on[below]
        return True

    def features(self, action: Action) -> PutFeatures:
        moved = self.attrs[action.block]
        if action.target == TABLE:
            return PutFeatures(moved, None, _context(None, 0), self.goal_support(action))
        below = self.on[action.target]
        context = _context(TABLE if below == TABLE else self.attrs[below], self.levels[action.target])
        return PutFeatures(moved, self.attrs[action.target], context, self.goal_support(action))


@lru_cache(maxsize=4096)
def _context(support: Attrs | str | None, level: int) -> Context:
    return Context(support, level)  # one object per distinct context, shared by every put that has it


def attributes(blocks: Mapping[str, Block]) -> dict[str, Attrs]:
    """Each block's attribute tuple, by name."""
    return {name: attrs(block) for name, block in blocks.items()}


def put_features(blocks: Mapping[str, Block], state: State, action: Action, goal: Goal | None = None
                 ) -> PutFeatures:
    """The relational features of ``action`` in ``state`` (``blocks`` by name)."""
    return StateView(blocks, state, goal).features(action)
