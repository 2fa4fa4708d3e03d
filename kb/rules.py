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
   comparisons and default negation; or a causal law of section 2c,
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
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import clingo
from clingo import ast

from kb.errors import InputError
from kb.files import atomic_write_text
from kb.limits import (
    MAX_BODY_LITERALS,
    MAX_RULE_CHARS,
    MAX_RULE_FILE_BYTES,
    MAX_RULE_INTEGER,
    MAX_RULE_VARIABLES,
    MAX_RULES,
    MAX_TEXT_LITERALS,
    TIME_LIMIT_S,
)
from kb.types import COLORS, SHAPES, SIZES, Rule, block_comment_end

# Body predicates of the vocabulary (CONTRACT section 2), by name and arity.
BODY_PREDICATES: frozenset[tuple[str, int]] = frozenset({
    ("block", 1), ("loc", 1), ("step", 1),
    ("block_color", 2), ("block_shape", 2), ("block_size", 2), ("smaller", 2),
    ("holds", 2),
})
_VOCABULARY_TEXT = ("block/1, loc/1, step/1, block_color/2, block_shape/2, block_size/2, "
                    "smaller/2, holds(on(_,_),_)")
_RULE_FORM = "-occurs(put(X,Y),I) :- <body>."
_LAW_FORM = "holds(on(X,L),I+1) :- occurs(put(X,Y),I), <body>."
_RATE_FORM = "p_success(put(X,Y),P,I) :- <body>."
_FORMS = f"executability rules {_RULE_FORM}, causal laws {_LAW_FORM} or outcome probabilities {_RATE_FORM}"
MAX_RATE = 100  # a success rate is written in whole percent: 0..100
# The values an attribute may take, by body predicate (its value arguments: the second, or both of smaller/2).
_ATTRIBUTE_VALUES: dict[str, tuple[str, tuple[str, ...]]] = {
    "block_color": ("colour", COLORS), "block_shape": ("shape", SHAPES),
    "block_size": ("size", SIZES), "smaller": ("size", SIZES),
}

# AST nodes that never belong in a vocabulary rule.
_REFUSED_NODES: dict[ast.ASTType, str] = {
    ast.ASTType.Aggregate: "choice rules and aggregates",
    ast.ASTType.BodyAggregate: "aggregates",
    ast.ASTType.HeadAggregate: "choice rules and aggregates",
    ast.ASTType.ConditionalLiteral: "conditional literals",
    ast.ASTType.Disjunction: "disjunctive heads",
    ast.ASTType.TheoryAtom: "theory atoms",
    ast.ASTType.BooleanConstant: "#true/#false",
    ast.ASTType.Interval: "intervals (a..b)",  # they would ground the rule over ranges of numbers
    ast.ASTType.Pool: "pools (a;b)",
}
_STATEMENTS = {
    ast.ASTType.Definition: "#const", ast.ASTType.ShowSignature: "#show", ast.ASTType.ShowTerm: "#show",
    ast.ASTType.Minimize: "optimisation statements", ast.ASTType.Script: "#script",
    ast.ASTType.Program: "#program", ast.ASTType.External: "#external", ast.ASTType.Edge: "#edge",
    ast.ASTType.Heuristic: "#heuristic", ast.ASTType.ProjectAtom: "#project",
    ast.ASTType.ProjectSignature: "#project", ast.ASTType.Defined: "#defined",
    ast.ASTType.TheoryDefinition: "#theory",
}
_LOCATION_RE = re.compile(r"^<(?:string|block)>:(\d+):\d+(?:-(?:\d+:)?\d+)?:\s*(?:error|note|info|warning):\s*")
_UNSAFE_NOTE_RE = re.compile(r"note: '([^']+)' is unsafe")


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
    out_of_range = _scan(text, fail)
    statements = _parse(text, fail)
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
            raise fail(line, f"{what} is not allowed in rule files: only {_FORMS}")
        if time.perf_counter() > deadline:
            raise fail(line, f"checking the rules took longer than the time limit ({TIME_LIMIT_S:g} s)")
        rule_text = _slice(raw, starts, node.location)
        _check_size(node, rule_text, lambda message, n=node: fail(n.location.begin.line, message))
        step_term, kind = _check_rule(node, lambda message, n=node: fail(n.location.begin.line, message),
                                      out_of_range=None if out_of_range is None else lambda: fail(*out_of_range))
        law = kind == "law"
        comments: tuple[str, ...] = ()
        if line not in comment_owner:
            comment_owner.add(line)
            comments = _comments_above(lines, line)
        rule = Rule(rule_text, origin=origin, comments=comments)
        if _reread(rule.text) != str(node):  # the one-line text is what clingo gets later: it must mean the same
            raise fail(line, "this rule reads differently on one line (a comment inside it?); "
                             "write it without comments inside")
        shape = RuleShape(rule.text, step_term, not law and _state_independent(node, step_term),
                          _reads_step(node, step_term), law, kind == "rate")
        rules.append(rule)
        shapes.append(shape)
    if out_of_range is not None:
        raise fail(*out_of_range)
    if rules:
        _check_safety(text, fail)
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
    The null device (``/dev/null``) reads as an empty file, as everywhere.
    """
    source = str(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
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
    text = read_rule_text(path)
    return parse_rules(text, source=str(path), origin=str(path))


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


# --- the checks -------------------------------------------------------------------------------


# What the lexical scan stops at: comments, strings, '#', a statement's end, a number (not inside
# a name such as b12 or X1), and any character outside printable ASCII, tab, newline and return.
_SCAN_RE = re.compile(r"""%|"|#|\.|(?<![A-Za-z0-9_'])[0-9]+|[^\t\n\r\x20-\x7e]""")
_STRING_RE = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)
_STRING_BAD_RE = re.compile(r"[^\t\n\r\x20-\x7e]")
_SIGNIFICANT_RE = re.compile(r"\S")


