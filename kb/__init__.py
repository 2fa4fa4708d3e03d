"""The knowledge base: the tabletop domain in ASP, solved with clingo (CONTRACT sections 2-2d, 6-6d).

Where things are:

* ``types``: blocks, states, actions, goals, rules (pure Python); ``errors``: the one-line ``InputError``;
* ``rules`` (parse and write rule text), ``rule_checks`` (its hostile-input checks), ``rule_kinds`` and
  ``rule_analysis`` (what kind a rule is, what the planner reads of it);
* ``knowledge_base.KnowledgeBase``: legal actions, ``forbids``, ``plan``, ``predict``, ``success_rate``;
  built on ``program`` (the ASP text), ``planner``, ``step_zero``, ``effects`` and ``solving`` (clingo);
* ``cells`` and ``transitions``: scoring rules against probed cells and transitions;
* ``features``: the relational features the relational learner keeps outcomes by;
* ``limits`` and ``bounds``: every bound of the KB; ``files``: atomic writes and output folders.

The names below load on first use (``from kb import KnowledgeBase``), so ``import kb.errors`` stays
free of clingo (``tabletop plan`` starts in well under a second).
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "KnowledgeBase": "kb.knowledge_base",
    "parse_rules": "kb.rules",
    "InputError": "kb.errors",
    "SolveTimeout": "kb.errors",
    "Action": "kb.types",
    "Block": "kb.types",
    "Goal": "kb.types",
    "Rule": "kb.types",
    "State": "kb.types",
}
__all__ = ["Action", "Block", "Goal", "InputError", "KnowledgeBase", "Rule", "SolveTimeout", "State", "parse_rules"]


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'kb' has no attribute {name!r}")
