"""Scenario files (CONTRACT section 1): TOML in, a validated ``Scene`` out.

Every malformed file raises ``InputError`` naming the file and the field, so
the CLI can print one ``error:`` line and exit 2. Rule text is checked by the
knowledge base's own parser (``kb.rules``), so a scenario can never smuggle in
directives or unsafe rules.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

from kb.errors import InputError, toml_value
from kb.types import (
    COLORS,
    NAME_RE,
    RESERVED_NAMES,
    RESERVED_PREFIX,
    SHAPES,
    SIZES,
    TABLE,
    Action,
    Block,
    Goal,
    Rule,
    State,
    placement_error,
    put_error,
)
from tabletop.tomlfiles import bundled, locate, read_toml, resolve

if TYPE_CHECKING:
    from pathlib import Path

# The table arena (mjcf/table.xml) offers this many slots for blocks standing on
# the table at once; a scene with more blocks cannot be laid out.
MAX_BLOCKS = 16
# A scenario's name goes into run ids (tabletop/bench/suite.py run_id), recording ids and Gymnasium ids: at
# most this many characters keeps a run id a valid folder name (docs/limits.md, "Input files and numbers").
MAX_SCENARIO_NAME = 64

_SCENARIO_NAME_CHARS = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_")
_TOP_LEVEL = {"name", "description", "block", "initial", "goal", "rules", "space", "run",
              "learning", "trainer", "combiner", "physics"}
# Optional parameter tables whose keys the owning module validates (docs/physics.md: "Scenario tables of this implementation").
PARAM_TABLES = ("learning", "trainer", "combiner", "physics")


@dataclass(frozen=True)
class Space:
    """Attribute values for scene variations and rule scoring (``[space]``)."""

    colors: tuple[str, ...]
    shapes: tuple[str, ...]
    sizes: tuple[str, ...]

    def combinations(self) -> list[dict[str, str]]:
        return [{"color": c, "shape": s, "size": z}
                for c in self.colors for s in self.shapes for z in self.sizes]


@dataclass(frozen=True)
class Scene:
    """A validated scenario: what the robot faces, and what only the simulator knows."""

    name: str
    blocks: tuple[Block, ...]
    initial: State
    goal: Goal
    known_rules: tuple[Rule, ...] = ()
    hidden_rules: tuple[Rule, ...] = ()
    space: Space = field(default_factory=lambda: Space(("red",), ("square",), ("medium",)))
    first_plan: tuple[Action, ...] | None = None
    description: str = ""
    params: dict[str, dict[str, Any]] = field(default_factory=dict, compare=False, hash=False)
    source: str = ""

    def block(self, name: str) -> Block:
        for b in self.blocks:
            if b.name == name:
                return b
        raise KeyError(name)

    @property
    def block_names(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.blocks)

    def actions(self) -> list[Action]:
        """Every ``put(B,L)`` with ``B != L``: the task's discrete action space."""
        names = self.block_names
        return [Action(b, loc) for b in names for loc in (TABLE, *names) if loc != b]

    def with_blocks(self, blocks: tuple[Block, ...], name: str | None = None) -> Scene:
        """The same scene with other block attributes (Algorithm 1's scene variations)."""
        return replace(self, blocks=blocks, name=name or self.name)

    def with_known_rules(self, rules: Iterable[Rule], revised: Iterable[str] = ()) -> Scene:
        """The same scene knowing ``rules`` from the start too (``kb=``, ``--kb``), after its own
        ``[rules] known``; a rule it knows already is not added twice. Its own known rules whose text is
        in ``revised`` (those a run's ``learned.lp`` says physics revised, ``kb.rules.read_kb_file``)
        are left out, as that run left them out."""
        revised = set(revised)
        known = tuple(r for r in self.known_rules if r.text not in revised)
        extra: dict[str, Rule] = {}
        for rule in rules:
            if rule.text not in extra and all(rule.text != r.text for r in known):
                extra[rule.text] = rule
        if not extra and len(known) == len(self.known_rules):
            return self
        return replace(self, known_rules=(*known, *extra.values()))