def _scan(text: str, fail) -> tuple[int, str] | None:
    """Lexical checks before clingo sees the text (``kb.limits``): no ``#`` outside strings and
    comments (clingo's parser would already open an ``#include``-d file); ASCII outside comments
    (clingo's logger cannot report a non-ASCII character: a crash in C); no integer beyond
    ``MAX_RULE_INTEGER``; at most ``MAX_RULES`` statements, each of at most ``MAX_RULE_CHARS``
    characters without its comments (a longer one can nest terms deeply enough to crash clingo).
    Returns the first integer out of range, as (line, message), for the caller to report."""
    n = len(text)
    out_of_range: tuple[int, str] | None = None
    pos = 0
    statements = 0
    start: int | None = None  # where the current statement begins (its first character)
    skipped = 0  # comment characters inside the current statement

    def line_at(index: int) -> int:
        return text.count("\n", 0, index) + 1

    def check_length(index: int) -> None:
        if start is not None and index - start - skipped > MAX_RULE_CHARS:
            raise fail(line_at(start), f"a rule longer than {MAX_RULE_CHARS} characters is not allowed")

    while True:
        if start is None:
            first = _SIGNIFICANT_RE.search(text, pos)
            if first is None:
                return out_of_range
            if text[first.start()] != "%":
                start, skipped = first.start(), 0
        match = _SCAN_RE.search(text, pos)
        if match is None:
            check_length(n)
            return out_of_range
        i, token = match.start(), match.group()
        check_length(i)
        if token == "%":
            if text.startswith("%*", i):
                end = block_comment_end(text, i)
                if end < 0:
                    raise fail(line_at(i), "unterminated block comment %* ... *%")
            else:
                end = text.find("\n", i)
                end = n if end < 0 else end
            if start is not None:
                skipped += end - i
            pos = end
        elif token == '"':
            string = _STRING_RE.match(text, i)
            end = string.end() if string else n  # unterminated: clingo reports it
            bad = _STRING_BAD_RE.search(text, i, end)
            if bad:
                raise fail(line_at(bad.start()), _character_message(bad.group()))
            pos = end
        elif token == "#":
            word = re.match(r"#([A-Za-z_]*)", text[i:i + 64])
            name = "#" + (word.group(1) if word else "")
            raise fail(line_at(i), f"{name} is not allowed in rule files: only {_FORMS} "
                                   "(no directives, aggregates or scripts)")
        elif token == ".":
            if text.startswith("..", i):  # an interval a..b: refused later, with its name
                pos = i + 2
                continue
            statements += 1
            if statements > MAX_RULES:
                raise fail(line_at(i), f"more than {MAX_RULES} rules in one text: at most {MAX_RULES} are allowed")
            start = None
            pos = i + 1
        elif token[0].isdigit():
            too_long = len(token.lstrip("0")) > len(str(MAX_RULE_INTEGER))
            if out_of_range is None and (too_long or int(token) > MAX_RULE_INTEGER):
                shown = token if len(token) <= 24 else f"{token[:20]}... ({len(token)} digits)"
                message = (f"the integer {shown} is out of range: integers in rules lie in "
                           f"-{MAX_RULE_INTEGER}..{MAX_RULE_INTEGER} (steps; no plan is longer)")
                out_of_range = (line_at(i), message)
            pos = match.end()
        else:
            raise fail(line_at(i), _character_message(token))


