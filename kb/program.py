"""ASP program text for the knowledge base: scene facts, encodings, and the rules part.

Everything here is plain text (``kb.rules`` and ``clingo.ast``, slow to import, are loaded
only for scenes with rules: docs/performance.md); the clingo ``Control`` objects that ground it
live in the knowledge base's programs (``kb.step_zero``, ``kb.planner``, ``kb.effects``) and
``kb.cells``. Rules are rewritten into a program part ``rules(kb_t)`` so that clingo's incremental grounding instantiates them once per
time step: the head ``-occurs(put(X,Y),I)`` becomes ``kb_ruled_out(put(X,Y),I)``
with ``I = kb_t`` added to the body, and ``-occurs`` follows from ``kb_ruled_out``.
The separate head predicate lets the knowledge base tell what the rules forbid
apart from what the domain's executability conditions forbid.

Causal laws (CONTRACT section 2c) go to their own part ``laws(kb_t)``: the head
``holds(on(X,L),I+1)`` becomes ``kb_effect(X,L,kb_t)`` with ``I = kb_t-1`` added to
the body, so a law is instantiated with the put it speaks of (``occurs(_,kb_t-1)``,
ground in the planner's ``step(kb_t)``); ``domain.lp`` turns ``kb_effect`` into the
outcome, overriding the intended effect.

Outcome probabilities (CONTRACT section 2d) go to part ``rates(kb_t)``: the head
``p_success(put(X,Y),P,I)`` becomes ``kb_rate(put(X,Y),P,kb_t)`` with ``I = kb_t``;
``reliability.lp`` takes the lowest rate of each put and weighs the planned ones.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from functools import cache

from kb.types import Block, Rule

STEP_PARAM = "kb_t"
ENCODINGS = ("domain", "sizes", "planning", "legal", "prune", "goal_prune", "symmetry", "predict", "reliability")
# Package data beside this module. A plain path, not importlib.resources: that module pulls in
# zipfile and tempfile, a start-up cost of every `tabletop plan` (the package is always
# installed as files: a wheel, or an editable install). os.path, not pathlib, for the same
# reason: pathlib brings urllib.parse and ipaddress. Measured: docs/performance.md.
_ENCODINGS_DIR = os.path.join(os.path.dirname(__file__), "encodings")


@cache
def encoding(name: str) -> str:
    """The text of ``kb/encodings/<name>.lp`` (shipped as package data)."""
    if name not in ENCODINGS:
        raise KeyError(name)
    with open(os.path.join(_ENCODINGS_DIR, f"{name}.lp"), encoding="utf-8") as file:
        return file.read()


def scene_facts(blocks: Iterable[Block]) -> str:
    """``block/1`` and the statics of every block, as facts of part ``base``."""
    lines = ["#program base."]
    for b in blocks:
        lines.append(f"block({b.name}). block_color({b.name},{b.color}). "
                     f"block_shape({b.name},{b.shape}). block_size({b.name},{b.size}).")
    return "\n".join(lines) + "\n"


def validated(rules: Iterable[Rule]) -> tuple[Rule, ...]:
    """``kb.rules.validate_rules``, imported only when there are rules: it and clingo.ast are a
    start-up cost of ``tabletop plan`` (measured: docs/performance.md)."""
    rules = tuple(rules)
    if not rules:
        return ()
    from kb.rules import validate_rules

    return validate_rules(rules)


def rules_part(rules: Iterable[Rule]) -> str:
    """The program part ``rules(kb_t)``: every executability rule, instantiated for the step ``kb_t``
    only (causal laws and outcome probabilities are left out: ``laws_part``, ``rates_part``)."""
    lines = [f"#program rules({STEP_PARAM}).",
             f"-occurs(A,{STEP_PARAM}) :- kb_ruled_out(A,{STEP_PARAM})."]
    for rule in rules:
        if not rule.is_law and not rule.is_p_success:
            lines.append(_rewrite(rule))
    return "\n".join(lines) + "\n"


def rates_part(rules: Iterable[Rule]) -> str:
    """The program part ``rates(kb_t)``: every outcome probability, deriving ``kb_rate(put(X,Y),P,kb_t)``
    for the puts at step ``kb_t`` (the other rules are left out)."""
    lines = [f"#program rates({STEP_PARAM})."]
    for rule in rules:
        if rule.is_p_success:
            lines.append(_rewrite(rule))
    return "\n".join(lines) + "\n"


def laws_part(rules: Iterable[Rule]) -> str:
    """The program part ``laws(kb_t)``: every causal law, deriving ``kb_effect(X,L,kb_t)`` from the put
    at ``kb_t-1`` (executability rules are left out: ``rules_part``)."""
    lines = [f"#program laws({STEP_PARAM})."]
    for rule in rules:
        if rule.is_law:
            lines.append(_rewrite(rule))
    return "\n".join(lines) + "\n"


@cache
def _rewrite_text(text: str) -> str:
    from clingo import ast

    statements: list[ast.AST] = []
    ast.parse_string(text, statements.append)
    (node,) = [s for s in statements if s.ast_type == ast.ASTType.Rule]
    head = node.head.atom.symbol
    if head.ast_type == ast.ASTType.Function and head.name == "p_success":  # p_success(put(X,Y),P,I) :- ...
        action, rate, step = head.arguments
        body = [str(literal) for literal in node.body] + [f"{step} = {STEP_PARAM}"]
        return f"kb_rate({action},{rate},{STEP_PARAM}) :- {'; '.join(body)}."
    if head.ast_type == ast.ASTType.Function:  # a causal law: holds(on(X,L),I+1) :- occurs(put(X,Y),I), ...
        moved, where = head.arguments[0].arguments
        step = head.arguments[1].left
        body = [str(literal) for literal in node.body] + [f"{step} = {STEP_PARAM}-1"]
        return f"kb_effect({moved},{where},{STEP_PARAM}) :- {'; '.join(body)}."
    occurs = head.argument
    action, step = occurs.arguments
    body = [str(literal) for literal in node.body] + [f"{step} = {STEP_PARAM}"]
    return f"kb_ruled_out({action},{step}) :- {'; '.join(body)}."


def _rewrite(rule: Rule) -> str:
    from kb.rules import rule_shape

    rule_shape(rule)  # validated before any text reaches clingo
    return _rewrite_text(rule.text)


def rules_read_step(rules: Iterable[Rule]) -> bool:
    """True when some rule may judge a put differently at two steps of one state (plans may wait)."""
    rules = tuple(rules)
    if not rules:
        return False
    from kb.rules import rule_shape

    return any(rule_shape(rule).reads_step for rule in rules)


def rules_read_start(rules: Iterable[Rule]) -> bool:
    """True when some rule reads the plan's start state (``holds(F,0)``): a put is then judged by where
    the plan began as well as by the state it is in."""
    from kb.rules import rule_shape

    return any(rule_shape(rule).reads_start for rule in rules)


def rules_waiting_steps(rules: Iterable[Rule]) -> int:
    """The most waiting steps a rule may call for in a plan (``RuleShape.waits``; 0 without rules)."""
    rules = tuple(rules)
    if not rules:
        return 0
    from kb.rules import rule_shape

    return max(rule_shape(rule).waits for rule in rules)


def rules_state_independent(rules: Iterable[Rule]) -> bool:
    """True when every rule forbids the same puts in every state and at every step."""
    rules = tuple(rules)
    if not rules:
        return True
    from kb.rules import rule_shape

    return all(rule_shape(rule).state_independent for rule in rules)
