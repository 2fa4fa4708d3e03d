"""Rule text in and out: parse, validate and write rules of the ASP vocabulary.

Every rule that reaches a clingo ``Control`` of the knowledge base passes
through :func:`parse_rules` first, so a rule file or a scenario can never run
code or change the domain:

1. a lexical scan refuses every ``#`` directive (``#script``, ``#include``,
   ``#external``, ``#program``, ``#const``, ``#show``, aggregates such as
   ``#count``, ...) *before* clingo sees the text, because clingo's parser
   would already open an ``#include``-d file; the same scan enforces the bounds
   of ``kb.limits`` that clingo cannot take beyond: ASCII outside comments
   (clingo's logger crashes on a non-ASCII character), integers within
   ``MAX_RULE_INTEGER``, at most ``MAX_RULES`` statements of at most
   ``MAX_RULE_CHARS`` characters each (a longer one can nest deeply enough to
   crash clingo's parser);
2. clingo's own parser (``clingo.ast.parse_string`` with a ``logger``) turns the
   text into statements, so syntax errors reach the user with clingo's message
   and the line;
3. each statement must be an executability rule of CONTRACT section 2,
   ``-occurs(put(X,Y),I) :- body.``, whose body uses only ``block/1``,
   ``loc/1``, ``step/1``, the statics ``block_color/2``, ``block_shape/2``,
   ``block_size/2``, ``smaller/2``, the fluent ``holds(on(_,_),_)``,
   comparisons and default negation, and the arithmetic of steps (``+`` and
   ``-``, one variable a term, its integers adding up to at most
   ``MAX_RULE_INTEGER``: ``I+1``, ``J = I-1``); or a causal law of section 2c,
   ``holds(on(X,L),I+1) :- occurs(put(X,Y),I), body.``: the head moves the
   put's own block X one step on, ``L`` is ``table`` or a variable the body
   binds as a location (``holds(on(Y,L),I)``, ``loc(L)``, ``block(L)``, or Y),
   ``occurs`` appears once, positive, with three distinct variables, and the
   body reads the state only at the put's step ``I`` (or the start, step 0), so
   a law never reads what it causes; or an outcome probability of section 2d,
   ``p_success(put(X,Y),P,I) :- body.``: the body as for executability rules,
   ``P`` an integer 0..100 (the put's success rate in whole percent), ``I`` a
   variable;
4. safety is clingo's: the rules are grounded alone in a scratch ``Control``
   and the "unsafe variables" error is turned into an :class:`InputError`.

The checks of steps 1-4 live in :mod:`kb.rule_checks`; what kind a rule is and what it says
(``is_law``, ``split_rules``, ``rate_of``, ``dormant``, ...) in :mod:`kb.rule_kinds`.

Checking one text ends within ``TIME_LIMIT_S`` or is refused. :func:`ground_estimate`
bounds what a rule costs to ground for a scene (the knowledge base refuses a rule set
above ``MAX_GROUND_INSTANCES``), and :func:`names_apart` tells the planner which blocks
a rule set distinguishes by name (its symmetry breaking needs the others).

Rule files keep ``%`` comment lines directly above a rule as the rule's
provenance (``Rule.comments``); :func:`save_rule_file` writes them back.
"""

from __future__ import annotations

import os
import re
import stat
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import clingo
from clingo import ast

from kb.errors import InputError, toml_value
from kb.files import atomic_write_text
from kb.limits import MAX_RULE_FILE_BYTES, MAX_RULES, MAX_TEXT_LITERALS, TIME_LIMIT_S
from kb.rule_analysis import reads_start, reads_step, state_independent, variable_names, waiting_steps, walk
from kb.rule_checks import (
    FORMS,
    check_rule,
    check_safety,
    check_size,
    is_occurs,
    parse_statements,
    reread_rule,
    scan_text,
)
from kb.types import Rule

__all__ = [
    "REVISED_KNOWN",
    "RuleShape",
    "format_rules",
    "ground_estimate",
    "kb_of_text",
    "load_rule_file",
    "names_apart",
    "parse_rules",
    "read_kb_file",
    "read_kb_files",
    "read_rule_text",
    "revised_header",
    "revised_known",
    "rule_shape",
    "save_rule_file",
    "validate_rules",
]

