"""How the relational learner explores: epsilon-greedy, or focused on the failures the KB must explain.

``epsilon``: with probability epsilon a legal put chosen uniformly (the paper's scheme).

``focused`` (after Lamanna et al. 2021, OLAM, and Lang, Toussaint & Kersting 2012): every
put observed to fail has *explanations* (``OutcomeModel.explanations``), the shortest
conjunctions of rule literals that describe it and no put observed to succeed, i.e. the
rules induction could learn from it. An untried put that some explanations of a failure
describe and others do not is *informative*: its outcome refutes some of them. When it
explores, the focused learner picks among the legal puts that split the most
explanations, and falls back to a uniform choice when none is legal in the state. Before
any failure it explores as epsilon does.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from kb.features import PutFeatures
from learner.config import EXPLORATIONS
from learner.outcomes import OutcomeModel

BEST_CACHE = 1000  # features lists whose most informative puts are kept at once (one model version)


class Explorer:
    """Chooses the exploratory put; ``focused`` scores puts by the explanations they tell apart."""

    def __init__(self, mode: str, model: OutcomeModel) -> None:
        if mode not in EXPLORATIONS:
            raise ValueError(f"exploration must be one of {', '.join(EXPLORATIONS)}, not {mode!r}")
        self.mode = mode
        self.model = model
        self._version = -1
        self._scores: dict[frozenset, int] = {}
        self._best_cache: dict[int, tuple] = {}  # id(features) -> (features, best), for one model version
        self._best_version = -1

    def score(self, features: PutFeatures) -> int:
        """How informative an untried put onto a block is about the explanations of observed failures.

        A put that some explanations of a failure describe and others do not tells them apart;
        the fewer describe it, the likelier it succeeds (and refutes those), so it scores
        2 x the explanations that do not describe it. A put that all of an unconfirmed set
        describe scores 1 (it confirms them); one a confirmed set describes is certified to fail
        and needs no trial.
        """
        if features.target is None or self.model.evidence(features) is not None:
            return 0
        lits = self.model.literals(features)
        if self._version != self.model.version:
            self._version, self._scores = self.model.version, {}
        if lits not in self._scores:
            self._scores[lits] = self._score(lits)
        return self._scores[lits]

    def _score(self, lits: frozenset) -> int:
        score = 0
        for explained, _role, confirmed in self.model.explanations().values():
            covering = sum(e <= lits for e in explained)
            if 0 < covering < len(explained):
                score += 2 * (len(explained) - covering)  # splits them, and likely succeeds
            elif covering and not confirmed:
                score += 1  # confirms them (or refutes all at once)
        return score

    def _best(self, features: Sequence[PutFeatures]) -> np.ndarray | None:
        """Focused: the indices of the most informative puts (None: none is informative, or epsilon).
        Kept per features list (the learner describes a state's puts once) until the model changes."""
        if self.mode != "focused":
            return None
        if self._best_version != self.model.version:  # new evidence: every cached answer is stale
            self._best_cache.clear()
            self._best_version = self.model.version
        cached = self._best_cache.get(id(features))
        if cached is not None and cached[0] is features:
            return cached[1]
        scores = [self.score(f) for f in features]
        top = max(scores, default=0)
        best = np.flatnonzero(np.array(scores) == top) if top > 0 else None
        if len(self._best_cache) >= BEST_CACHE:
            self._best_cache.clear()
        self._best_cache[id(features)] = (features, best)  # the list kept: its id stays its own
        return best

    def explore(self, features: Sequence[PutFeatures], rng: np.random.Generator) -> int:
        """The index of the exploratory choice among the legal puts described by ``features``."""
        best = self._best(features)
        if best is not None:
            return int(best[int(rng.integers(len(best)))])
        return int(rng.integers(len(features)))

    def distribution(self, features: Sequence[PutFeatures]) -> np.ndarray:
        """The distribution ``explore`` draws from, for a combiner to weigh (``epsilon_greedy``'s ``explore``)."""
        best = self._best(features)
        p = np.zeros(len(features))
        if best is None:
            p[:] = 1.0 / len(features)
        else:
            p[best] = 1.0 / len(best)
        return p
