"""Outcome probabilities from physics trials (CONTRACT section 2d): how often a put succeeds.

Executability rules say that a put fails; some puts physics makes succeed only sometimes (a block
on a small cylinder, a ball on a square: contact noise, jitter). ``learn_success_rates`` turns
per-cell trials into rules ``p_success(put(X,Y),P,I) :- body.`` (P in whole percent), which the
knowledge base plans with (``KnowledgeBase.plan``: the most reliable plan within a slack):

1. *Which cells are uncertain.* A cell's successes ``s`` and failures ``f`` give the posterior
   ``Beta(1+s, 1+f)`` (a uniform prior). A cell is uncertain when it has at least ``min_trials``
   trials and the posterior's central ``level`` interval (default 90 %: the 5 % and 95 %
   quantiles) lies strictly between ``low`` and ``high`` (default 0.1 and 0.9): physics shows
   neither a put that (nearly) always works nor one that (nearly) always fails. (Beta quantiles
   with integer parameters are binomial tails: ``I_x(a,b) = P(Binomial(a+b-1, x) >= a)``, exact,
   no scipy.)
2. *Groups.* Uncertain cells are grouped by their posterior mean rounded to ``bucket`` percent
   (default 10: 40 % is 35..45 %), lowest first.
3. *Generalisation.* Each group is covered by the most general conjunctions of the rule language
   (``learner.induction.induce``: attributes of X and Y, their relations and, with ``state``, where
   Y stands) that cover no cell of a *clearly different* rate: an observed cell whose own posterior
   interval excludes the group's rate (a cell with few trials blocks nothing; a cell that always
   succeeded, or always failed, with enough trials blocks every group). Greedy as induction is:
   the conjunction covering most of the group's cells first, fewer literals first.
4. *The rate of a rule* is the pooled posterior mean of every observed cell its body covers (they
   are all consistent with the group's rate), in whole percent; its ``%`` comments give the group,
   the evidence (cells, trials, successes, the posterior mean and interval) and the cells covered.

5. *Forbidden puts are no evidence of a rate.* The trials of a cell that an executability rule
   forbids (``forbidden``; the loop passes its learned rules) are left out: the knowledge base never
   plans such a put, so it has no success rate to learn, and its failures would otherwise pool with
   a general rate's cells and pull the rate down. (On ``noisy-towers`` seed 1, "a large block moved:
   54" pooled the scene's half-reliable put with the large blocks put on triangles.)

Puts onto the table are left out (the rule language speaks of puts onto a block). With ``state``
false the cells' contexts are pooled: a cell is the moved block's and the target's attributes.

Inputs, from either learner (adapters below, as ``learner.causal``'s): ``trials_from_model`` reads
the relational learner's ``OutcomeModel`` (per abstract transition: the put's attributes and where
its target stood), ``trials_from_memory`` the tabular ``TransitionMemory`` (per concrete put, pooled
by cell). The relational learner stops repeating a transition after ``verify_trials`` trials
(default 3), fewer than an uncertain cell needs (4 or more): pooling over contexts (``state`` false)
or more verification trials of disagreeing transitions give the evidence.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

from kb.errors import InputError
from kb.rules import parse_rules
from kb.types import Cell, Rule
from learner.evidence import memory_cells
from learner.induction import Induced, Literal, cell_labels, induce, rule_body
from learner.memory import TransitionMemory
from learner.outcomes import OutcomeModel, cell_of
from learner.posterior import (
    HIGH,
    LEVEL,
    LOW,
    MIN_TRIALS,
    Posterior,
    beta_cdf,
    beta_quantile,
    posterior,
    uncertain,
)

__all__ = ["BUCKET", "HIGH", "LEVEL", "LOW", "MIN_TRIALS", "Posterior", "Trials", "beta_cdf", "beta_quantile",
           "learn_success_rates", "pooled", "posterior", "trials_from_memory", "trials_from_model", "uncertain"]

BUCKET = 10


@dataclass(frozen=True)
class Trials:
    """Physics trials of one cell (``kb.types.Cell``: the put's attributes and where its target stood)."""

    cell: Cell
    successes: int
    failures: int

    @property
    def count(self) -> int:
        return self.successes + self.failures


# --- adapters -----------------------------------------------------------------------------------


def trials_from_model(model: OutcomeModel) -> list[Trials]:
    """The relational learner's trials: per abstract transition onto a block, its cell with where the
    target stood (``learner.outcomes.cell_of``), pooled by cell."""
    counts: dict[Cell, list[int]] = {}
    for features, evidence in model.items():
        if features.target is None or evidence.count == 0:
            continue
        tally = counts.setdefault(cell_of(features, True), [0, 0])
        tally[0] += evidence.successes
        tally[1] += evidence.failures
    return [Trials(cell, s, f) for cell, (s, f) in counts.items()]


def trials_from_memory(memory: TransitionMemory) -> list[Trials]:
    """The tabular learner's trials: every concrete put onto a block, pooled by cell with where the
    target stood (``learner.evidence.memory_cells``)."""
    successes, failures = memory_cells(memory, context=True)
    return [Trials(cell, successes.get(cell, 0), failures.get(cell, 0))
            for cell in {*successes, *failures} if successes.get(cell, 0) + failures.get(cell, 0) > 0]


# --- learning -----------------------------------------------------------------------------------


def pooled(trials: Iterable[Trials], *, state: bool = True) -> dict[Cell, tuple[int, int]]:
    """(successes, failures) per cell onto a block; with ``state`` false, cells without their context."""
    counts: dict[Cell, list[int]] = {}
    for t in trials:
        if t.cell.target is None or t.count <= 0:
            continue
        cell = t.cell if state else Cell(t.cell.moved, t.cell.target)
        tally = counts.setdefault(cell, [0, 0])
        tally[0] += t.successes
        tally[1] += t.failures
    return {cell: (s, f) for cell, (s, f) in counts.items()}


def learn_success_rates(trials: Iterable[Trials], *, min_trials: int = MIN_TRIALS, level: float = LEVEL,
                        low: float = LOW, high: float = HIGH, bucket: int = BUCKET, max_literals: int = 3,
                        state: bool = True, forbidden: Callable[[Cell], bool] | None = None) -> list[Rule]:
    """The outcome probabilities (``Rule``, origin ``learned``) that the trials show, lowest rate first
    (see the module docstring). ``forbidden`` tells the cells whose put an executability rule forbids:
    their trials are left out (see the module docstring, 5)."""
    if forbidden is not None:
        trials = [t for t in trials if not forbidden(t.cell)]
    counts = pooled(trials, state=state)
    posteriors = {cell: posterior(s, f, level) for cell, (s, f) in sorted(counts.items(), key=lambda i: i[0].sort_key())}
    bucket = max(1, int(bucket))
    groups: dict[int, list[Cell]] = {}
    for cell, p in posteriors.items():
        if uncertain(p, min_trials=min_trials, low=low, high=high):
            groups.setdefault(round(100 * p.mean / bucket) * bucket, []).append(cell)
    rules: list[Rule] = []
    seen: set[str] = set()
    for rate in sorted(groups):
        members = groups[rate]
        mine = set(members)
        blockers = [c for c, p in posteriors.items() if c not in mine and not p.contains(rate / 100)]
        # ties: the conjunction that explains more observed failures (the members' trials count whole)
        weight = {c: p.failures for c, p in posteriors.items() if p.failures}
        weight.update({c: posteriors[c].trials for c in members})
        for induced in _consistent_cover(members, blockers, weight, rate / 100, posteriors, level,
                                         max_literals=max_literals, state=state):
            rule = _rule(induced, rate, posteriors, level)
            if rule is not None and rule.text not in seen:
                seen.add(rule.text)
                rules.append(rule)
    return rules


def _consistent_cover(members: list[Cell], blockers: list[Cell], weight: Mapping[Cell, int], rate: float,
                      posteriors: Mapping[Cell, Posterior], level: float, *, max_literals: int, state: bool
                      ) -> list[Induced]:
    """``induce``'s cover of a group, each conjunction also consistent *jointly*: the pooled trials of
    every observed cell it covers must not exclude the group's rate. Cells with few trials each block
    nothing alone, but twenty cells that always succeeded do together: while a conjunction's pooled
    posterior excludes the rate, the covered cells furthest from the rate become blockers (until the
    rest is consistent) and the group is covered again."""
    mine = set(members)
    blockers = list(blockers)
    while True:
        cover = induce(members, blockers, {}, weight, max_literals=max_literals,
                       blocked_by="cell of a clearly different rate", state=state)
        added = []
        for induced in cover:
            covered = [c for c in posteriors if induced.covers(c)]
            others = sorted((c for c in covered if c not in mine), key=lambda c: -abs(posteriors[c].mean - rate))
            s = sum(posteriors[c].successes for c in covered)
            f = sum(posteriors[c].failures for c in covered)
            for cell in others:
                if posterior(s, f, level).contains(rate):
                    break
                added.append(cell)
                s -= posteriors[cell].successes
                f -= posteriors[cell].failures
        if not added:
            return cover
        blockers.extend(c for c in dict.fromkeys(added) if c not in blockers)


def _rule(induced: Induced, group: int, posteriors: Mapping[Cell, Posterior], level: float) -> Rule | None:
    covered = [c for c in posteriors if induced.covers(c)]
    s = sum(posteriors[c].successes for c in covered)
    f = sum(posteriors[c].failures for c in covered)
    together = posterior(s, f, level)
    evidence = (f"group {group} %: {cells_text(len(induced.covered), 'uncertain cell')}; evidence over the "
                f"{cells_text(len(covered), 'observed cell')} covered: {together.describe()} ({round(100 * level)} "
                "%, Beta(1+s,1+f)); covers no cell of a clearly different rate")
    return rate_rule(induced.literals, min(100, max(0, round(100 * together.mean))), covered, evidence)


def rate_rule(literals: Sequence[Literal], rate: int, covered: Sequence[Cell], evidence: str) -> Rule | None:
    """``p_success(put(X,Y),rate,I) :- body.`` over ``literals`` (origin ``learned``), validated as any
    rule file's rules (None if refused), with its comments: what it says, ``evidence``, the cells it
    covers."""
    text = f"p_success(put(X,Y),{rate},I) :- {', '.join(rule_body(literals))}."
    try:
        (parsed,) = parse_rules(text, source="learned", origin="learned")
    except InputError:
        return None
    comments = (f"success rate {rate} %: {' and '.join(lit.describe() for lit in literals)}", evidence,
                f"covers: {cell_labels(covered)}")
    return Rule(parsed.text, origin="learned", comments=comments)


def cells_text(n: int, what: str) -> str:
    """``1 cell`` / ``2 cells``: ``n`` of ``what``, plural when not one."""
    return f"{n} {what}{'s' if n != 1 else ''}"
