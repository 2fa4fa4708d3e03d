"""What kind a rule is and what it says: an executability rule (CONTRACT section 2), a causal law
(section 2c) or an outcome probability (section 2d), and the parts of each.

Every function validates its rule first (:func:`kb.rules.rule_shape`, which may raise
``InputError``) and reads the rule's parts off clingo's AST of the checked text, each term and
literal as clingo prints it.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import cache

from clingo import ast

from kb.rule_checks import STRINGS_RE, VARIABLE_RE, is_occurs
from kb.rules import law_put, rule_nodes, rule_shape
from kb.types import Rule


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
    (node,) = rule_nodes(text)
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
    (law,) = rule_nodes(law_text)
    put = law_put(law)
    names = tuple(str(t) for t in (*put.arguments[0].arguments, put.arguments[1]))
    body = {str(lit) for lit in law.body if not (lit.atom.ast_type == ast.ASTType.SymbolicAtom
                                                 and is_occurs(lit.atom.symbol))}
    (rule,) = rule_nodes(rule_text)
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
    (node,) = rule_nodes(text)
    occurs = node.head.atom.symbol.argument
    terms = (*occurs.arguments[0].arguments, occurs.arguments[1])
    if not all(t.ast_type == ast.ASTType.Variable for t in terms) or len({str(t) for t in terms}) < 3:
        return None
    x, y, i = (str(t) for t in terms)
    return x, y, i, tuple(str(lit) for lit in node.body)


def variables_of(rule: Rule) -> frozenset[str]:
    """The variable names of a rule (its text outside strings)."""
    return frozenset(VARIABLE_RE.findall(STRINGS_RE.sub('""', rule_shape(rule).text)))
