"""The knowledge base's action mask of the Gymnasium surface (CONTRACT section 7).

``KbMask(scene, kb)`` builds one ``kb.knowledge_base.KnowledgeBase`` over the scene's
blocks with the scene's known rules (``[rules] known``) plus the rules given as ``kb``,
and answers, for a state, an int8 mask over ``scene.actions()``: 1 where the KB allows
the put (``KnowledgeBase.legal_actions``: the domain's executability conditions and
every rule, decided by clingo). The KB grounds its step-zero program once (on the first
state); a new state is then one propagation-only solve, and a state seen before is a cached
copy (figures: docs/performance.md).

``kb`` takes what ``tabletop plan --kb FILE`` takes, and the same parsing and
validation (``kb.rules``): a rule file (an ``os.PathLike``, or a ``str`` that is not rule
text), rule text, a ``kb.types.Rule``, or a list or tuple of these. A ``str`` is rule text
when it contains ``(`` (as every rule does) or a newline or ``:-``, or starts with ``#``
(:func:`is_rule_text`); any other ``str`` is a file's path, and one that names no file that
can be read (a missing one, a name with a NUL character, the empty name) raises the
``InputError`` ``tabletop plan --kb`` gives for it (``missing.lp: no such file``). Bad rules raise
``kb.errors.InputError`` naming the file (or ``kb=`` for rule text) and the line, as the
plan command reports them.

No MuJoCo here: only ``kb`` and numpy.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np

from kb.knowledge_base import KnowledgeBase
from kb.types import Rule, State

if TYPE_CHECKING:
    from tabletop.scenario import Scene

# What ``kb=`` accepts: a rule file, rule text, a Rule, or a list/tuple of them (None: nothing).
KbSource = str | os.PathLike | Rule | Iterable[str | os.PathLike | Rule] | None
TEXT_SOURCE = "kb="  # the source InputError names for rule text given as kb=
MASK_CACHE_SIZE = 65536  # masks kept by state (first in, first out), as the KB keeps its answers


def kb_rules(kb: KbSource) -> list[Rule]:
    """The rules ``kb`` names or holds, parsed and validated by ``kb.rules``."""
    return read_kb(kb)[0]


def is_rule_text(text: str) -> bool:
    """Whether a ``str`` given as ``kb`` is rule text rather than a file's path (see the module text):
    it contains ``(``, a newline or ``:-``, or starts with ``#``. A path rarely holds any of these,
    and rule text always does: every rule has an atom with arguments, and a text of comments,
    directives or several lines is text all the same (and refused as text, by its line, when bad)."""
    return "(" in text or "\n" in text or ":-" in text or text.startswith("#")


def read_kb(kb: KbSource) -> tuple[list[Rule], list[str]]:
    """The rules ``kb`` names or holds, and the known rules its rule files or text declare revised (a
    run's ``learned.lp`` header, ``kb.rules.revised_known``): the scene's known rules to leave out."""
    if kb is None:
        return [], []
    if isinstance(kb, Rule):
        return [kb], []
    if isinstance(kb, os.PathLike) or (isinstance(kb, str) and not is_rule_text(kb)):
        from kb.rules import read_kb_file

        return read_kb_file(os.fspath(kb))
    if isinstance(kb, str):
        from kb.rules import parse_rules, revised_known

        return parse_rules(kb, source=TEXT_SOURCE, origin=TEXT_SOURCE), revised_known(kb)
    if isinstance(kb, (list, tuple)):
        rules: list[Rule] = []
        revised: list[str] = []
        for item in kb:
            more, less = read_kb(item)
            rules += more
            revised += less
        return rules, revised
    raise TypeError(f"kb must be a rule file, rule text, a kb.types.Rule or a list of them, "
                    f"not {type(kb).__name__}")


class KbMask:
    """Which of ``scene.actions()`` the knowledge base allows in a state."""

    def __init__(self, scene: Scene, kb: KbSource = None) -> None:
        self.knowledge_base = KnowledgeBase(scene.blocks, scene.with_known_rules(*read_kb(kb)).known_rules)
        self.actions = tuple(scene.actions())
        self._index = {action: i for i, action in enumerate(self.actions)}
        self._masks: dict[State, np.ndarray] = {}  # by state: the KB's answer mapped to indices

    @property
    def rules(self) -> tuple[Rule, ...]:
        """The known rules and the ``kb=`` rules, duplicates dropped."""
        return self.knowledge_base.rules

    def __call__(self, state: State) -> np.ndarray:
        """The int8 mask over ``scene.actions()`` of the puts the KB allows in ``state`` (a fresh array)."""
        mask = self._masks.get(state)
        if mask is None:
            mask = np.zeros(len(self.actions), dtype=np.int8)
            for action in self.knowledge_base.legal_actions(state):
                mask[self._index[action]] = 1
            mask.flags.writeable = False
            if len(self._masks) >= MASK_CACHE_SIZE:
                del self._masks[next(iter(self._masks))]
            self._masks[state] = mask
        return mask.copy()
