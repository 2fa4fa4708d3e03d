"""The knowledge base's planner: one incremental planning program per ``plan`` call, and its bounds.

``Planner`` grows the program by clingo's incremental grounding (``step(t)``/``check(t)`` with
``#external query(t)``) from the start state and the goal given as facts, and looks for the
shortest plan horizon by horizon; with outcome probabilities, for the most reliable one within the
slack (``reliability.lp``, weighted by ``rate_weight``). ``default_bound`` is the horizon a plan
call looks to by default, ``_interchangeable`` the blocks ``symmetry.lp`` takes in name order, and
``too_large_to_ground`` / ``check_grounding`` refuse rules whose grounding over that horizon would
exceed ``kb.limits.MAX_GROUND_INSTANCES``. ``kb.knowledge_base.KnowledgeBase.plan`` says what a
plan call answers.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Sequence

import clingo

from kb.bounds import moves_lower_bound
from kb.errors import InputError, SolveTimeout
from kb.limits import MAX_GROUND_INSTANCES, MAX_HORIZON
from kb.program import (
    encoding,
    laws_part,
    rates_part,
    rules_part,
    rules_state_independent,
    rules_waiting_steps,
    scene_facts,
)
from kb.solving import CLINGO_ARGS, solve_within
from kb.types import TABLE, Action, Block, Rule, State

# The weight of a planned put of success rate P (0 < P < 100), in thousandths of -ln(P/100).
RATE_SCALE = 1000

# A plan a planner's model holds: its puts by step, and the success rate of each step's put that an
# outcome probability speaks of (CONTRACT section 2d; the others succeed with 100).
_Found = tuple[tuple[tuple[int, Action], ...], dict[int, int]]


class Planner:
    """The incremental planning program for one start state and one goal, given as facts.

    With outcome probabilities (``rates``), the shortest horizon ``s`` is found as without them (the
    weak constraints of ``reliability.lp`` are ground but ignored: ``opt-mode=ignore``); then horizon
    ``s`` is optimised, and the horizons up to ``s + slack`` after it: each of them when pruning is on
    (a pruned horizon holds only plans that put at every step), else ``s + slack`` alone (its plans may
    wait, so it holds every shorter plan; the fewest puts break ties there). Each optimisation is
    bounded by the best plan so far (only better plans are looked for) and by a conflict budget. The
    best plan wins: fewest puts of rate 0, then the lowest summed weight, then the fewest puts.
    ``probability`` is its product of success rates, ``proven`` whether every optimisation ended.
    """

    def __init__(self, blocks: tuple[Block, ...], rules: tuple[Rule, ...], state: State,
                 relations: tuple[tuple[str, str], ...], one_tower: bool, *, prune: bool,
                 fewest_puts: bool = False, laws: tuple[Rule, ...] = (), rates: tuple[Rule, ...] = (),
                 slack: int = 0, conflicts: int | None = None) -> None:
        self._n = len(blocks)
        # stack_all: interchangeable blocks stand in name order in the final tower (symmetry.lp); when
        # every block is one of them, that is the one tower to build, bottom to top in name order.
        pairs = _interchangeable(blocks, rules + laws + rates, state) if one_tower else []
        if len(pairs) == len(blocks) - 1 and len({b for pair in pairs for b in pair}) == len(blocks):
            chain = [pairs[0][0], *(b for _, b in pairs)]
            relations, one_tower, pairs = tuple(zip(chain, [TABLE, *chain[:-1]])), False, []
        self._state, self._relations, self._one_tower = state, relations, one_tower
        self._prune = prune
        self._fewest_puts = fewest_puts
        self._goal_prune = not rules and not laws and not rates
        self._laws = bool(laws)
        self._rates = bool(rates)
        self._slack = slack
        self._conflicts = conflicts
        self._minimal = bool(rates) and (fewest_puts or not prune)  # minimal_puts ground
        self.probability: float | None = None
        self.proven = True  # whether the plan is proven the most reliable (with rates)
        self._bound: int | None = None  # the last part better(k,...) ground
        self._symmetry = bool(pairs)
        text = [scene_facts(blocks), encoding("domain"), encoding("sizes"), encoding("planning"), rules_part(rules)]
        if laws:
            text.append(laws_part(laws))
        if rates:
            from kb.rule_kinds import rate_of

            text += [encoding("reliability"), rates_part(rates), "#program base.\n"]
            values = sorted({rate_of(r) for r in rates} - {0, 100})
            text += [f"kb_weight({p},{rate_weight(p)}).\n" for p in values]
        if prune:
            text.append(encoding("prune"))
        if self._goal_prune:
            text.append(encoding("goal_prune"))
        if self._symmetry:
            text.append(encoding("symmetry"))
        text.append("#program base.\n")
        text += [f"sym_next({a},{b}).\n" for a, b in pairs]
        text += [f"init({b},{loc}).\n" for b, loc in state.on]
        text += [f"goal_on({b},{loc}).\n" for b, loc in relations]
        if one_tower:
            text.append("goal_one_tower.\n")
        self._ctl = clingo.Control(CLINGO_ARGS)
        self._ctl.add("base", [], "".join(text))
        self._grounded = -1
        self._query: int | None = None

    def _parts(self, t: int) -> list[tuple[str, list[clingo.Symbol]]]:
        num = [clingo.Number(t)]
        if t == 0:
            parts = [("base", []), ("state", num), ("state_constraint", num), ("valid", num), ("rules", num),
                     ("check", num)]
        else:
            parts = [("step", num), ("state", num), ("state_constraint", num), ("rules", num), ("check", num)]
            if self._laws:
                parts += [("laws", num), ("effect", num)]
            if self._prune:
                parts.append(("prune", num))
            if self._fewest_puts or self._minimal:
                parts.append(("minimal_puts", num))  # with rates: the fewest puts among the most reliable
            if self._rates:
                parts.append(("reliability", num))
        if self._rates:
            parts.append(("rates", num))
        if self._prune:
            parts.append(("prune_check", num))
        if self._symmetry:
            parts.append(("symmetry", num))
        if self._goal_prune:
            parts.append(("goal_state", num))
            if t > 0:
                parts.append(("goal_step", num))
        return parts

    def _ground_to(self, horizon: int, deadline: float, what: str) -> None:
        """Ground every step up to ``horizon`` in one call (clingo instantiates the parts in order)."""
        if self._grounded >= horizon:
            return
        parts = [p for t in range(self._grounded + 1, horizon + 1) for p in self._parts(t)]
        self._ctl.ground(parts)
        self._grounded = horizon
        if time.perf_counter() > deadline:
            raise SolveTimeout(f"{what}: time limit reached while grounding up to step {horizon}")

    def _set_query(self, t: int) -> None:
        if self._query is not None and self._query != t:
            self._ctl.assign_external(clingo.Function("query", [clingo.Number(self._query)]), False)
        self._ctl.assign_external(clingo.Function("query", [clingo.Number(t)]), True)
        self._query = t

    def plan(self, bound: int, *, deadline: float, limit_s: float,
             start: int = 0) -> tuple[tuple[Action, ...] | None, int]:
        """The shortest plan of at most ``bound`` steps, trying horizons from ``start`` (or the moves'
        lower bound) on: ``(puts, horizon)``, or ``(None, bound)``."""
        what = f"planning for {self._n} blocks (time limit {limit_s:g} s)"
        first = max(start, moves_lower_bound(self._state, self._relations, self._one_tower))
        if first > bound:
            return None, bound
        if self._rates:  # the shortest horizon first, as without rates; then optimise (_most_reliable)
            self._ctl.configuration.solve.opt_mode = "ignore"
        for t in range(first, bound + 1):
            self._ground_to(t, deadline, what)
            self._set_query(t)
            models: list[_Found] = []  # with minimal_puts: each better than the last

            try:
                result = solve_within(self._ctl, deadline, f"{what}, horizon {t}", on_model=self._collector(t, models))
            except SolveTimeout:
                if not models:
                    raise
                # a shortest plan is found; only the proof that no other one has fewer puts ran out of time
                if self._rates:
                    self.proven = False
                return self._answer(models[-1], t)
            if result.satisfiable:
                if self._rates:
                    return self._most_reliable(models[-1], t, bound, deadline, what)
                return self._answer(models[-1], t)
        return None, bound

    def _collector(self, horizon: int, models: list[_Found]) -> Callable[[clingo.Model], None]:
        def on_model(model: clingo.Model) -> None:
            puts: list[tuple[int, Action]] = []
            rates: dict[int, int] = {}
            for sym in model.symbols(shown=True):
                if sym.name == "occurs":
                    step = sym.arguments[1].number
                    if step < horizon:
                        put = sym.arguments[0]
                        puts.append((step, Action(str(put.arguments[0]), str(put.arguments[1]))))
                elif sym.name == "kb_chosen_rate":
                    step = sym.arguments[1].number
                    if step < horizon:
                        rates[step] = sym.arguments[0].number
            models.append((tuple(sorted(puts)), rates))
        return on_model

    def _answer(self, found: _Found, horizon: int) -> tuple[tuple[Action, ...], int]:
        puts, rates = found
        if self._rates:
            self.probability = float(math.prod(p / 100 for p in rates.values()))
        return tuple(a for _, a in puts), horizon

    @staticmethod
    def _cost(found: _Found) -> tuple[int, int, int]:
        """(puts of rate 0, summed weight of the others, puts): lower is better."""
        puts, rates = found
        return (sum(1 for p in rates.values() if p == 0), sum(rate_weight(p) for p in rates.values() if p > 0),
                len(puts))

    def _bound_by(self, found: _Found) -> bool:
        """Keep only the plans strictly better than ``found`` in the next solve (reliability.lp's part
        ``better``, ground for the steps so far); False when nothing can be better (every put certain,
        or no put at all). Puts are compared only where ``minimal_puts`` is ground: with pruning, each
        horizon's plans have as many puts as steps, and a longer horizon is better only if more reliable."""
        zeros, weight, puts = self._cost(found)
        if not (zeros or weight or (self._minimal and puts)):
            return False
        if self._bound is not None:
            self._ctl.assign_external(clingo.Function("kb_bound", [clingo.Number(self._bound)]), False)
        self._bound = 0 if self._bound is None else self._bound + 1
        k = clingo.Number(self._bound)
        args = [k, clingo.Number(zeros), clingo.Number(weight), clingo.Number(puts if self._minimal else 0)]
        self._ctl.ground([("better", args)])
        self._ctl.assign_external(clingo.Function("kb_bound", [k]), True)
        return True

    def _most_reliable(self, found: _Found, shortest: int, bound: int, deadline: float,
                       what: str) -> tuple[tuple[Action, ...], int]:
        """The most reliable plan within ``slack`` steps of the ``shortest`` horizon (``found``: a plan of
        that horizon), the horizon being the plan's length (its last put's step + 1). Each optimisation is
        bounded by the best plan so far and stops after ``conflicts`` conflicts (``proven`` false then)."""
        best = found
        last = min(bound, shortest + self._slack)
        longer = range(shortest + 1, last + 1) if self._prune else ([last] if last > shortest else [])
        self._ctl.configuration.solve.solve_limit = "umax" if self._conflicts is None else str(self._conflicts)
        self._ctl.configuration.solve.opt_mode = "opt"
        for t in [shortest, *longer]:
            models: list[_Found] = []
            try:
                self._ground_to(t, deadline, what)
                if not self._bound_by(best):
                    break  # nothing is more reliable: every put certain, or no put at all
                self._set_query(t)
                result = solve_within(self._ctl, deadline, f"{what}, horizon {t}", on_model=self._collector(t, models))
            except SolveTimeout:  # the best plan found so far stands
                self.proven = False
                if models:
                    best = models[-1]
                break
            if result.unknown:  # the conflict budget ran out: the best plan so far, unproven
                self.proven = False
            if models:
                best = models[-1]  # a bounded optimisation finds only better plans, each better than the last
        puts = best[0]
        return self._answer(best, puts[-1][0] + 1 if puts else 0)