_STATEMENTS = {
    ast.ASTType.Definition: "#const", ast.ASTType.ShowSignature: "#show", ast.ASTType.ShowTerm: "#show",
    ast.ASTType.Minimize: "optimisation statements", ast.ASTType.Script: "#script",
    ast.ASTType.Program: "#program", ast.ASTType.External: "#external", ast.ASTType.Edge: "#edge",
    ast.ASTType.Heuristic: "#heuristic", ast.ASTType.ProjectAtom: "#project",
    ast.ASTType.ProjectSignature: "#project", ast.ASTType.Defined: "#defined",
    ast.ASTType.TheoryDefinition: "#theory",
}


@dataclass(frozen=True)
class RuleShape:
    """What the knowledge base needs to know about one validated rule.

    ``step_term`` is the head's step argument as clingo prints it (``I`` in the
    contract's form). ``state_independent`` is true when the body reads no
    fluent and the step only through ``step(I)``: such a rule forbids the same
    puts in every state, which lets the planner add optimal-plan-preserving
    pruning constraints. ``reads_step`` is true when the rule may judge one put
    differently at two steps in the same state (a step appears other than in
    ``step(I)``, ``holds(F,I)`` and ``holds(F,0)``): then a shortest plan may
    have to wait. ``law`` is true for a causal law (CONTRACT section 2c); its
    ``step_term`` is the step of its ``occurs(put(X,Y),I)``, and it is never
    state independent (it changes what a put does). ``rate`` is true for an
    outcome probability (section 2d, ``p_success(put(X,Y),P,I)``); it is state
    independent as an executability rule would be with its body.
    """

    text: str
    step_term: str
    state_independent: bool
    reads_step: bool
    law: bool = False
    rate: bool = False
    waits: int = 0  # the waiting steps it may call for in a plan (``kb.rule_analysis.waiting_steps``)
    reads_start: bool = False  # the body reads the plan's start state, holds(F,0)


# Memo of rule texts that passed every check (pure: the checks depend on the text only).
_VALIDATED: dict[str, RuleShape] = {}


def parse_rules(text: str, *, source: str, where: str = "", origin: str = "known") -> list[Rule]:
    """Parse ASP text into vocabulary rules, or raise ``InputError(source, where/line, message)``."""
    multiline = "\n" in text.strip()

    def fail(line: int | None, message: str) -> InputError:
        if where:
            place = f"{where}, line {line}" if (line is not None and multiline) else where
        else:
            place = f"line {line}" if line is not None else ""
        return InputError(source, place, " ".join(message.split()))

    if "\x00" in text:  # clingo reads C strings: the rest of the text would silently vanish
        raise fail(text[:text.index("\x00")].count("\n") + 1, "a NUL character is not allowed in rule text")
    deadline = time.perf_counter() + TIME_LIMIT_S
    # An integer out of range is reported after the checks of form (clingo's parser wraps it around
    # without a word, and nothing here grounds before the report), so a rule that is wrong in form
    # as well hears about its form first.
    out_of_range = scan_text(text, fail)
    statements = parse_statements(text, fail)
    literals = 0
    for node in statements:
        if node.ast_type == ast.ASTType.Rule:
            literals += len(node.body)
            if literals > MAX_TEXT_LITERALS:
                raise fail(node.location.begin.line, f"more than {MAX_TEXT_LITERALS} body literals in one text: "
                                                     f"at most {MAX_TEXT_LITERALS} (all rules together)")
    lines = text.split("\n")  # clingo counts lines by '\n' only
    raw = text.encode("utf-8")
    starts = _line_starts(raw)
    rules: list[Rule] = []
    shapes: list[RuleShape] = []
    comment_owner: set[int] = set()
    for node in statements:
        kind = node.ast_type
        line = node.location.begin.line
        if kind == ast.ASTType.Comment:
            continue
        if kind == ast.ASTType.Program:
            if str(node) == "#program base." and line == 1 and node.location.begin.column == 1:
                continue  # the implicit program statement every parse starts with
            raise fail(line, "#program is not allowed in rule files")
        if kind != ast.ASTType.Rule:
            what = _STATEMENTS.get(kind, str(kind))
            raise fail(line, f"{what} is not allowed in rule files: only {FORMS}")
        if time.perf_counter() > deadline:
            raise fail(line, f"checking the rules took longer than the time limit ({TIME_LIMIT_S:g} s)")
        rule_text = _slice(raw, starts, node.location)
        check_size(node, rule_text, lambda message, n=node: fail(n.location.begin.line, message))
        step_term, kind = check_rule(node, lambda message, n=node: fail(n.location.begin.line, message),
                                      out_of_range=None if out_of_range is None else lambda: fail(*out_of_range))
        law = kind == "law"
        comments: tuple[str, ...] = ()
        if line not in comment_owner:
            comment_owner.add(line)
            comments = _comments_above(lines, line)
        rule = Rule(rule_text, origin=origin, comments=comments)
        if reread_rule(rule.text) != str(node):  # the one-line text is what clingo gets later: it must mean the same
            raise fail(line, "this rule reads differently on one line (a comment inside it?); "
                             "write it without comments inside")
        shape = RuleShape(rule.text, step_term, not law and state_independent(node, step_term),
                          reads_step(node, step_term), law, kind == "rate", waiting_steps(node, step_term),
                          reads_start(node))
        rules.append(rule)
        shapes.append(shape)
    if out_of_range is not None:
        raise fail(*out_of_range)
    if rules:
        check_safety(text, fail)
        if time.perf_counter() > deadline:
            raise fail(None, f"checking the rules took longer than the time limit ({TIME_LIMIT_S:g} s)")
    for rule, shape in zip(rules, shapes):
        _VALIDATED[rule.text] = shape
    return rules


