"""Symbolic values of the tabletop domain: blocks, states, actions, goals, rules.

Small frozen dataclasses so that nothing outside ``kb/`` ever touches a clingo
object. Every layer of the benchmark (physics, learner, trainer, telemetry)
speaks in these types, and checks them with the same functions: which states
are states (``placement_error``, ``state_error``) and which puts the gripper
can attempt at all (``put_error``).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

from kb.errors import toml_value

TABLE = "table"

COLORS: tuple[str, ...] = ("red", "blue", "green", "yellow", "orange", "purple", "white", "black")
# The contract's three shapes first, then the further shapes this benchmark adds:
# a standing cylinder and a ball.
SHAPES: tuple[str, ...] = ("square", "rectangle", "triangle", "cylinder", "ball")
SIZES: tuple[str, ...] = ("small", "medium", "large")  # in the order of smaller/2

NAME_RE = re.compile(r"[a-z][a-z0-9_]*")  # use with fullmatch: "$" would let a final newline through
# Lower-case words clingo reads as keywords, not constants: no block may be called so.
RESERVED_NAMES = frozenset({"table", "not"})
# The knowledge base's own names (the rules part's step parameter kb_t, the scoring blocks kb_x and
# kb_y of kb/cells.py) start so: no block may.
RESERVED_PREFIX = "kb_"
_ACTION_RE = re.compile(r"\s*put\(\s*([a-z][a-z0-9_]*)\s*,\s*([a-z][a-z0-9_]*)\s*\)\s*")


class Attributes(NamedTuple):
    """One combination of block attributes: the one representation used by the attribute space,
    the scoring cells, the probed truth, the utility table, induction, the features and the memory.

    A tuple (it compares, hashes and sorts as ``(color, shape, size)``), so a plain tuple still matches.
    """

    color: str
    shape: str
    size: str = "medium"

    @classmethod
    def from_dict(cls, values: Mapping[str, str]) -> Attributes:
        """From ``{"color", "shape", "size"}`` (``truth.json``, the space's combinations)."""
        return cls(values["color"], values["shape"], values["size"])

    def as_dict(self) -> dict[str, str]:
        return {"color": self.color, "shape": self.shape, "size": self.size}


@dataclass(frozen=True, order=True)
class Block:
    """A block and its static attributes."""

    name: str
    color: str
    shape: str
    size: str = "medium"

    @property
    def attrs(self) -> Attributes:
        return Attributes(self.color, self.shape, self.size)

    def attributes(self) -> dict[str, str]:
        return {"color": self.color, "shape": self.shape, "size": self.size}


def geometry(blocks: Sequence[Block]) -> tuple[tuple[str, str, str], ...]:
    """What a tabletop's physics depends on: every block's name, shape and size, in order (not its
    colour, which changes no physics)."""
    return tuple((b.name, b.shape, b.size) for b in blocks)


@dataclass(frozen=True, order=True)
class Action:
    """``put(block, target)``; ``target`` is a block name or ``table``."""

    block: str
    target: str

    def __str__(self) -> str:
        return f"put({self.block},{self.target})"

    @classmethod
    def parse(cls, text: str) -> Action:
        """Parse ``put(b1,b2)``; raise ``ValueError`` on anything else."""
        match = _ACTION_RE.fullmatch(text)
        if match is None:
            raise ValueError(f"not an action of the form put(B,L): {text!r}")
        return cls(match.group(1), match.group(2))


@dataclass(frozen=True)
class State:
    """Where every block rests: a sorted tuple of ``(block, location)`` pairs.

    Hashable, so it keys Q-tables and transition memories directly.
    """

    on: tuple[tuple[str, str], ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "on", tuple(sorted(self.on)))

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, str]) -> State:
        return cls(tuple(mapping.items()))

    @classmethod
    def all_on_table(cls, blocks: Iterable[str]) -> State:
        return cls(tuple((b, TABLE) for b in blocks))

    def as_dict(self) -> dict[str, str]:
        return dict(self.on)

    @property
    def blocks(self) -> tuple[str, ...]:
        return tuple(b for b, _ in self.on)

    def location(self, block: str) -> str:
        for b, loc in self.on:
            if b == block:
                return loc
        raise KeyError(block)

    def is_clear(self, location: str) -> bool:
        """The table is always clear; a block is clear when nothing rests on it."""
        return location == TABLE or all(loc != location for _, loc in self.on)

    def apply(self, action: Action) -> State:
        """The intended effect of ``action`` (the causal law), without any checks."""
        mapping = self.as_dict()
        mapping[action.block] = action.target
        return State.from_mapping(mapping)

    def atoms(self) -> list[str]:
        """Sorted ``on(B,L)`` strings, as written in trace and summary files."""
        return [f"on({b},{loc})" for b, loc in self.on]

    def towers(self) -> list[list[str]]:
        """Every stack, bottom to top, sorted by bottom block."""
        above = {loc: b for b, loc in self.on if loc != TABLE}
        result = []
        for b, loc in self.on:
            if loc == TABLE:
                tower = [b]
                while tower[-1] in above:
                    tower.append(above[tower[-1]])
                result.append(tower)
        return result

    def __str__(self) -> str:
        return " ".join(self.atoms())