def _character_message(char: str) -> str:
    code = f"U+{ord(char):04X}"
    if ord(char) < 0x20 or ord(char) == 0x7F:
        return f"the control character {code} is not allowed in rule text"
    return (f"the non-ASCII character {code} is not allowed in rule text outside comments "
            "(constants and names are ASCII)")


def _reread(text: str) -> str | None:
    """The one rule in ``text`` as clingo prints it, or None when ``text`` is not exactly one rule."""
    statements: list[ast.AST] = []
    try:
        ast.parse_string(text, statements.append, logger=lambda code, message: None)
    except RuntimeError:
        return None
    found = [s for s in statements if s.ast_type == ast.ASTType.Rule]
    return str(found[0]) if len(found) == 1 else None


def _parse(text: str, fail) -> list[ast.AST]:
    statements: list[ast.AST] = []
    messages: list[str] = []

    def logger(code: clingo.MessageCode, message: str) -> None:
        messages.append(message)

    try:
        ast.parse_string(text, statements.append, logger=logger, message_limit=5)
    except RuntimeError as exc:
        line, message = _first_error(messages, str(exc))
        raise fail(line, message) from None
    return statements


def _first_error(messages: list[str], fallback: str) -> tuple[int | None, str]:
    for message in messages:
        if "error:" in message:
            first = message.strip().splitlines()[0]
            match = _LOCATION_RE.match(first)
            if match:
                return int(match.group(1)), first[match.end():]
            return None, first
    return None, fallback


# A variable as clingo reads one (outside strings): a word that starts with a capital letter.
_VARIABLE_RE = re.compile(r"(?<![A-Za-z0-9_'])_*[A-Z][A-Za-z0-9_']*")
_STRINGS_RE = re.compile(r'"(?:[^"\\]|\\.)*"')


def _check_size(node: ast.AST, text: str, fail) -> None:
    """At most ``MAX_BODY_LITERALS`` body literals and ``MAX_RULE_VARIABLES`` variables (kb.limits).
    The variables are counted in the rule's text (a walk over clingo's AST costs far more)."""
    if len(node.body) > MAX_BODY_LITERALS:
        raise fail(f"a rule body of {len(node.body)} literals is not allowed: at most {MAX_BODY_LITERALS}")
    count = len(set(_VARIABLE_RE.findall(_STRINGS_RE.sub('""', text))))
    if count > MAX_RULE_VARIABLES:
        raise fail(f"a rule with {count} variables is not allowed: at most {MAX_RULE_VARIABLES}")