def rule_shape(rule: Rule) -> RuleShape:
    """The validated shape of ``rule``; validates (and may raise ``InputError``) if not seen yet."""
    shape = _VALIDATED.get(rule.text)
    if shape is None:
        parsed = parse_rules(rule.text, source=rule.origin or "rule", where=f"rule {rule.text!r}",
                             origin=rule.origin)
        if len(parsed) != 1:
            raise InputError(rule.origin or "rule", f"rule {rule.text!r}",
                             f"a Rule must hold exactly one rule, found {len(parsed)}")
        shape = _VALIDATED[parsed[0].text]
    return shape


def validate_rules(rules: Iterable[Rule]) -> tuple[Rule, ...]:
    """Check every rule (vocabulary, form, safety, at most ``MAX_RULES``); return them as a tuple,
    duplicates dropped."""
    seen: dict[str, Rule] = {}
    for rule in rules:
        if not isinstance(rule, Rule):
            raise TypeError(f"expected kb.types.Rule, got {type(rule).__name__}")
        if rule.text not in seen and len(seen) == MAX_RULES:
            raise InputError(rule.origin or "rules", f"rule {rule.text}",
                             f"more than {MAX_RULES} rules: a knowledge base holds at most {MAX_RULES}")
        rule_shape(rule)
        seen.setdefault(rule.text, rule)
    return tuple(seen.values())


def read_rule_text(path: str | Path) -> str:
    """The text of a rule file: a regular file of at most ``MAX_RULE_FILE_BYTES``, UTF-8.

    Anything else is refused with one ``InputError`` before a byte is read: a device such as
    ``/dev/zero`` would never end, a FIFO would block until a writer comes, a directory is no file.
    The null device (``/dev/null``) reads as an empty file, as everywhere. A name no file can have
    (one with a NUL character) is no such file either, as a missing one is; an empty or unprintable
    name is shown as TOML spells it (``"\u0000": no such file``), so the line says what was given.
    """
    source = str(path)
    if not source or not source.isprintable():
        source = toml_value(source)
    try:
        info = os.stat(path)
    except (FileNotFoundError, ValueError):  # ValueError: a NUL in the name, which no file has
        raise InputError(source, "", "no such file") from None
    except OSError as exc:
        raise InputError(source, "", f"cannot read: {exc.strerror or exc}") from None
    if not stat.S_ISREG(info.st_mode):
        if _is_null_device(info):
            return ""  # --kb /dev/null: no rules, as it reads
        kind = "a directory" if stat.S_ISDIR(info.st_mode) else "not a regular file"
        raise InputError(source, "", f"{kind}: a rule file must be a regular file")
    if info.st_size > MAX_RULE_FILE_BYTES:
        raise InputError(source, "", f"{info.st_size} bytes: a rule file may hold at most "
                                     f"{MAX_RULE_FILE_BYTES} bytes (1 MiB)")
    try:
        # O_NONBLOCK: should the path have become a FIFO since the stat, opening it does not wait
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as handle:
            if not stat.S_ISREG(os.fstat(handle.fileno()).st_mode):
                raise InputError(source, "", "not a regular file: a rule file must be a regular file")
            raw = handle.read(MAX_RULE_FILE_BYTES + 1)
    except OSError as exc:
        raise InputError(source, "", f"cannot read: {exc.strerror or exc}") from None
    if len(raw) > MAX_RULE_FILE_BYTES:
        raise InputError(source, "", f"a rule file may hold at most {MAX_RULE_FILE_BYTES} bytes (1 MiB)")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise InputError(source, f"line {line}", f"not UTF-8 text (byte 0x{raw[exc.start]:02x}): "
                                                 "a rule file must be UTF-8 (ASCII outside comments)") from None


