"""The hostile-input checks of rule text, which :func:`kb.rules.parse_rules` runs on every text.

A lexical scan before clingo sees the text (no ``#`` directive, ASCII outside comments, the bounds
of ``kb.limits``), clingo's parser with its messages, the checks of form of one statement against
the vocabulary (CONTRACT sections 2, 2c and 2d), and safety, by grounding the rules alone: steps
1-4 of :mod:`kb.rules`. Each check raises what its ``fail`` makes of a message (an ``InputError``
with the source and the line).

The analyses the planner needs of a checked rule are in :mod:`kb.rule_analysis`.
"""

from __future__ import annotations

import re

import clingo
from clingo import ast

from kb.limits import MAX_BODY_LITERALS, MAX_RULE_CHARS, MAX_RULE_INTEGER, MAX_RULE_VARIABLES, MAX_RULES
from kb.rule_analysis import children, walk
from kb.types import COLORS, SHAPES, SIZES, block_comment_end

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
FORMS = f"executability rules {_RULE_FORM}, causal laws {_LAW_FORM} or outcome probabilities {_RATE_FORM}"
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
# Arithmetic: the vocabulary's only numbers are steps, counted on and back (I+1, J = I-1) and
# compared (I > 3), so + and - (and a unary minus) are all a rule needs. The other operators are
# refused: none means anything for steps, and with them a rule of small integers reaches far beyond
# clingo's 32-bit range, which it wraps around without a word (1000**1000 became 0).
_REFUSED_OPERATORS: dict[ast.BinaryOperator, str] = {
    ast.BinaryOperator.Multiplication: "multiplication (*)",
    ast.BinaryOperator.Division: "division (/)",
    ast.BinaryOperator.Modulo: "modulo (\\)",
    ast.BinaryOperator.Power: "power (**)",
    ast.BinaryOperator.And: "bitwise and (&)",
    ast.BinaryOperator.Or: "bitwise or (?)",
    ast.BinaryOperator.XOr: "bitwise exclusive or (^)",
}
_REFUSED_UNARY: dict[ast.UnaryOperator, str] = {
    ast.UnaryOperator.Negation: "bitwise negation (~)",
    ast.UnaryOperator.Absolute: "absolute value (|...|)",
}
_ARITHMETIC = "arithmetic in rules is + and - on steps, as in I+1, J = I-1, I > 3"
_LOCATION_RE = re.compile(r"^<(?:string|block)>:(\d+):\d+(?:-(?:\d+:)?\d+)?:\s*(?:error|note|info|warning):\s*")
_UNSAFE_NOTE_RE = re.compile(r"note: '([^']+)' is unsafe")


# What the lexical scan stops at: comments, strings, '#', a statement's end, a number (not inside
# a name such as b12 or X1), and any character outside printable ASCII, tab, newline and return.
_SCAN_RE = re.compile(r"""%|"|#|\.|(?<![A-Za-z0-9_'])[0-9]+|[^\t\n\r\x20-\x7e]""")
_STRING_RE = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)
_STRING_BAD_RE = re.compile(r"[^\t\n\r\x20-\x7e]")
_SIGNIFICANT_RE = re.compile(r"\S")


def scan_text(text: str, fail) -> tuple[int, str] | None:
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
            raise fail(line_at(i), f"{name} is not allowed in rule files: only {FORMS} "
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


def reread_rule(text: str) -> str | None:
    """The one rule in ``text`` as clingo prints it, or None when ``text`` is not exactly one rule."""
    statements: list[ast.AST] = []
    try:
        ast.parse_string(text, statements.append, logger=lambda code, message: None)
    except RuntimeError:
        return None
    found = [s for s in statements if s.ast_type == ast.ASTType.Rule]
    return str(found[0]) if len(found) == 1 else None


def parse_statements(text: str, fail) -> list[ast.AST]:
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
VARIABLE_RE = re.compile(r"(?<![A-Za-z0-9_'])_*[A-Z][A-Za-z0-9_']*")
STRINGS_RE = re.compile(r'"(?:[^"\\]|\\.)*"')


def check_size(node: ast.AST, text: str, fail) -> None:
    """At most ``MAX_BODY_LITERALS`` body literals and ``MAX_RULE_VARIABLES`` variables (kb.limits).
    The variables are counted in the rule's text (a walk over clingo's AST costs far more)."""
    if len(node.body) > MAX_BODY_LITERALS:
        raise fail(f"a rule body of {len(node.body)} literals is not allowed: at most {MAX_BODY_LITERALS}")
    count = len(set(VARIABLE_RE.findall(STRINGS_RE.sub('""', text))))
    if count > MAX_RULE_VARIABLES:
        raise fail(f"a rule with {count} variables is not allowed: at most {MAX_RULE_VARIABLES}")


def check_rule(node: ast.AST, fail, out_of_range=None) -> tuple[str, str]:
    """Check head and body of one rule; return the head's step term (a law's: its put's step) and
    its kind: ``rule`` (executability), ``law`` (causal law) or ``rate`` (outcome probability).
    ``out_of_range`` makes the error of an integer beyond the bounds, reported first when the
    success rate is out of 0..100 (clingo's parser has wrapped such an integer around)."""
    head = node.head
    if head.ast_type != ast.ASTType.Literal:
        what = _REFUSED_NODES.get(head.ast_type, "this head")
        raise fail(f"{what} are not allowed: only {FORMS}")
    if head.sign != ast.Sign.NoSign:
        raise fail(f"a head cannot be negated with 'not': only {FORMS}")
    atom = head.atom
    if atom.ast_type == ast.ASTType.BooleanConstant:
        raise fail(f"integrity constraints are not allowed: write the rule as {_RULE_FORM}")
    if atom.ast_type != ast.ASTType.SymbolicAtom:
        raise fail(f"only {FORMS} are allowed")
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
    _check_arithmetic(head, fail, out_of_range)
    for literal in node.body:
        if literal.ast_type != ast.ASTType.Literal:
            what = _REFUSED_NODES.get(literal.ast_type, str(literal.ast_type))
            raise fail(f"{what} are not allowed in rule bodies")
        _check_terms(literal, fail)
        _check_arithmetic(literal, fail, out_of_range)
        body_atom = literal.atom
        if body_atom.ast_type == ast.ASTType.Comparison:
            continue
        if body_atom.ast_type != ast.ASTType.SymbolicAtom:
            what = _REFUSED_NODES.get(body_atom.ast_type, str(body_atom.ast_type))
            raise fail(f"{what} are not allowed in rule bodies")
        if law and is_occurs(body_atom.symbol):
            continue  # the law's put, checked by _check_law_head
        _check_body_atom(body_atom.symbol, fail)
        if law and body_atom.symbol.name == "holds":
            when = body_atom.symbol.arguments[1]
            if str(when) not in (str(step), "0"):
                raise fail(f"a causal law reads the state at its put's step {step} (or at 0), not at {when}: "
                           f"found {body_atom.symbol}")
    return str(step), kind


def is_occurs(symbol: ast.AST) -> bool:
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
            and lit.atom.ast_type == ast.ASTType.SymbolicAtom and is_occurs(lit.atom.symbol)]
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
    for current in walk(node):
        kind = current.ast_type
        if kind in _REFUSED_NODES:
            raise fail(f"{_REFUSED_NODES[kind]} are not allowed in vocabulary rules")
        if kind == ast.ASTType.Function and current.external:
            raise fail(f"external function calls (@{current.name}) are not allowed")