def placement_error(mapping: Mapping[str, str]) -> tuple[str, str] | None:
    """Why ``mapping`` (every block to its location) is no blocks-world state, or None.

    The first fault found, as ``(block, what is wrong)``: a location that is neither the
    table nor a block of the mapping, a block on itself, two blocks on one, a cycle (the
    chain below a block never reaches the table). Scenario files and the knowledge base
    both check states with it and word the message for their reader.
    """
    carried: dict[str, str] = {}
    for block, loc in mapping.items():
        if loc != TABLE and loc not in mapping:
            return block, f"{toml_value(loc)} is neither \"{TABLE}\" nor a block"
        if loc == block:
            return block, "a block cannot rest on itself"
        if loc != TABLE:
            if loc in carried:
                return block, f"{loc} already carries {carried[loc]}"
            carried[loc] = block
    for block in mapping:
        seen: set[str] = set()
        current = block
        while current != TABLE:
            if current in seen:
                return block, f"cyclic: {', '.join(sorted(seen))} never reach the table"
            seen.add(current)
            current = mapping[current]
    return None


def state_error(state: State, blocks: Sequence[str]) -> str | None:
    """Why ``state`` is no state of exactly ``blocks`` (each placed once, in towers on the table), or None.

    One check for every layer that is handed a state to lay out or reason about (the simulator's
    layouts, the knowledge base's queries), so that they accept the same states; the placement's
    fault is worded by ``placement_error``.
    """
    mapping = state.as_dict()
    if len(mapping) != len(state.on) or set(mapping) != set(blocks):
        return f"state {state} must place exactly the blocks {', '.join(blocks)}"
    fault = placement_error(mapping)
    return None if fault is None else f"state {state}: {fault[0]}: {fault[1]}"


def put_error(state: State, action: Action) -> str | None:
    """Why the gripper cannot even attempt ``action`` in ``state``, or None when it can.

    Names first (a block or location that is not in the state, a block onto itself), then
    what is in the way (the block carries another, the target already carries one). No rule
    is consulted: whether a rule forbids the put is the knowledge base's question, whether it
    succeeds is physics'. One definition, so the simulator, its adapters' action masks and the
    ``execute`` command refuse the same puts with the same words.
    """
    names = state.blocks
    if action.block not in names:
        return f"{action}: unknown block {action.block!r} (blocks: {', '.join(names)})"
    if action.target != TABLE and action.target not in names:
        return f"{action}: unknown location {action.target!r} (table or a block)"
    if action.block == action.target:
        return f"{action}: a block cannot be put on itself"
    carried = [b for b, loc in state.on if loc == action.block]
    if carried:
        return f"{action}: {action.block} carries {', '.join(carried)}; move that first"
    if action.target != TABLE:
        occupied = [b for b, loc in state.on if loc == action.target and b != action.block]
        if occupied:
            return f"{action}: {action.target} already carries {', '.join(occupied)}"
    return None


def check_state(state: State, blocks: Sequence[str]) -> None:
    """Raise ``ValueError`` with ``state_error``'s reason when ``state`` is no state of ``blocks``."""
    reason = state_error(state, blocks)
    if reason is not None:
        raise ValueError(reason)


def check_put(state: State, action: Action) -> None:
    """Raise ``ValueError`` with ``put_error``'s reason when ``action`` cannot be attempted in ``state``."""
    reason = put_error(state, action)
    if reason is not None:
        raise ValueError(reason)


@dataclass(frozen=True)
class Goal:
    """One of the contract's three goal forms.

    ``kind`` is ``stack_all`` (one tower of every block, any order), ``tower``
    (``blocks`` bottom to top) or ``on`` (the ``relations`` hold).
    """

    kind: str
    blocks: tuple[str, ...] = ()
    relations: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in ("stack_all", "tower", "on"):
            raise ValueError(f"unknown goal kind {self.kind!r}")
        if self.kind == "tower" and not self.blocks:
            raise ValueError("a tower goal needs at least one block")

    def on_relations(self) -> tuple[tuple[str, str], ...]:
        """The ``on(B,L)`` pairs the goal asks for: a tower's bottom on the table and each block
        on the one below; none for ``stack_all`` (any order will do)."""
        if self.kind == "tower":
            return ((self.blocks[0], TABLE), *zip(self.blocks[1:], self.blocks[:-1]))
        return self.relations if self.kind == "on" else ()

    def satisfied(self, state: State) -> bool:
        if self.kind == "stack_all":
            return len(state.towers()) == 1
        have = state.as_dict()
        return all(have.get(b) == loc for b, loc in self.on_relations())

    def describe(self) -> str:
        if self.kind == "stack_all":
            return "stack_all"
        if self.kind == "tower":
            return "tower " + " < ".join(self.blocks)
        return "on " + ", ".join(f"{b}->{loc}" for b, loc in self.relations)