def rate_weight(rate: int) -> int:
    """The weight of a planned put of success rate ``rate`` (whole percent, 1..100) in the planner's
    optimisation: ``round(-1000 ln(rate/100))`` (100 weighs 0); a rate of 0 has its own priority."""
    if not 0 < rate <= 100:
        raise ValueError(f"a weight is for rates 1..100, not {rate}")
    return round(-RATE_SCALE * math.log(rate / 100))


def default_bound(blocks: int, rules: tuple[Rule, ...]) -> int:
    """The planner's default horizon: twice the blocks, plus, when a rule reads the state or the step,
    the most waiting steps a rule may call for (``RuleShape.waits``: the step after the one where a
    comparison of the step with integers meets, ``I < 8``, ``I <= 8`` and ``-I > -8`` 9, ``I > -1000``
    none; any other integer by its absolute value); at most ``MAX_HORIZON``."""
    bound = 2 * blocks
    if not rules_state_independent(rules):
        bound += rules_waiting_steps(rules)
    return min(bound, MAX_HORIZON)


def check_grounding(blocks: int, rules: tuple[Rule, ...]) -> None:
    """Refuse rules whose grounding in a plan call for ``blocks`` blocks would exceed ``MAX_GROUND_INSTANCES``
    (``too_large_to_ground``): clingo's grounding cannot be interrupted, so the time limit could not end it."""
    refused = too_large_to_ground(blocks, rules)
    if refused is not None:
        rule, message = refused
        text = rule.text if len(rule.text) <= 100 else rule.text[:97] + "..."
        raise InputError(rule.origin or "rules", f"rule {text}", message)