def _is_arithmetic(node: ast.AST) -> bool:
    """Whether ``node`` is an arithmetic operation (a minus before a function is classical negation,
    ``-occurs(...)``, or a negated symbol: no arithmetic)."""
    if node.ast_type == ast.ASTType.BinaryOperation:
        return True
    return node.ast_type == ast.ASTType.UnaryOperation and not (
        node.operator_type == ast.UnaryOperator.Minus and node.argument.ast_type == ast.ASTType.Function)


def _shown(term: ast.AST) -> str:
    text = str(term)
    return text if len(text) <= 60 else f"{text[:56]} ..."


def _check_arithmetic(node: ast.AST, fail, out_of_range=None) -> None:
    """Every arithmetic term below ``node`` (each largest one: ``I+1``, ``I-1-1``, not its parts) uses
    only ``+`` and ``-`` (binary or unary), holds at most one variable, and its integers add up, in
    absolute value, to at most ``MAX_RULE_INTEGER``. So no term's value strays further from a step
    than a written integer may, and no chain of equations (``J = I+I+I, K = J+J+J, ...``) multiplies
    its way past clingo's 32-bit range: each of the at most ``MAX_RULE_VARIABLES`` variables is a
    step (at most ``MAX_HORIZON``), a name, or bound by an equation to another variable moved by at
    most 2 x ``MAX_RULE_INTEGER`` (the integers of both sides), so no value exceeds 1000 + 15 x 2000.
    ``out_of_range`` makes the error of an integer beyond the bounds (clingo's parser has wrapped it
    around, so the sum would be wrong), reported instead of the sum's."""
    stack = [node]
    while stack:
        current = stack.pop()
        if _is_arithmetic(current):
            _check_arithmetic_term(current, fail, stack, out_of_range)
            continue
        stack.extend(children(current))


def _check_arithmetic_term(term: ast.AST, fail, outer: list[ast.AST], out_of_range=None) -> None:
    """Check one largest arithmetic term (see :func:`_check_arithmetic`); the functions inside it
    (``f(J+1)``) go onto ``outer``, whose arguments are terms of their own. Iterative: a term of
    ``1+1+...`` nests as deep as a rule is long."""
    variables = 0
    total = 0
    stack = [term]
    while stack:
        current = stack.pop()
        kind = current.ast_type
        if kind == ast.ASTType.BinaryOperation:
            if current.operator_type in _REFUSED_OPERATORS:
                raise fail(f"{_REFUSED_OPERATORS[current.operator_type]} is not allowed: {_ARITHMETIC}; "
                           f"found {_shown(current)}")
            stack.extend((current.left, current.right))
        elif _is_arithmetic(current):  # a unary operation
            if current.operator_type in _REFUSED_UNARY:
                raise fail(f"{_REFUSED_UNARY[current.operator_type]} is not allowed: {_ARITHMETIC}; "
                           f"found {_shown(current)}")
            stack.append(current.argument)
        elif kind == ast.ASTType.Variable:
            variables += 1
        elif kind == ast.ASTType.SymbolicTerm and current.symbol.type == clingo.SymbolType.Number:
            total += abs(current.symbol.number)
        else:
            outer.append(current)  # a function, -f(X), a name: no number of the term's own
    if variables > 1:
        raise fail(f"a term may add to or subtract from one variable only ({_ARITHMETIC}); found "
                   f"{_shown(term)}: compare the variables instead (I > J+2, not I-J > 2)")
    if total > MAX_RULE_INTEGER:
        if out_of_range is not None:
            raise out_of_range()
        raise fail(f"the integers of {_shown(term)} add up to {total} in absolute value: the integers of one "
                   f"term together lie in -{MAX_RULE_INTEGER}..{MAX_RULE_INTEGER}, as one integer does "
                   "(steps; no plan is longer)")


def check_safety(text: str, fail) -> None:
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