def _is_null_device(info: os.stat_result) -> bool:
    if not stat.S_ISCHR(info.st_mode):
        return False
    try:
        null = os.stat(os.devnull)
    except OSError:
        return False
    return stat.S_ISCHR(null.st_mode) and info.st_rdev == null.st_rdev


def load_rule_file(path: str | Path) -> list[Rule]:
    """Read a rule file (:func:`read_rule_text`); errors name the file and the line."""
    return read_kb_file(path)[0]


def read_kb_file(path: str | Path) -> tuple[list[Rule], list[str]]:
    """A rule file's rules (:func:`load_rule_file`) and the known rules its header declares revised
    (:func:`revised_known`: a run's ``learned.lp``), which whoever loads it leaves out of the KB, as
    the run did (``tabletop plan --kb``, ``tabletop run --kb``, ``kb=``)."""
    return kb_of_text(read_rule_text(path), path)


def kb_of_text(text: str, path: str | Path) -> tuple[list[Rule], list[str]]:
    """:func:`read_kb_file` of a file's text already read (a suite keeps the texts it checked)."""
    return parse_rules(text, source=str(path), origin=str(path)), revised_known(text)


def read_kb_files(paths: Iterable[str | Path]) -> tuple[list[Rule], list[str]]:
    """:func:`read_kb_file` of each file in turn: all their rules, and all the known rules they declare
    revised (``--kb FILE ...``)."""
    rules: list[Rule] = []
    revised: list[str] = []
    for path in paths:
        more, less = read_kb_file(path)
        rules += more
        revised += less
    return rules, revised


def ground_estimate(rule: Rule, blocks: int, steps: int) -> int:
    """About how many ground instances ``rule`` has at one time step, for ``blocks`` blocks and
    ``steps`` steps grounded so far (an upper estimate of clingo's work, not an exact count).

    The head's step is fixed (the rules part binds it to the step being grounded). Each positive
    body atom in turn (the one that adds the fewest bindings first, as clingo orders a body)
    multiplies by the values its unbound variables can take: ``block/1`` the blocks, ``loc/1``
    one more, ``step/1`` the steps, a static such as ``block_color(B,C)`` the blocks (one value
    per block), ``smaller/2`` its three pairs, ``holds(on(B,L),J)`` the blocks times the
    locations (times the steps when ``J`` is unbound); an equation ``V = term`` binds ``V``.
    """
    atoms, equations, head_step = _bindings(rule_shape(rule).text)
    bound = {head_step}
    total = 1

    def settle() -> None:
        changed = True
        while changed:
            changed = False
            for var, needs in equations:
                if var not in bound and needs <= bound:
                    bound.add(var)
                    changed = True

    def factor(atom: tuple[str, tuple[str | None, ...]]) -> int:
        name, args = atom
        free = [a is not None and a not in bound for a in args]
        if name == "block":
            return blocks if free[0] else 1
        if name == "loc":
            return blocks + 1 if free[0] else 1
        if name == "step":
            return steps if free[0] else 1
        if name == "smaller":
            return 3 if any(free) else 1
        if name in ("holds", "occurs"):  # holds(on(B,L),J); a law's occurs(put(X,Y),I)
            per_step = (blocks if free[0] else 1) * (blocks + 1 if free[1] else 1)
            return per_step * (steps if free[2] else 1)
        return blocks if free[0] else 1  # a static: one value per block

    settle()
    remaining = list(atoms)
    while remaining:
        best = min(remaining, key=factor)
        total *= max(1, factor(best))
        bound.update(a for a in best[1] if a is not None)
        remaining.remove(best)
        settle()
    return total