def _check_rule(node: ast.AST, fail, out_of_range=None) -> tuple[str, str]:
    """Check head and body of one rule; return the head's step term (a law's: its put's step) and
    its kind: ``rule`` (executability), ``law`` (causal law) or ``rate`` (outcome probability).
    ``out_of_range`` makes the error of an integer beyond the bounds, reported first when the
    success rate is out of 0..100 (clingo's parser has wrapped such an integer around)."""
    head = node.head
    if head.ast_type != ast.ASTType.Literal:
        what = _REFUSED_NODES.get(head.ast_type, "this head")
        raise fail(f"{what} are not allowed: only {_FORMS}")
    if head.sign != ast.Sign.NoSign:
        raise fail(f"a head cannot be negated with 'not': only {_FORMS}")
    atom = head.atom
    if atom.ast_type == ast.ASTType.BooleanConstant:
        raise fail(f"integrity constraints are not allowed: write the rule as {_RULE_FORM}")
    if atom.ast_type != ast.ASTType.SymbolicAtom:
        raise fail(f"only {_FORMS} are allowed")
    symbol = atom.symbol
    if symbol.ast_type == ast.ASTType.Function and symbol.name == "holds" and not symbol.external:
        step = _check_law_head(node, fail)
        kind = "law"
    elif symbol.ast_type == ast.ASTType.Function and symbol.name == "p_success" and not symbol.external:
        step = _check_rate_head(symbol, fail, out_of_range)
        kind = "rate"
    else:
        if not (symbol.ast_type == ast.ASTType.UnaryOperation and symbol.operator_type == ast.UnaryOperator.Minus
                and symbol.argument.ast_type == ast.ASTType.Function and symbol.argument.name == "occurs"
                and len(symbol.argument.arguments) == 2 and not symbol.argument.external):
            raise fail(f"a rule may only derive -occurs(put(X,Y),I), or as a causal law {_LAW_FORM}, "
                       f"or as an outcome probability {_RATE_FORM}; found head {symbol}")
        action, step = symbol.argument.arguments
        if not (action.ast_type == ast.ASTType.Function and action.name == "put" and len(action.arguments) == 2):
            raise fail(f"the action in the head must be put(X,Y); found {action}")
        if step.ast_type != ast.ASTType.Variable:
            raise fail(f"the step in the head must be a variable bound by step(I); found {step}")
        kind = "rule"
    law = kind == "law"
    _check_terms(head, fail)
    for literal in node.body:
        if literal.ast_type != ast.ASTType.Literal:
            what = _REFUSED_NODES.get(literal.ast_type, str(literal.ast_type))
            raise fail(f"{what} are not allowed in rule bodies")
        _check_terms(literal, fail)
        body_atom = literal.atom
        if body_atom.ast_type == ast.ASTType.Comparison:
            continue
        if body_atom.ast_type != ast.ASTType.SymbolicAtom:
            what = _REFUSED_NODES.get(body_atom.ast_type, str(body_atom.ast_type))
            raise fail(f"{what} are not allowed in rule bodies")
        if law and _is_occurs(body_atom.symbol):
            continue  # the law's put, checked by _check_law_head
        _check_body_atom(body_atom.symbol, fail)
        if law and body_atom.symbol.name == "holds":
            when = body_atom.symbol.arguments[1]
            if str(when) not in (str(step), "0"):
                raise fail(f"a causal law reads the state at its put's step {step} (or at 0), not at {when}: "
                           f"found {body_atom.symbol}")
    return str(step), kind


def _is_occurs(symbol: ast.AST) -> bool:
    return symbol.ast_type == ast.ASTType.Function and symbol.name == "occurs"


def _check_rate_head(symbol: ast.AST, fail, out_of_range=None) -> ast.AST:
    """Check an outcome probability's head ``p_success(put(X,Y),P,I)`` (CONTRACT section 2d): the put
    as in an executability rule's head, ``P`` an integer 0..100, ``I`` a variable; return ``I``."""
    if len(symbol.arguments) != 3:
        raise fail(f"an outcome probability's head is p_success(put(X,Y),P,I) with P in 0..{MAX_RATE}; "
                   f"found {symbol}")
    action, rate, step = symbol.arguments
    if not (action.ast_type == ast.ASTType.Function and action.name == "put" and len(action.arguments) == 2
            and not action.external):
        raise fail(f"the action in the head must be put(X,Y); found {action}")
    if not (rate.ast_type == ast.ASTType.SymbolicTerm and rate.symbol.type == clingo.SymbolType.Number
            and 0 <= rate.symbol.number <= MAX_RATE):
        if out_of_range is not None:
            raise out_of_range()
        raise fail(f"the success rate P of p_success(put(X,Y),P,I) is a whole percent, an integer 0..{MAX_RATE}; "
                   f"found {rate}")
    if step.ast_type != ast.ASTType.Variable:
        raise fail(f"the step in the head must be a variable bound by step(I); found {step}")
    return step


