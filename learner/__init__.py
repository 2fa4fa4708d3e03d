"""The learner: Q-learning over the actions the KB allows, Algorithm 1, rule induction, the closed loop.

Where things are:

* ``loop.ClosedLoop``: the paper's loop (plan, execute, learn, induce rules, revise the KB, replan);
  ``config.LearningConfig``: its parameters (the scenario's ``[learning]`` table);
* ``qlearning`` (the tabular learner over concrete states, the paper's) and ``relational`` (values and
  outcomes kept by the KB's relational features, the default), with ``exploration`` and ``transitions``
  (where a put's outcome comes from: MuJoCo or the transition memory, ``memory``);
* ``utility``: Algorithm 1's table of relative utilities; ``evidence``, ``outcomes`` and ``induction``:
  from physics outcomes to general ASP rules; ``refutation`` and ``rule_trials``: rules tried before the
  KB adopts them; ``revision``: known rules held to physics; ``causal``: causal laws;
* ``success_rates``, ``rate_tree``, ``posterior``, ``uncertainty``, ``survey``, ``monitoring``: uncertain
  outcomes (CONTRACT 2d);
* ``protocol`` and ``plugin_checks``: what a plug-in environment, trainer or learner must offer.

The names below load on first use (``from learner import ClosedLoop``).
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "ClosedLoop": "learner.loop",
    "LoopResult": "learner.loop",
    "LearningConfig": "learner.config",
    "learning_config": "learner.config",
    "learn_policy": "learner.qlearning",
    "learn_relational": "learner.relational",
    "BudgetSpent": "learner.transitions",
}
__all__ = ["BudgetSpent", "ClosedLoop", "LearningConfig", "LoopResult", "learn_policy", "learn_relational", "learning_config"]


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'learner' has no attribute {name!r}")