def names_apart(rules: Iterable[Rule]) -> tuple[frozenset[str], bool]:
    """What in ``rules`` can tell two blocks with the same attributes apart: the constants the rules
    name (a block among them is told apart from every other), and whether a rule orders terms that
    may be blocks (``X < Y``: then any two blocks are told apart by their names)."""
    names: set[str] = set()
    orders = False
    for rule in rules:
        constants, ordered = _name_use(rule_shape(rule).text)
        names |= constants
        orders = orders or ordered
    return frozenset(names), orders


def format_rules(rules: Iterable[Rule], header: Iterable[str] = ()) -> str:
    """Rule-file text: optional header comments, then each rule under its ``%`` comment lines."""
    blocks: list[str] = []
    head = [f"% {line}".rstrip() for h in header for line in str(h).splitlines()]
    if head:
        blocks.append("\n".join(head))  # a blank line keeps the header off the first rule's comments
    for rule in rules:
        lines = [f"% {line}".rstrip() for c in rule.comments for line in (str(c).splitlines() or [""])]
        lines.append(rule.text)
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks) + "\n" if blocks else ""


REVISED_KNOWN = "revised known rule: "  # a learned.lp header line, then the rule, then " (reason: evidence)..."


def revised_header(revised: Iterable[Mapping[str, str]]) -> list[str]:
    """A rule file's header naming the known rules physics contradicted (``{rule, reason, evidence}``),
    which the rules below replace (``learned.lp``; ``revised_known`` reads it back)."""
    return [f"{REVISED_KNOWN}{r['rule']} ({r['reason']}: {r['evidence']}); dropped from the KB, "
            f"the learned rules below take its place" for r in revised]


def revised_known(text: str) -> list[str]:
    """The known rules a rule file's header (its comments before the first rule) declares revised, as
    ``revised_header`` wrote them: ``tabletop plan --kb learned.lp`` leaves them out, as the run did."""
    found = []
    marker = f"% {REVISED_KNOWN}"
    for line in text.splitlines():
        if line.strip() and not line.lstrip().startswith("%"):
            break  # the first rule: the header is over
        if line.startswith(marker):
            rest = line[len(marker):]
            end = rest.find(". (")
            if end >= 0:
                found.append(rest[:end + 1])
    return found


def save_rule_file(path: str | Path, rules: Iterable[Rule], header: Iterable[str] = ()) -> None:
    """Write ``rules`` atomically: a temporary file in the same folder, then ``os.replace``."""
    atomic_write_text(Path(path), format_rules(rules, header))


# --- what grounding and symmetry need to know about a rule ------------------------------------


def _atom_args(symbol: ast.AST) -> tuple[str | None, ...]:
    """The argument positions of a body atom: a variable's name, or None (a constant or a term
    that binds nothing). ``holds(on(B,L),J)`` gives ``(B, L, J)``, a law's ``occurs(put(X,Y),I)``
    ``(X, Y, I)``."""
    args = list(symbol.arguments)
    if symbol.name in ("holds", "occurs"):
        fluent = args[0]
        args = [*fluent.arguments, args[1]]
    return tuple(a.name if a.ast_type == ast.ASTType.Variable else None for a in args)


@cache
def _bindings(text: str) -> tuple[tuple[tuple[str, tuple[str | None, ...]], ...],
                                  tuple[tuple[str, frozenset[str]], ...], str]:
    """(positive body atoms with their argument variables, equations ``V = term`` as (V, variables
    of term), the head's step variable) of a validated rule."""
    (node,) = rule_nodes(text)
    head_step = _head_step(node)
    atoms: list[tuple[str, tuple[str | None, ...]]] = []
    equations: list[tuple[str, frozenset[str]]] = []
    for literal in node.body:
        atom = literal.atom
        if literal.sign != ast.Sign.NoSign:
            continue
        if atom.ast_type == ast.ASTType.SymbolicAtom:
            atoms.append((atom.symbol.name, _atom_args(atom.symbol)))
        elif atom.ast_type == ast.ASTType.Comparison and len(atom.guards) == 1 \
                and atom.guards[0].comparison == ast.ComparisonOperator.Equal:
            left, right = atom.term, atom.guards[0].term
            for one, other in ((left, right), (right, left)):
                if one.ast_type == ast.ASTType.Variable:
                    equations.append((one.name, frozenset(variable_names(other))))
    return tuple(atoms), tuple(equations), head_step