def _check_law_head(node: ast.AST, fail) -> ast.AST:
    """Check a causal law's head ``holds(on(X,L),I+1)`` against its one ``occurs(put(X,Y),I)``
    (CONTRACT section 2c); return the put's step variable ``I``."""
    symbol = node.head.atom.symbol
    puts = [lit for lit in node.body if lit.ast_type == ast.ASTType.Literal
            and lit.atom.ast_type == ast.ASTType.SymbolicAtom and _is_occurs(lit.atom.symbol)]
    if not puts:
        raise fail(f"a rule may only derive -occurs(put(X,Y),I), or as a causal law {_LAW_FORM}; "
                   f"found head {symbol} without occurs(put(X,Y),I) in the body")
    if len(puts) > 1:
        raise fail(f"a causal law has one occurs(put(X,Y),I) in its body; found {len(puts)}")
    (put_literal,) = puts
    occurs = put_literal.atom.symbol
    if put_literal.sign != ast.Sign.NoSign:
        raise fail(f"the put of a causal law must be positive, occurs(put(X,Y),I); found {put_literal}")
    action = occurs.arguments[0] if len(occurs.arguments) == 2 else None
    if not (action is not None and action.ast_type == ast.ASTType.Function and action.name == "put"
            and len(action.arguments) == 2 and not action.external
            and all(t.ast_type == ast.ASTType.Variable for t in (*action.arguments, occurs.arguments[1]))):
        raise fail(f"the put of a causal law must be occurs(put(X,Y),I) with variables X, Y, I; found {occurs}")
    x, y = (str(t) for t in action.arguments)
    i = str(occurs.arguments[1])
    if len({x, y, i}) < 3 or "_" in (x, y, i):
        raise fail(f"the put of a causal law must be occurs(put(X,Y),I) with three distinct named variables; "
                   f"found {occurs}")
    fluent = symbol.arguments[0] if len(symbol.arguments) == 2 else None
    if not (fluent is not None and fluent.ast_type == ast.ASTType.Function and fluent.name == "on"
            and len(fluent.arguments) == 2):
        raise fail(f"a causal law's head must be holds(on(X,L),I+1); found {symbol}")
    moved, where = fluent.arguments
    if str(moved) != x:
        raise fail(f"a causal law says where the put's own block {x} lands: its head must be "
                   f"holds(on({x},L),{i}+1), not {symbol} (it would move another block)")
    when = symbol.arguments[1]
    if not (when.ast_type == ast.ASTType.BinaryOperation and when.operator_type == ast.BinaryOperator.Plus
            and str(when.left) == i and when.right.ast_type == ast.ASTType.SymbolicTerm
            and when.right.symbol.type == clingo.SymbolType.Number and when.right.symbol.number == 1):
        raise fail(f"a causal law's head is the step after its put: holds(on({x},L),{i}+1), not {symbol}")
    if where.ast_type == ast.ASTType.SymbolicTerm and str(where) == "table":
        return occurs.arguments[1]
    if where.ast_type != ast.ASTType.Variable or str(where) == "_":
        raise fail(f"the location in a causal law's head must be table or a variable the body binds; "
                   f"found {where} in {symbol}")
    name = str(where)
    if name == x:
        raise fail(f"a causal law cannot put {x} on itself: {symbol}")
    if name == i:
        raise fail(f"the location {name} in {symbol} is the put's step, not a location")
    if name != y and not any(_binds_location(lit, name) for lit in node.body):
        raise fail(f"the location {name} in {symbol} is bound by no body atom as a location: bind it, "
                   f"e.g. holds(on({y},{name}),{i}) (where {y} stands) or loc({name})")
    return occurs.arguments[1]


def _binds_location(literal: ast.AST, name: str) -> bool:
    """Whether a positive body literal binds variable ``name`` as a location: ``block(L)``,
    ``loc(L)``, or either place of ``holds(on(B,L),_)``."""
    if literal.ast_type != ast.ASTType.Literal or literal.sign != ast.Sign.NoSign:
        return False
    atom = literal.atom
    if atom.ast_type != ast.ASTType.SymbolicAtom or atom.symbol.ast_type != ast.ASTType.Function:
        return False
    symbol = atom.symbol
    if symbol.name in ("block", "loc") and len(symbol.arguments) == 1:
        return str(symbol.arguments[0]) == name
    if symbol.name == "holds" and len(symbol.arguments) == 2:
        fluent = symbol.arguments[0]
        return fluent.ast_type == ast.ASTType.Function and any(str(a) == name for a in fluent.arguments)
    return False


