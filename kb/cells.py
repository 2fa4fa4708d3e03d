"""Scoring rules against cells (CONTRACT section 6): which attribute pairs do rules forbid?

A cell is an ordered pair of attribute combinations (moved, target). It is
forbidden by rules R when, for two blocks x and y with those attributes on the
table at step 0, R with only the facts ``block/1``, ``loc/1``, the statics of x
and y, ``smaller/2``, ``step(0)``, ``holds(on(x,table),0)`` and
``holds(on(y,table),0)`` derives ``-occurs(put(x,y),0)``. The domain's own
executability conditions are *not* part of this program.

All cells are answered by one ground program and one solve: choice rules pick
the combination of x and of y, so every answer set is one cell; a constraint
keeps only the answer sets where ``-occurs(put(x,y),0)`` holds, and clingo
enumerates exactly the forbidden cells. Rules derive only ``-occurs`` from
domain predicates, so each cell has exactly one answer set and "derives" is
unambiguous.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Iterable, Mapping, Sequence

import clingo

from kb.program import encoding
from kb.rules import validate_rules
from kb.types import NAME_RE, Cell, Rule

ATTRIBUTES = ("color", "shape", "size")
_X, _Y, _Z = "kb_x", "kb_y", "kb_z"
# ``forbidden_pairs`` answers kept, by the rules' texts and the combinations' attributes (least recently
# used dropped first): the learner's rule merging (learner.evidence.merge_rules) asks the same rules about
# the same combinations at every checkpoint
PAIRS_CACHE_SIZE = 512
_PAIRS: OrderedDict[tuple[tuple[str, ...], tuple[tuple[str, str, str], ...]], tuple[tuple[int, int], ...]] = OrderedDict()


def checked_combos(combos: Iterable[Mapping[str, str]]) -> list[Mapping[str, str]]:
    """The attribute combinations as a list; ``ValueError`` naming the first that is no attribute value."""
    combos = list(combos)
    for i, combo in enumerate(combos):
        for attr in ATTRIBUTES:
            value = combo.get(attr)
            if not isinstance(value, str) or not NAME_RE.fullmatch(value):
                raise ValueError(f"combination {i}: {attr} {value!r} is not an attribute value")
    return combos


def forbidden_pairs(rules: Iterable[Rule], combos: Sequence[Mapping[str, str]]) -> set[tuple[int, int]]:
    """The ``(moved_index, target_index)`` pairs of ``combos`` whose cell the rules forbid.

    Every ordered pair counts, including a combination paired with itself (two
    distinct blocks with the same attributes).
    """
    rules = validate_rules(rules)
    combos = checked_combos(combos)
    if not rules or not combos:
        return set()
    # the answer depends on the rules' texts and the combinations' attributes alone (the program is
    # made of nothing else): the same question is answered once (a learner asks it at every checkpoint)
    key = (tuple(r.text for r in rules), tuple((c["color"], c["shape"], c["size"]) for c in combos))
    found = _PAIRS.get(key)
    if found is None:
        found = _PAIRS[key] = _solve_pairs(rules, combos)
        if len(_PAIRS) > PAIRS_CACHE_SIZE:
            _PAIRS.popitem(last=False)
    else:
        _PAIRS.move_to_end(key)
    return set(found)  # a new set, its pairs added in the order clingo found them (as it always was)


def _solve_pairs(rules: tuple[Rule, ...], combos: list[Mapping[str, str]]) -> tuple[tuple[int, int], ...]:
    """The forbidden pairs in the order clingo's models give them (each cell is one model)."""
    ctl = clingo.Control(["--warn=none", "--models=0"])
    ctl.add("base", [], _program(rules, combos))
    ctl.ground([("base", [])])
    found: list[tuple[int, int]] = []

    def on_model(model: clingo.Model) -> None:
        x = y = -1
        for sym in model.symbols(shown=True):
            if sym.name == "kb_pick_x":
                x = sym.arguments[0].number
            elif sym.name == "kb_pick_y":
                y = sym.arguments[0].number
        found.append((x, y))

    ctl.solve(on_model=on_model)
    return tuple(found)


def _program(rules: tuple[Rule, ...], combos: list[Mapping[str, str]]) -> str:
    lines = [encoding("sizes"), "#program base."]
    lines += [f"combo({i},{c['color']},{c['shape']},{c['size']})." for i, c in enumerate(combos)]
    lines += [
        f"block({_X}). block({_Y}). loc(table). loc({_X}). loc({_Y}). step(0).",
        f"holds(on({_X},table),0). holds(on({_Y},table),0).",
        "1 { kb_pick_x(K) : combo(K,_,_,_) } 1.",
        "1 { kb_pick_y(K) : combo(K,_,_,_) } 1.",
        f"block_color({_X},C) :- kb_pick_x(K), combo(K,C,_,_).",
        f"block_shape({_X},S) :- kb_pick_x(K), combo(K,_,S,_).",
        f"block_size({_X},Z) :- kb_pick_x(K), combo(K,_,_,Z).",
        f"block_color({_Y},C) :- kb_pick_y(K), combo(K,C,_,_).",
        f"block_shape({_Y},S) :- kb_pick_y(K), combo(K,_,S,_).",
        f"block_size({_Y},Z) :- kb_pick_y(K), combo(K,_,_,Z).",
        f":- not -occurs(put({_X},{_Y}),0).",
        "#show kb_pick_x/1. #show kb_pick_y/1.",
    ]
    lines += [rule.text for rule in rules]
    return "\n".join(lines) + "\n"