def block_comment_end(text: str, start: int) -> int:
    """The index just past the block comment ``%* ... *%`` that opens at ``start``, or -1 when it is
    not closed. Block comments nest, as clingo reads them: ``%* a %* b *% c *%`` is one comment."""
    depth, i, n = 0, start, len(text)
    while i < n:
        if text.startswith("%*", i):
            depth += 1
            i += 2
        elif text.startswith("*%", i):
            depth -= 1
            i += 2
            if depth == 0:
                return i
        else:
            i += 1
    return -1


def one_line(text: str) -> str:
    """ASP text on one line: comments (``% ...`` to the line's end, ``%* ... *%``) dropped and
    whitespace runs folded to one space, both outside string literals (which stay as written)."""
    out: list[str] = []

    def space() -> None:
        if out and out[-1] != " ":
            out.append(" ")

    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c == '"':  # a string literal, with its backslash escapes, copied as it is
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append(text[i:j + 1])
            i = j + 1
        elif c == "%":
            if text.startswith("%*", i):
                close = block_comment_end(text, i)
                i = n if close < 0 else close
            else:
                newline = text.find("\n", i)
                i = n if newline < 0 else newline
            space()
        elif c.isspace():
            space()
            i += 1
        else:
            out.append(c)
            i += 1
    return "".join(out).strip()


@dataclass(frozen=True)
class Rule:
    """One ASP rule in the vocabulary of CONTRACT section 2.

    ``text`` is the rule as clingo reads it (ending in a period); ``comments``
    are its provenance lines (written as ``%`` comments before it in rule files).
    ``origin`` says where it came from: ``known``, ``learned``, ``hidden`` or a file.
    """

    text: str
    origin: str = "known"
    comments: tuple[str, ...] = field(default=(), compare=False)

    def __post_init__(self) -> None:
        text = one_line(self.text)
        if not text.endswith("."):
            text += "."
        object.__setattr__(self, "text", text)

    def __str__(self) -> str:
        return self.text

    @property
    def is_law(self) -> bool:
        """A causal law (CONTRACT section 2c, head ``holds(on(X,L),I+1)``), not an executability rule;
        read off the text of a rule ``kb.rules`` has validated (``kb.rule_kinds.is_law`` validates first)."""
        return self.text.startswith("holds")

    @property
    def is_p_success(self) -> bool:
        """An outcome probability (CONTRACT section 2d, head ``p_success(put(X,Y),P,I)``), neither an
        executability rule nor a causal law; read off the text of a rule ``kb.rules`` has validated
        (``kb.rule_kinds.is_rate`` validates first)."""
        return self.text.startswith("p_success")


@dataclass(frozen=True)
class Cell:
    """The properties of a put: the moved block's and the target's attributes (``target`` None: the table),
    and where the target stands (CONTRACT section 2b): ``support`` is ``"table"`` or the attributes of
    the block below it, ``level`` its place in its tower (1 on the table). A put onto the table has
    ``support`` None and ``level`` 0; ``Cell(moved, target)`` is a put onto a block on the table, the
    cells of rule scoring (CONTRACT section 6).

    The unit of Algorithm 1's utility table, of rule scoring and of the outcome evidence.
    """

    moved: Attributes
    target: Attributes | None
    support: Attributes | str | None = TABLE
    level: int = 1

    def __post_init__(self) -> None:
        if self.target is None:
            object.__setattr__(self, "support", None)
            object.__setattr__(self, "level", 0)

    @classmethod
    def of(cls, action: Action, blocks: Mapping[str, Block], state: State | None = None) -> Cell:
        """The cell of ``action``; with ``state``, where its target stands (else on the table)."""
        if action.target == TABLE:
            return cls(blocks[action.block].attrs, None)
        target = blocks[action.target].attrs
        if state is None:
            return cls(blocks[action.block].attrs, target)
        on = state.as_dict()
        below, level, at = on[action.target], 1, on[action.target]
        while at != TABLE:
            level, at = level + 1, on[at]
        return cls(blocks[action.block].attrs, target, TABLE if below == TABLE else blocks[below].attrs, level)

    @property
    def on_table(self) -> bool:
        """Whether the target is a block standing on the table (the cells of CONTRACT section 6)."""
        return self.target is not None and self.support == TABLE

    def sort_key(self) -> tuple:
        support = ("", "", "") if self.support is None else ("",) * 3 if self.support == TABLE else self.support
        return (self.moved, self.target or ("", "", ""), self.level, support)

    def relations(self) -> dict[str, str]:
        """same/different colour, shape, size and the size order (moved vs target)."""
        if self.target is None:
            return {}
        rel = {name: ("same" if a == b else "different")
               for name, a, b in zip(("color", "shape", "size"), self.moved, self.target)}
        order = SIZES.index(self.moved[2]) - SIZES.index(self.target[2])
        rel["size order"] = "smaller" if order < 0 else "larger" if order > 0 else "equal"
        return rel

    def label(self) -> str:
        moved = " ".join(self.moved)
        if self.target is None:
            return f"{moved} -> table"
        rel = self.relations()
        where = "" if self.support == TABLE else f" on {' '.join(self.support)} (level {self.level})"
        return (f"{moved} -> {' '.join(self.target)}{where} "
                f"({rel['color']} color, {rel['shape']} shape, {rel['size']} size)")