def _check_body_atom(symbol: ast.AST, fail) -> None:
    if symbol.ast_type == ast.ASTType.UnaryOperation:
        raise fail(f"classical negation is only allowed in the head (-occurs); found {symbol} in the body")
    if symbol.ast_type != ast.ASTType.Function:
        raise fail(f"{symbol} is not an atom of the vocabulary ({_VOCABULARY_TEXT})")
    key = (symbol.name, len(symbol.arguments))
    if key not in BODY_PREDICATES:
        if symbol.name == "occurs":
            raise fail("occurs/2 may only appear in the head, as -occurs(put(X,Y),I), or once in the body "
                       f"of a causal law {_LAW_FORM}")
        raise fail(f"{symbol.name}/{len(symbol.arguments)} is not in the vocabulary ({_VOCABULARY_TEXT})")
    # A constant no scenario can give a block (scenario files accept only these values) makes a
    # rule that can never fire: a typo such as block_shape(Y,triangel), refused rather than kept.
    values = _ATTRIBUTE_VALUES.get(symbol.name)
    if values is not None:
        for term in symbol.arguments[1 if symbol.name != "smaller" else 0:]:
            if term.ast_type == ast.ASTType.SymbolicTerm and str(term) not in values[1]:
                raise fail(f"{symbol}: {term} is not a {values[0]} (known: {', '.join(values[1])})")
    if symbol.name == "holds":
        fluent = symbol.arguments[0]
        if not (fluent.ast_type == ast.ASTType.Function and fluent.name == "on" and len(fluent.arguments) == 2):
            raise fail(f"the only fluent is on(B,L): write holds(on(B,L),I), not {symbol}")


def _check_terms(node: ast.AST, fail) -> None:
    """Walk every sub-node: no refused constructs, no ``@`` calls into scripts."""
    stack = [node]
    while stack:
        current = stack.pop()
        kind = current.ast_type
        if kind in _REFUSED_NODES:
            raise fail(f"{_REFUSED_NODES[kind]} are not allowed in vocabulary rules")
        if kind == ast.ASTType.Function and current.external:
            raise fail(f"external function calls (@{current.name}) are not allowed")
        for key in current.child_keys:
            child = getattr(current, key)
            if child is None:
                continue
            if isinstance(child, ast.AST):
                stack.append(child)
            else:
                stack.extend(c for c in child if isinstance(c, ast.AST))


def _state_independent(node: ast.AST, step_term: str) -> bool:
    """True when the body reads no fluent and uses the head's step variable only in ``step/1``."""
    if not re.fullmatch(r"[A-Z][A-Za-z0-9_']*", step_term):
        return False
    for literal in node.body:
        atom = literal.atom
        if atom.ast_type == ast.ASTType.SymbolicAtom:
            symbol = atom.symbol
            if symbol.name == "holds":
                return False
            if symbol.name == "step":
                if str(symbol.arguments[0]) != step_term:
                    return False
                continue
        if step_term in _variables(atom):
            return False
    return True


def _reads_step(node: ast.AST, step_term: str) -> bool:
    """False only when the body reads steps nowhere but in ``step(I)`` and ``holds(F,I)`` for the
    head's ``I`` and in ``holds(F,0)`` (the start state): such a rule judges a put the same at every
    step of one state, so a shortest plan never waits. Anything else counts as reading the step."""
    if not re.fullmatch(r"[A-Z][A-Za-z0-9_']*", step_term):
        return True
    for literal in node.body:
        atom = literal.atom
        if atom.ast_type == ast.ASTType.SymbolicAtom and atom.symbol.name == "occurs":
            continue  # a causal law's put (validated: occurs(put(X,Y),I) with I the step term)
        if atom.ast_type == ast.ASTType.SymbolicAtom and atom.symbol.name in ("step", "holds"):
            *others, step = atom.symbol.arguments
            if any(step_term in _variables(a) for a in others):
                return True
            if str(step) == step_term or (atom.symbol.name == "holds" and str(step) == "0"):
                continue
            return True
        if step_term in _variables(atom):
            return True
    return False