_ORDER_OPERATORS = frozenset({ast.ComparisonOperator.LessThan, ast.ComparisonOperator.LessEqual,
                              ast.ComparisonOperator.GreaterThan, ast.ComparisonOperator.GreaterEqual})


@cache
def _name_use(text: str) -> tuple[frozenset[str], bool]:
    """(the symbolic constants of a validated rule, whether it orders a term that may be a block)."""
    (node,) = rule_nodes(text)
    constants = frozenset(re.findall(r"(?<![A-Za-z0-9_'\"])[a-z][A-Za-z0-9_']*", text))
    steps = {_head_step(node)}  # the variables that only ever hold steps
    for literal in node.body:
        atom = literal.atom
        if atom.ast_type == ast.ASTType.SymbolicAtom and atom.symbol.name in ("step", "holds"):
            last = atom.symbol.arguments[-1]
            if last.ast_type == ast.ASTType.Variable:
                steps.add(last.name)
    orders = False
    for literal in node.body:
        atom = literal.atom
        if atom.ast_type != ast.ASTType.Comparison:
            continue
        sides = [atom.term, *(g.term for g in atom.guards)]
        if not any(g.comparison in _ORDER_OPERATORS for g in atom.guards):
            continue
        for side in sides:
            if not (variable_names(side) <= steps and not _has_symbolic_constant(side)):
                orders = True
    return constants, orders


def _head_step(node: ast.AST) -> str:
    """The step variable of a validated rule: its head's ``I``, or a causal law's put's ``I``."""
    symbol = node.head.atom.symbol
    if symbol.ast_type == ast.ASTType.UnaryOperation:  # -occurs(put(X,Y),I)
        return str(symbol.argument.arguments[1])
    if symbol.name == "p_success":  # p_success(put(X,Y),P,I)
        return str(symbol.arguments[2])
    return str(law_put(node).arguments[1])


def law_put(node: ast.AST) -> ast.AST:
    """The ``occurs(put(X,Y),I)`` atom of a validated causal law."""
    return next(lit.atom.symbol for lit in node.body
                if lit.atom.ast_type == ast.ASTType.SymbolicAtom and is_occurs(lit.atom.symbol))


def _has_symbolic_constant(node: ast.AST) -> bool:
    return any((n.ast_type == ast.ASTType.SymbolicTerm and n.symbol.type != clingo.SymbolType.Number)
               or n.ast_type == ast.ASTType.Function for n in walk(node))


def rule_nodes(text: str) -> list[ast.AST]:
    statements: list[ast.AST] = []
    ast.parse_string(text, statements.append, logger=lambda code, message: None)
    return [s for s in statements if s.ast_type == ast.ASTType.Rule]


# --- text positions ---------------------------------------------------------------------------


def _line_starts(raw: bytes) -> list[int]:
    starts = [0]
    for index, byte in enumerate(raw):
        if byte == 0x0A:
            starts.append(index + 1)
    return starts


def _slice(raw: bytes, starts: list[int], location: ast.Location) -> str:
    begin = starts[location.begin.line - 1] + location.begin.column - 1
    end = starts[location.end.line - 1] + location.end.column - 1
    return raw[begin:end].decode("utf-8")


def _comments_above(lines: list[str], line: int) -> tuple[str, ...]:
    """``%`` lines directly above line ``line`` (1-based), top to bottom, without the ``%``."""
    found: list[str] = []
    index = line - 2
    while index >= 0:
        stripped = lines[index].strip()
        if not stripped.startswith("%") or stripped.startswith("%*"):
            break
        body = stripped[1:]
        found.append(body.removeprefix(" "))
        index -= 1
    return tuple(reversed(found))
