"""Execution monitoring (issue 16): what the robot does after a put fails in the middle of a plan.

A failure the knowledge base expected (the put's success rate, CONTRACT 2d, is under 100 %) is met
by replanning from the state physics left; a failure of a put the KB was sure of means the KB is
wrong, and the closed loop learns instead (``learner.loop.ClosedLoop._execute``). One function, so
the loop and ``benchmarks/bench_noise.py`` monitor alike.
"""

from __future__ import annotations

from kb.errors import SolveTimeout
from kb.knowledge_base import KnowledgeBase
from kb.types import Action, Goal, State


def replan_after_failure(kb: KnowledgeBase, state: State, action: Action, after: State, goal: Goal
                         ) -> tuple[list[Action] | None, str | None]:
    """After ``action`` failed in ``state`` and left ``after``: (the KB's plan from ``after``, None) when
    the KB expected the failure and a plan goes on from there; (None, None) when it did not expect it or
    no plan exists; (None, the reason) after a solver timeout or a state outside the vocabulary."""
    try:
        if kb.success_rate(state, action) >= 100:
            return None, None
        result = kb.plan(after, goal)
    except (SolveTimeout, ValueError) as exc:
        return None, f"replan after {action}: {exc}"
    return (list(result.actions), None) if result.reachable else (None, None)