def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read and validate a scenario file."""
    return scene_from_dict(read_toml(path), os.fspath(path))


def bundled_scenarios() -> dict[str, Path]:
    """Name -> path of every scenario shipped in ``tabletop/scenarios``."""
    return bundled("scenarios")


def resolve_scene_path(name_or_path: str) -> Path:
    """A path as given, or the bundled scenario of that name."""
    return resolve(name_or_path, "scenarios", what="scenario")


def locate_scene(name_or_path: str) -> str:
    """:func:`resolve_scene_path` as a string, without importing pathlib (for ``tabletop plan``)."""
    return locate(name_or_path, "scenarios", what="scenario")


def scene_from_dict(data: dict[str, Any], source: str = "<scenario>") -> Scene:
    def fail(where: str, message: str) -> InputError:
        return InputError(source, where, message)

    unknown = set(data) - _TOP_LEVEL
    if unknown:
        raise fail(min(unknown), f"unknown table or key (known: {', '.join(sorted(_TOP_LEVEL))})")

    name = data.get("name")
    if not isinstance(name, str) or not name or not set(name) <= _SCENARIO_NAME_CHARS:
        raise fail("name", "required; letters, digits, '-' and '_' only")
    if len(name) > MAX_SCENARIO_NAME:
        raise fail("name", f"{len(name)} characters, more than {MAX_SCENARIO_NAME} (it becomes part of folder names)")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise fail("description", "must be a string")

    blocks = _blocks(data.get("block"), fail)
    names = [b.name for b in blocks]
    if len(blocks) > MAX_BLOCKS:
        raise fail("block", f"{len(blocks)} blocks do not fit on the table (at most {MAX_BLOCKS})")

    initial = _initial(data.get("initial", {}), names, fail)
    goal = _goal(data.get("goal"), names, fail)
    known, hidden = _rules(data.get("rules", {}), source, fail, len(blocks))
    space = _space(data.get("space", {}), blocks, fail)
    first_plan = _first_plan(data.get("run", {}), names, fail)
    if first_plan:
        _check_plan_executable(first_plan, initial, fail)

    params: dict[str, dict[str, Any]] = {}
    for table in PARAM_TABLES:
        value = data.get(table, {})
        if not isinstance(value, dict):
            raise fail(table, "must be a table")
        params[table] = value

    return Scene(name=name, blocks=tuple(blocks), initial=initial, goal=goal,
                 known_rules=known, hidden_rules=hidden, space=space, first_plan=first_plan,
                 description=description, params=params, source=source)


def _choice(value: Any, allowed: tuple[str, ...], where: str, fail) -> str:
    if not isinstance(value, str) or value not in allowed:
        raise fail(where, f"{toml_value(value)} is not one of {', '.join(allowed)}")
    return value


def _blocks(raw: Any, fail) -> list[Block]:
    if not isinstance(raw, list) or not raw:
        raise fail("block", "at least one [[block]] is required")
    blocks: list[Block] = []
    seen: set[str] = set()
    for i, entry in enumerate(raw):
        where = f"block[{i}]"
        if not isinstance(entry, dict):
            raise fail(where, "must be a table")
        extra = set(entry) - {"name", "color", "shape", "size"}
        if extra:
            raise fail(f"{where}.{min(extra)}", "unknown key (known: name, color, shape, size)")
        name = entry.get("name")
        if not isinstance(name, str) or not NAME_RE.fullmatch(name):
            raise fail(f"{where}.name", f"{toml_value(name)} must match ^[a-z][a-z0-9_]*$")
        if name == TABLE:
            raise fail(f"{where}.name", "'table' is reserved for the table")
        if name in RESERVED_NAMES:
            raise fail(f"{where}.name", f"{toml_value(name)} is a keyword of the ASP language")
        if name.startswith(RESERVED_PREFIX):
            raise fail(f"{where}.name", f"names starting with {toml_value(RESERVED_PREFIX)} are the knowledge base's own")
        if name in seen:
            raise fail(f"{where}.name", f"duplicate block name {toml_value(name)}")
        seen.add(name)
        if "color" not in entry:
            raise fail(f"{where}.color", "required")
        if "shape" not in entry:
            raise fail(f"{where}.shape", "required")
        color = _choice(entry["color"], COLORS, f"{where}.color", fail)
        shape = _choice(entry["shape"], SHAPES, f"{where}.shape", fail)
        size = _choice(entry.get("size", "medium"), SIZES, f"{where}.size", fail)
        blocks.append(Block(name, color, shape, size))
    return blocks


def _initial(raw: Any, names: list[str], fail) -> State:
    if not isinstance(raw, dict):
        raise fail("initial", "must be a table of block = location")
    mapping = {b: TABLE for b in names}
    for block, loc in raw.items():
        if block not in mapping:
            raise fail(f"initial.{block}", "unknown block")
        if not isinstance(loc, str):
            raise fail(f"initial.{block}", f"{toml_value(loc)} is neither \"table\" nor a block")
        mapping[block] = loc
    fault = placement_error(mapping)
    if fault is not None:
        raise fail(f"initial.{fault[0]}", fault[1])
    return State.from_mapping(mapping)


def _goal(raw: Any, names: list[str], fail) -> Goal:
    if not isinstance(raw, dict):
        raise fail("goal", "required: one of stack_all, tower, on")
    forms = [k for k in ("stack_all", "tower", "on") if k in raw]
    extra = set(raw) - {"stack_all", "tower", "on"}
    if extra:
        raise fail(f"goal.{min(extra)}", "unknown goal form (known: stack_all, tower, on)")
    if len(forms) != 1:
        raise fail("goal", f"exactly one of stack_all, tower, on is required (found {len(forms)})")
    form = forms[0]
    value = raw[form]
    if form == "stack_all":
        if value is not True:
            raise fail("goal.stack_all", "must be true")
        return Goal("stack_all")
    if form == "tower":
        if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
            raise fail("goal.tower", "must be a non-empty list of block names, bottom to top")
        for b in value:
            if b not in names:
                raise fail("goal.tower", f"unknown block {toml_value(b)}")
        if len(set(value)) != len(value):
            raise fail("goal.tower", "a block appears twice")
        return Goal("tower", blocks=tuple(value))
    if not isinstance(value, dict) or not value:
        raise fail("goal.on", "must be a non-empty table of block = location")
    for b, loc in value.items():
        if b not in names:
            raise fail(f"goal.on.{b}", "unknown block")
        if not isinstance(loc, str) or (loc != TABLE and loc not in names):
            raise fail(f"goal.on.{b}", f"{toml_value(loc)} is neither \"table\" nor a block")
        if loc == b:
            raise fail(f"goal.on.{b}", "a block cannot rest on itself")
    carried = [loc for loc in value.values() if loc != TABLE]
    if len(set(carried)) != len(carried):
        raise fail("goal.on", "two blocks cannot rest on the same block")
    for start in value:  # b1 on b2 and b2 on b1 can never hold
        seen, cur = set(), start
        while cur in value and value[cur] != TABLE:
            if cur in seen:
                raise fail(f"goal.on.{start}", "cyclic: these blocks would rest on each other")
            seen.add(cur)
            cur = value[cur]
    return Goal("on", relations=tuple(sorted(value.items())))


def _rules(raw: Any, source: str, fail, blocks: int) -> tuple[tuple[Rule, ...], tuple[Rule, ...]]:
    if not isinstance(raw, dict):
        raise fail("rules", "must be a table with known and hidden lists")
    extra = set(raw) - {"known", "hidden"}
    if extra:
        raise fail(f"rules.{min(extra)}", "unknown key (known: known, hidden)")
    out = []
    for key in ("known", "hidden"):
        items = raw.get(key, [])
        if not isinstance(items, list) or not all(isinstance(r, str) for r in items):
            raise fail(f"rules.{key}", "must be a list of strings")
        rules: list[Rule] = []
        entries: list[tuple[int, Rule]] = []  # (index of the entry, a rule of it)
        if items:
            from kb.limits import MAX_RULES
            from kb.rules import parse_rules  # imports a scene without rules skips (docs/performance.md)

            if len(items) > MAX_RULES:  # before parsing: each entry is a text of its own
                raise fail(f"rules.{key}", f"{len(items)} entries: at most {MAX_RULES} rules (docs/limits.md)")
        for i, text in enumerate(items):
            parsed = parse_rules(text, source=source, where=f"rules.{key}[{i}]", origin=key)
            if key == "hidden":  # CONTRACT 1: executability rules the simulator enforces, and nothing else
                from kb.rules import rule_shape

                if any(rule_shape(r).law or rule_shape(r).rate for r in parsed):
                    raise fail(f"rules.hidden[{i}]", "must be an executability rule (-occurs(put(X,Y),I) :- ...): "
                                                     "the simulator enforces no causal law or p_success rule")
            rules.extend(parsed)
            entries.extend((i, rule) for rule in parsed)
        if rules:  # as every command's knowledge base would refuse them, here, naming the entry
            from kb.planner import too_large_to_ground

            refused = too_large_to_ground(blocks, rules)
            if refused is not None:
                rule, message = refused
                raise fail(f"rules.{key}[{next(i for i, r in entries if r is rule)}]", message)
        out.append(tuple(rules))
    return out[0], out[1]


def _space(raw: Any, blocks: list[Block], fail) -> Space:
    if not isinstance(raw, dict):
        raise fail("space", "must be a table")
    extra = set(raw) - {"colors", "shapes", "sizes"}
    if extra:
        raise fail(f"space.{min(extra)}", "unknown key (known: colors, shapes, sizes)")

    def values(key: str, allowed: tuple[str, ...], used: list[str]) -> tuple[str, ...]:
        if key not in raw:
            return tuple(v for v in allowed if v in used)
        items = raw[key]
        if not isinstance(items, list) or not items:
            raise fail(f"space.{key}", "must be a non-empty list")
        for v in items:
            _choice(v, allowed, f"space.{key}", fail)
        if len(set(items)) != len(items):
            raise fail(f"space.{key}", "a value appears twice")
        return tuple(items)

    return Space(values("colors", COLORS, [b.color for b in blocks]),
                 values("shapes", SHAPES, [b.shape for b in blocks]),
                 values("sizes", SIZES, [b.size for b in blocks]))


def _check_plan_executable(plan: tuple[Action, ...], state: State, fail) -> None:
    """The first plan must be executable as the robot believes the world works (clear blocks)."""
    for i, action in enumerate(plan):
        where = f"run.first_plan[{i}]"
        reason = put_error(state, action)  # the gripper's own check (kb.types), at that step
        if reason is not None:
            raise fail(where, f"{reason} at that step")
        if state.location(action.block) == action.target:
            raise fail(where, f"{action}: {action.block} is already on {action.target}")
        state = state.apply(action)


def _first_plan(raw: Any, names: list[str], fail) -> tuple[Action, ...] | None:
    if not isinstance(raw, dict):
        raise fail("run", "must be a table")
    extra = set(raw) - {"first_plan"}
    if extra:
        raise fail(f"run.{min(extra)}", "unknown key (known: first_plan)")
    if "first_plan" not in raw:
        return None
    items = raw["first_plan"]
    if not isinstance(items, list) or not all(isinstance(a, str) for a in items):
        raise fail("run.first_plan", "must be a list of strings such as \"put(b3,b2)\"")
    plan = []
    for i, text in enumerate(items):
        where = f"run.first_plan[{i}]"
        try:
            action = Action.parse(text)
        except ValueError as exc:
            raise fail(where, str(exc)) from None
        if action.block not in names:
            raise fail(where, f"unknown block {toml_value(action.block)}")
        if action.target != TABLE and action.target not in names:
            raise fail(where, f"unknown location {toml_value(action.target)}")
        if action.block == action.target:
            raise fail(where, "a block cannot be put on itself")
        plan.append(action)
    return tuple(plan)
