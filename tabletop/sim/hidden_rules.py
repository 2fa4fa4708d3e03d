"""The hidden-rule judge: does a scene's hidden rule forbid this put? Never exposed to the robot.

The simulator decides the outcome of a put by physics alone, except where a
scenario's hidden rules forbid it: then the scripted put lets go off-centre and
the block falls (``put.ScriptedPut``). The verdict is the knowledge base's
``rules_forbid`` over the hidden rules alone, so a hidden rule means exactly
what the same rule would mean if the robot learned it; physics decides
everything else. Nothing on the robot-facing side (observations, outcomes)
mentions the verdict.
"""

from __future__ import annotations

from collections.abc import Sequence

from kb.types import Action, Block, Rule, State


class HiddenRules:
    """The verdict of ``rules`` on puts among ``blocks``.

    The knowledge base (clingo) is built on the first question and only when there are
    rules: most scenes have none, and their puts should not pay for grounding.
    """

    def __init__(self, blocks: Sequence[Block], rules: Sequence[Rule]) -> None:
        self._blocks = tuple(blocks)
        self._rules = list(rules)
        self._kb = None

    def forbid(self, action: Action, state: State) -> bool:
        """Do the rules forbid ``action`` in ``state``? States come from perception, which keeps
        them in the vocabulary (one block per carrier), so the knowledge base accepts them."""
        if not self._rules:
            return False
        if self._kb is None:
            from kb.knowledge_base import KnowledgeBase
            self._kb = KnowledgeBase(self._blocks, self._rules)
        return bool(self._kb.rules_forbid(action, state))