def too_large_to_ground(blocks: int, rules: Sequence[Rule]) -> tuple[Rule, str] | None:
    """None when ``rules`` ground within ``MAX_GROUND_INSTANCES`` in a plan call for ``blocks`` blocks
    (estimated per step, summed over the rules, times the steps of the default horizon), else the rule
    that grounds the most and why they are refused (scenario files are checked so at load)."""
    from kb.rules import ground_estimate

    rules = tuple(rules)
    steps = default_bound(blocks, tuple(r for r in rules if not r.is_p_success)) + 1  # rates: no waiting
    estimates = [(ground_estimate(rule, blocks, steps) * steps, rule) for rule in rules]
    total = sum(e for e, _ in estimates)
    if total <= MAX_GROUND_INSTANCES:
        return None
    worst, rule = max(estimates, key=lambda pair: pair[0])
    share = "" if worst == total else f" (all {len(rules)} rules: about {total:,})"
    return rule, (f"too large to ground: about {worst:,} instances over {steps} steps for {blocks} blocks"
                  f"{share}, at most {MAX_GROUND_INSTANCES:,} for all rules; use fewer variables or bind "
                  "them by more specific atoms")


def _interchangeable(blocks: tuple[Block, ...], rules: tuple[Rule, ...], state: State) -> list[tuple[str, str]]:
    """Consecutive pairs (in clingo's term order) of the blocks nothing tells apart: same attributes,
    alone on the table in ``state``, named by no rule; none when a rule orders block names."""
    named: frozenset[str] = frozenset()
    if rules:
        from kb.rules import names_apart

        named, orders = names_apart(rules)
        if orders:
            return []
    where = state.as_dict()
    covered = {loc for _, loc in state.on}
    classes: dict[tuple[str, str, str], list[str]] = {}
    for b in blocks:
        if where[b.name] == TABLE and b.name not in covered and b.name not in named:
            classes.setdefault((b.color, b.shape, b.size), []).append(b.name)
    pairs: list[tuple[str, str]] = []
    for members in classes.values():
        if len(members) > 1:
            members.sort(key=clingo.Function)  # the term order of prune.lp's normal form
            pairs += itertools.pairwise(members)
    return pairs