def _nodes(node: ast.AST) -> Iterator[ast.AST]:
    """Every node of a clingo AST below ``node`` (itself included), depth first."""
    stack = [node]
    while stack:
        current = stack.pop()
        yield current
        for key in current.child_keys:
            child = getattr(current, key)
            if isinstance(child, ast.AST):
                stack.append(child)
            elif child is not None:
                stack.extend(c for c in child if isinstance(c, ast.AST))


def _variables(node: ast.AST) -> set[str]:
    return {n.name for n in _nodes(node) if n.ast_type == ast.ASTType.Variable}


def _check_safety(text: str, fail) -> None:
    """Ground the rules alone: clingo reports unsafe variables through the logger."""
    messages: list[str] = []

    def logger(code: clingo.MessageCode, message: str) -> None:
        if code == clingo.MessageCode.RuntimeError:
            messages.append(message)

    ctl = clingo.Control(["--warn=none"], logger=logger, message_limit=5)
    try:
        ctl.add("base", [], text)
        ctl.ground([("base", [])])
    except RuntimeError as exc:
        for message in messages:
            if "unsafe variables" in message:
                first = message.strip().splitlines()[0]
                match = _LOCATION_RE.match(first)
                names = sorted(set(_UNSAFE_NOTE_RE.findall(message)))
                plural = "s" if len(names) > 1 else ""
                raise fail(int(match.group(1)) if match else None,
                           f"unsafe variable{plural} {', '.join(names)}: every variable must occur in a "
                           "positive body atom, e.g. block(X), loc(Y), step(I)") from None
        line, message = _first_error(messages, str(exc))
        raise fail(line, message) from None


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
    (node,) = _rule_nodes(text)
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
                    equations.append((one.name, frozenset(_variables(other))))
    return tuple(atoms), tuple(equations), head_step


_ORDER_OPERATORS = frozenset({ast.ComparisonOperator.LessThan, ast.ComparisonOperator.LessEqual,
                              ast.ComparisonOperator.GreaterThan, ast.ComparisonOperator.GreaterEqual})


@cache
def _name_use(text: str) -> tuple[frozenset[str], bool]:
    """(the symbolic constants of a validated rule, whether it orders a term that may be a block)."""
    (node,) = _rule_nodes(text)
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
            if not (_variables(side) <= steps and not _has_symbolic_constant(side)):
                orders = True
    return constants, orders


def _head_step(node: ast.AST) -> str:
    """The step variable of a validated rule: its head's ``I``, or a causal law's put's ``I``."""
    symbol = node.head.atom.symbol
    if symbol.ast_type == ast.ASTType.UnaryOperation:  # -occurs(put(X,Y),I)
        return str(symbol.argument.arguments[1])
    if symbol.name == "p_success":  # p_success(put(X,Y),P,I)
        return str(symbol.arguments[2])
    return str(_law_put(node).arguments[1])


def _law_put(node: ast.AST) -> ast.AST:
    """The ``occurs(put(X,Y),I)`` atom of a validated causal law."""
    return next(lit.atom.symbol for lit in node.body
                if lit.atom.ast_type == ast.ASTType.SymbolicAtom and _is_occurs(lit.atom.symbol))


def _has_symbolic_constant(node: ast.AST) -> bool:
    return any((n.ast_type == ast.ASTType.SymbolicTerm and n.symbol.type != clingo.SymbolType.Number)
               or n.ast_type == ast.ASTType.Function for n in _nodes(node))


def _rule_nodes(text: str) -> list[ast.AST]:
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


# --- causal laws ------------------------------------------------------------------------------


def is_law(rule: Rule) -> bool:
    """Whether ``rule`` is a causal law (CONTRACT section 2c), validated first."""
    return rule_shape(rule).law


def is_rate(rule: Rule) -> bool:
    """Whether ``rule`` is an outcome probability (CONTRACT section 2d), validated first."""
    return rule_shape(rule).rate


def split_laws(rules: Iterable[Rule]) -> tuple[tuple[Rule, ...], tuple[Rule, ...]]:
    """(the executability rules, the causal laws) of ``rules``, each in the given order; outcome
    probabilities are in neither (``split_rules``)."""
    executability, laws, _rates = split_rules(rules)
    return executability, laws


