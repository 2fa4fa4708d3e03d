"""What a checked rule's clingo AST says for the planner, which ``kb.rules.RuleShape`` records, and the
AST walks the rule checks share.

:func:`state_independent` (the body reads no fluent and the step only in ``step/1``),
:func:`reads_step` (the rule may judge a put differently at another step of one state),
:func:`reads_start` (the body reads the start state, ``holds(F,0)``) and :func:`waiting_steps`
(how many waiting steps a rule may call for). The rules are those :mod:`kb.rule_checks` passed.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterator

import clingo
from clingo import ast


def walk(node: ast.AST) -> Iterator[ast.AST]:
    """Every node of a clingo AST below ``node`` (itself included), depth first."""
    stack = [node]
    while stack:
        current = stack.pop()
        yield current
        stack.extend(children(current))


def children(node: ast.AST) -> list[ast.AST]:
    """The nodes right below ``node`` of a clingo AST (a child key holds a node, a list of them, or None)."""
    out: list[ast.AST] = []
    for key in node.child_keys:
        child = getattr(node, key)
        if isinstance(child, ast.AST):
            out.append(child)
        elif child is not None:
            out.extend(c for c in child if isinstance(c, ast.AST))
    return out


def variable_names(node: ast.AST) -> set[str]:
    return {n.name for n in walk(node) if n.ast_type == ast.ASTType.Variable}


def state_independent(node: ast.AST, step_term: str) -> bool:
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
        if step_term in variable_names(atom):
            return False
    return True


def reads_step(node: ast.AST, step_term: str) -> bool:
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
            if any(step_term in variable_names(a) for a in others):
                return True
            if str(step) == step_term or (atom.symbol.name == "holds" and str(step) == "0"):
                continue
            return True
        if step_term in variable_names(atom):
            return True
    return False


def reads_start(node: ast.AST) -> bool:
    """Whether the body reads the plan's start state, ``holds(F,0)``: then the rule judges a put by where
    the plan began, not only by the state it is in (``reads_step`` does not count it as reading the step)."""
    return any(literal.atom.ast_type == ast.ASTType.SymbolicAtom and literal.atom.symbol.name == "holds"
               and str(literal.atom.symbol.arguments[-1]) == "0" for literal in node.body)


def waiting_steps(node: ast.AST, step_term: str) -> int:
    """The waiting steps a rule may call for: how far into a plan it may still judge a put differently.

    A comparison of the step with integers alone (``I < 8``, ``-I > -8``, ``I+2 > 5``) keeps its truth
    from the first step after the one where its sides meet (``I <= 8`` changes at 9, ``I < 8`` at 8:
    9 serves both), so it asks for that many steps; none when they meet before step 0 (``I > -1000``
    holds at every step). Any other integer of the body, an offset such as
    ``holds(F,I-1)`` or one in a comparison of other variables (``I > J+2``), counts by its absolute
    value, the bound's rule of thumb for rules that read the state."""
    waits = 0
    for literal in node.body:
        atom = literal.atom
        if atom.ast_type == ast.ASTType.Comparison:
            meets = _meeting_step(atom, step_term)
            if meets is not None:
                waits = max(waits, meets)
                continue
        waits = max(waits, max(_integers(atom), default=0))
    return waits


def _integers(node: ast.AST) -> Iterator[int]:
    for current in walk(node):
        if current.ast_type == ast.ASTType.SymbolicTerm and current.symbol.type == clingo.SymbolType.Number:
            yield abs(current.symbol.number)


def _meeting_step(comparison: ast.AST, step_term: str) -> int | None:
    """The step from which a comparison of ``step_term`` with integers keeps its truth, at most one
    late (``I < 8`` and ``I <= 8``: 9; ``I > -1000``: 0), or None when a side holds another variable
    or no linear sum of the step."""
    sides = [_linear(comparison.term, step_term)] + [_linear(g.term, step_term) for g in comparison.guards]
    if any(side is None for side in sides):
        return None
    meets = 0
    for (a1, b1), (a2, b2) in itertools.pairwise(sides):
        if a1 != a2:  # the sides meet at I = (b2 - b1) / (a1 - a2); from the next whole step on, no change
            meets = max(meets, (b2 - b1) // (a1 - a2) + 1)
    return meets


def _linear(term: ast.AST, step_term: str) -> tuple[int, int] | None:
    """``(a, b)`` with ``term`` = a * step + b, for sums and differences of the step and integers."""
    kind = term.ast_type
    if kind == ast.ASTType.SymbolicTerm and term.symbol.type == clingo.SymbolType.Number:
        return 0, term.symbol.number
    if kind == ast.ASTType.Variable:
        return (1, 0) if term.name == step_term else None
    if kind == ast.ASTType.UnaryOperation and term.operator_type == ast.UnaryOperator.Minus:
        inner = _linear(term.argument, step_term)
        return None if inner is None else (-inner[0], -inner[1])
    if kind == ast.ASTType.BinaryOperation and term.operator_type in (ast.BinaryOperator.Plus,
                                                                       ast.BinaryOperator.Minus):
        left, right = _linear(term.left, step_term), _linear(term.right, step_term)
        if left is None or right is None:
            return None
        sign = 1 if term.operator_type == ast.BinaryOperator.Plus else -1
        return left[0] + sign * right[0], left[1] + sign * right[1]
    return None