def forbidden_cells(rules: Iterable[Rule], cells: Sequence[Cell]) -> set[int]:
    """The indices of ``cells`` (``kb.types.Cell``, onto a block) whose put the rules forbid, with the
    target standing where the cell says (CONTRACT section 2b): on the table, or on a block ``kb_z``
    with the cell's support attributes, itself on a chain of blocks ``kb_w1, ...`` (no attributes)
    down to the table, so the target stands at the cell's level; the moved block stands on the table.

    One ground program and one solve, as ``forbidden_pairs``; puts onto the table are never forbidden here.
    """
    rules = validate_rules(rules)
    cells = list(cells)
    onto = [i for i, c in enumerate(cells) if c.target is not None]
    if not rules or not onto:
        return set()
    ctl = clingo.Control(["--warn=none", "--models=0"])
    ctl.add("base", [], _context_program(rules, cells, onto))
    ctl.ground([("base", [])])
    found: set[int] = set()

    def on_model(model: clingo.Model) -> None:
        for sym in model.symbols(shown=True):
            if sym.name == "kb_pick":
                found.add(sym.arguments[0].number)

    ctl.solve(on_model=on_model)
    return found


def _context_program(rules: tuple[Rule, ...], cells: list[Cell], onto: list[int]) -> str:
    for i in onto:
        for which, attrs in (("moved", cells[i].moved), ("target", cells[i].target),
                             ("support", None if cells[i].support == "table" else cells[i].support)):
            for attr, value in zip(ATTRIBUTES, attrs or ()):
                if not isinstance(value, str) or not NAME_RE.fullmatch(value):
                    raise ValueError(f"cell {i}: {which} {attr} {value!r} is not an attribute value")
    deepest = max(cells[i].level for i in onto)
    lines = [encoding("sizes"), "#program base."]
    for i in onto:
        cell = cells[i]
        lines.append(f"kb_cell({i}). kb_level({i},{cell.level}).")
        blocks = [(_X, cell.moved), (_Y, cell.target)]
        if cell.support != "table":
            blocks.append((_Z, cell.support))
        for name, (color, shape, size) in blocks:
            lines.append(f"kb_attrs({i},{name},{color},{shape},{size}).")
    lines += [f"kb_chain({n},kb_w{n})." for n in range(1, deepest - 1)]
    lines += [
        "1 { kb_pick(K) : kb_cell(K) } 1.",
        f"block({_X}). block({_Y}). loc(table). loc(B) :- block(B). step(0).",
        f"block({_Z}) :- kb_pick(K), kb_level(K,L), L >= 2.",
        "block(W) :- kb_pick(K), kb_level(K,L), kb_chain(N,W), N <= L-2.",
        f"holds(on({_X},table),0).",
        f"holds(on({_Y},table),0) :- kb_pick(K), kb_level(K,1).",
        f"holds(on({_Y},{_Z}),0) :- kb_pick(K), kb_level(K,L), L >= 2.",
        f"holds(on({_Z},table),0) :- kb_pick(K), kb_level(K,2).",
        f"holds(on({_Z},kb_w1),0) :- kb_pick(K), kb_level(K,L), L >= 3.",
        "holds(on(W,W2),0) :- kb_pick(K), kb_level(K,L), kb_chain(N,W), kb_chain(N+1,W2), N+1 <= L-2.",
        "holds(on(W,table),0) :- kb_pick(K), kb_level(K,L), kb_chain(N,W), N = L-2.",
        "block_color(B,C) :- kb_pick(K), kb_attrs(K,B,C,_,_).",
        "block_shape(B,S) :- kb_pick(K), kb_attrs(K,B,_,S,_).",
        "block_size(B,Z) :- kb_pick(K), kb_attrs(K,B,_,_,Z).",
        f":- not -occurs(put({_X},{_Y}),0).",
        "#show kb_pick/1.",
    ]
    lines += [rule.text for rule in rules]
    return "\n".join(lines) + "\n"


def success_rate_pairs(rules: Iterable[Rule], combos: Sequence[Mapping[str, str]]) -> dict[tuple[int, int], int]:
    """The success rate (whole percent, CONTRACT section 2d) of each ``(moved_index, target_index)`` pair
    of ``combos`` that an outcome probability of ``rules`` speaks of: the lowest ``P`` of the rules
    ``p_success(put(x,y),P,0)`` derived for two blocks with those attributes on the table at step 0,
    with the facts of ``forbidden_pairs`` (pairs left out succeed with 100). The other rules are not
    read. One ground program, every pair one answer set."""
    from kb.rule_kinds import split_rules

    rates = split_rules(validate_rules(rules))[2]
    combos = checked_combos(combos)
    if not rates or not combos:
        return {}
    # forbidden_pairs' program, the constraint that keeps the forbidden pairs turned into one that keeps the rated
    forbidden = f":- not -occurs(put({_X},{_Y}),0)."
    text = _program(rates, combos)
    if forbidden not in text:
        raise AssertionError("kb.cells._program changed: success_rate_pairs needs its constraint")
    text = text.replace(forbidden, f"kb_rated :- p_success(put({_X},{_Y}),_,0).\n:- not kb_rated.\n"
                                   "#show p_success/3.")
    ctl = clingo.Control(["--warn=none", "--models=0"])
    ctl.add("base", [], text)
    ctl.ground([("base", [])])
    found: dict[tuple[int, int], int] = {}

    def on_model(model: clingo.Model) -> None:
        x = y = -1
        rate = 100
        for sym in model.symbols(shown=True):
            if sym.name == "kb_pick_x":
                x = sym.arguments[0].number
            elif sym.name == "kb_pick_y":
                y = sym.arguments[0].number
            elif sym.name == "p_success" and str(sym.arguments[0]) == f"put({_X},{_Y})":
                rate = min(rate, sym.arguments[1].number)
        found[(x, y)] = rate

    ctl.solve(on_model=on_model)
    return found