def split_rules(rules: Iterable[Rule]) -> tuple[tuple[Rule, ...], tuple[Rule, ...], tuple[Rule, ...]]:
    """(the executability rules, the causal laws, the outcome probabilities) of ``rules``, each in the
    given order."""
    rules = tuple(rules)
    shapes = [rule_shape(r) for r in rules]
    return (tuple(r for r, s in zip(rules, shapes) if not s.law and not s.rate),
            tuple(r for r, s in zip(rules, shapes) if s.law),
            tuple(r for r, s in zip(rules, shapes) if s.rate))


def rate_of(rule: Rule) -> int:
    """The success rate (whole percent, 0..100) an outcome probability gives; ``ValueError`` for
    any other rule."""
    shape = rule_shape(rule)
    if not shape.rate:
        raise ValueError(f"not an outcome probability p_success(put(X,Y),P,I): {rule.text}")
    return _rate_parts(shape.text)[3]


def rate_parts(rule: Rule) -> tuple[str, str, str, int, tuple[str, ...]] | None:
    """``(X, Y, I, P, body literals)`` of an outcome probability ``p_success(put(X,Y),P,I) :- body.``,
    the terms and literals as clingo prints them; None for any other rule."""
    shape = rule_shape(rule)
    return _rate_parts(shape.text) if shape.rate else None


@cache
def _rate_parts(text: str) -> tuple[str, str, str, int, tuple[str, ...]]:
    (node,) = _rule_nodes(text)
    action, rate, step = node.head.atom.symbol.arguments
    x, y = (str(t) for t in action.arguments)
    return x, y, str(step), rate.symbol.number, tuple(str(lit) for lit in node.body)


def dormant(law: Rule, rules: Iterable[Rule]) -> bool:
    """Whether one of the executability rules ``rules`` forbids every put ``law`` speaks of, read off
    the text: a rule ``-occurs(put(X,Y),I) :- B.`` with the law's own ``X``, ``Y``, ``I`` whose body
    literals ``B`` are all among the law's (as the laws ``learner.causal`` writes: the body of the
    executability rule they explain, plus what binds the location). Such a law never fires on a put
    a plan can make, so planning may leave it out; it still predicts (``KnowledgeBase.predict``)."""
    if not is_law(law):
        return False
    return any(_covers(rule_shape(rule).text, rule_shape(law).text) for rule in rules
               if not is_law(rule) and not is_rate(rule))


@cache
def _covers(rule_text: str, law_text: str) -> bool:
    (law,) = _rule_nodes(law_text)
    put = _law_put(law)
    names = tuple(str(t) for t in (*put.arguments[0].arguments, put.arguments[1]))
    body = {str(lit) for lit in law.body if not (lit.atom.ast_type == ast.ASTType.SymbolicAtom
                                                 and _is_occurs(lit.atom.symbol))}
    (rule,) = _rule_nodes(rule_text)
    occurs = rule.head.atom.symbol.argument
    head = tuple(str(t) for t in (*occurs.arguments[0].arguments, occurs.arguments[1]))
    return head == names and {str(lit) for lit in rule.body} <= body


def executability_parts(rule: Rule) -> tuple[str, str, str, tuple[str, ...]] | None:
    """``(X, Y, I, body literals)`` of an executability rule ``-occurs(put(X,Y),I) :- body.`` whose
    put is three variables, each literal as clingo prints it; None for a law, an outcome probability or
    a rule with a constant in its put (``put(X,table)``). What ``learner.causal`` builds a law's body from."""
    shape = rule_shape(rule)
    if shape.law or shape.rate:
        return None
    return _executability_parts(shape.text)


@cache
def _executability_parts(text: str) -> tuple[str, str, str, tuple[str, ...]] | None:
    (node,) = _rule_nodes(text)
    occurs = node.head.atom.symbol.argument
    terms = (*occurs.arguments[0].arguments, occurs.arguments[1])
    if not all(t.ast_type == ast.ASTType.Variable for t in terms) or len({str(t) for t in terms}) < 3:
        return None
    x, y, i = (str(t) for t in terms)
    return x, y, i, tuple(str(lit) for lit in node.body)


def variables_of(rule: Rule) -> frozenset[str]:
    """The variable names of a rule (its text outside strings)."""
    return frozenset(_VARIABLE_RE.findall(_STRINGS_RE.sub('""', rule_shape(rule).text)))
