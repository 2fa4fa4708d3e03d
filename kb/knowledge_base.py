"""The knowledge base: a scene's blocks and the known or learned rules, and the programs that answer for them.

``KnowledgeBase`` answers five questions in the types of ``kb.types``: which puts are legal in a
state (``legal_actions``), whether one put is forbidden (``forbids``; by the rules alone:
``rules_forbid``), what a put leaves (``predict``: the intended effect, unless a learned causal law
of CONTRACT section 2c says otherwise), how often a put succeeds (``success_rate``, CONTRACT
section 2d), and what a shortest plan to a goal is (``plan``). It owns the clingo ``Control``
objects of four kinds of ground program, each in a module of its own; no clingo object leaves
them: symbols are copied into ``Action`` values inside ``on_model``.

* the *step-zero* program (``kb.step_zero``: ``domain.lp`` part ``state(0)``, the executability
  rules, ``legal.lp``) answers the legal and forbidden puts. It is ground once per rule set, when
  first needed; a state is switched in by assigning the ``init(B,L)`` externals that changed since
  the previous query, so a query is one propagation-only solve. States are checked here first (one
  place per block, no cycles), so that program leaves out the reality checks of ``valid(0)``; the
  planner keeps them;
* one *planning* program per ``plan`` call (``kb.planner``), grown by clingo's incremental
  grounding (``step(t)``/``check(t)`` with ``#external query(t)``) from the
  start state and the goal given as facts. Facts let clingo ground only the
  fluents and puts that can occur from that start (and, without rules, only the
  puts onto the table or onto a goal support): far fewer rules than externals
  for every state and goal needed, and faster (measured: docs/performance.md).
  Callers plan once per rule set and goal, so a kept program would rarely be
  asked twice. For ``stack_all`` goals, blocks that nothing tells apart (same
  attributes, alone on the table at the start, named by no rule) are taken in
  name order (``symmetry.lp``): without it, 15 identical blocks time out;
* the *outcome* program (``kb.effects.OutcomeProgram``: ``predict.lp`` and the causal laws), ground
  once per rule set when ``predict`` is first asked, the state and the put switched in by externals;
* the *rate* program (``kb.effects.RateProgram``: ``reliability.lp`` and the outcome probabilities
  at step 0), ground once per rule set when ``success_rate`` is first asked, the state switched in
  by externals.

Bounds (``kb.limits``, docs/limits.md): a rule set whose estimated grounding
exceeds ``MAX_GROUND_INSTANCES`` for the scene is refused (``InputError``,
``kb.planner.too_large_to_ground``) before
anything is ground; every ``plan`` call ends within ``time_limit_s``
(``SolveTimeout``) and looks no further than ``MAX_HORIZON`` steps.

The step-zero, outcome and rate programs are rebuilt when the rules change.

Causal laws (CONTRACT section 2c) change what a put does, not whether it may be made, so the
step-zero program leaves them out. The planner takes a law only when it can fire on a put a plan may
make: a law is *dormant* when an executability rule with the law's put and a subset of its body forbids
every put it speaks of (``kb.rule_kinds.dormant``; the laws ``learner.causal`` learns are of this kind),
and planning with dormant laws alone is planning without them (same program, same speed, the
same completeness proof). Active laws switch the pruning of ``prune.lp`` off (its commuting and
merging arguments assume the intended effect) and make the default bound no proof.

Outcome probabilities (CONTRACT section 2d, ``p_success(put(X,Y),P,I) :- body.``) say how often a
put succeeds; they never change which puts may be made, so the step-zero program and the existence of
plans ignore them. ``success_rate`` answers with the lowest rate that applies (100 with none).
``plan`` with such rules looks, among the plans no longer
than the shortest plus ``reliability_slack`` steps, for the one whose product of success rates is
highest (``reliability.lp``: weak constraints over ``round(-1000 ln(P/100))`` per planned put), by
the same multi-shot solving: the shortest horizon is found as always, its solve is an optimisation,
and the horizons of the slack are ground on top and optimised in turn. Without such rules nothing
of this is ground: plans and their cost are as before.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from kb.effects import OutcomeProgram, RateProgram, free_for
from kb.errors import InputError
from kb.limits import MAX_HORIZON, SEARCH_BLOCKS, TIME_LIMIT_S
from kb.planner import Planner, check_grounding, default_bound, rate_weight, too_large_to_ground
from kb.program import rules_read_start, rules_read_step, rules_state_independent, validated
from kb.step_zero import Answer, StepZero, legal_actions_one_shot
from kb.types import (
    NAME_RE,
    RESERVED_NAMES,
    RESERVED_PREFIX,
    TABLE,
    Action,
    Block,
    Goal,
    Rule,
    State,
    check_state,
    put_error,
)

if TYPE_CHECKING:
    from pathlib import Path  # annotations only: its import slows `tabletop plan` (docs/performance.md)

# How many steps longer than the shortest a plan may be when outcome probabilities make it more
# reliable (KnowledgeBase(reliability_slack=...), plan(reliability_slack=...)).
RELIABILITY_SLACK = 1
# The conflicts each reliability optimisation may take before the best plan so far is taken unproven
# (a machine-independent budget; on the reference machine about 0.1 ms a conflict).
RELIABILITY_CONFLICTS = 10_000

# Imported from here by other modules, tests and benchmarks (they moved to kb.step_zero and kb.planner).
__all__ = ["RELIABILITY_CONFLICTS", "RELIABILITY_SLACK", "KnowledgeBase", "PlanResult", "legal_actions_one_shot",
           "rate_weight", "too_large_to_ground"]


@dataclass(frozen=True)
class PlanResult:
    """A shortest plan, or the finding that none exists within ``horizon`` steps.

    ``complete`` says whether that finding is a proof that no plan exists at all:
    true when the bound is the complete one, false after a cap below it or with
    rules that read the state or the step (for those no simple bound is complete).
    ``solve_time_s`` is the wall time spent in clingo (grounding and solving)
    for this call. ``success_probability`` is the product of the success rates of
    the planned puts (CONTRACT section 2d) when the knowledge base has outcome
    probabilities and a plan was found, else None; the plan is then the most
    reliable one within the slack (``KnowledgeBase.plan``), not always a shortest one;
    ``reliability_proven`` says whether clingo proved that (false when its conflict budget,
    ``KnowledgeBase.reliability_conflicts``, or the time limit ended the optimisation first).
    """

    actions: tuple[Action, ...]
    reachable: bool
    horizon: int
    solve_time_s: float
    complete: bool = True
    success_probability: float | None = None
    reliability_proven: bool | None = None

    @property
    def unreachable(self) -> bool:
        """The KB proves that no plan exists."""
        return not self.reachable and self.complete


class KnowledgeBase:
    """The robot's declarative knowledge of the tabletop: domain, known and learned rules.

    ``initial`` is the state used to check that the rules are consistent
    (default: every block on the table). ``time_limit_s`` bounds every
    ``plan`` call; past it the search is cancelled and ``SolveTimeout`` raised.
    ``reliability_slack`` is how many steps longer than the shortest a plan may be
    when outcome probabilities make a longer plan more reliable (``plan``);
    ``reliability_conflicts`` bounds each of its optimisations (clingo conflicts, so the
    answer does not depend on the machine; None: no bound but the time limit).
    """

    def __init__(self, blocks: Iterable[Block], rules: Iterable[Rule] = (), *,
                 time_limit_s: float = TIME_LIMIT_S, initial: State | None = None,
                 legal_cache_size: int = 65536, reliability_slack: int = RELIABILITY_SLACK,
                 reliability_conflicts: int | None = RELIABILITY_CONFLICTS) -> None:
        self._blocks = tuple(blocks)
        _check_blocks(self._blocks)
        self._names = tuple(b.name for b in self._blocks)
        if time_limit_s <= 0:
            raise ValueError("time_limit_s must be positive")
        self.time_limit_s = float(time_limit_s)
        self.reliability_slack = _slack(reliability_slack)
        if reliability_conflicts is not None and int(reliability_conflicts) < 1:
            raise ValueError("reliability_conflicts must be positive (or None: no bound)")
        self.reliability_conflicts = None if reliability_conflicts is None else int(reliability_conflicts)
        self._initial = initial if initial is not None else State.all_on_table(self._names)
        self._check_state(self._initial)
        self._cache_size = max(0, int(legal_cache_size))
        self._rules: tuple[Rule, ...] = ()
        self._install(validated(rules))

    # --- what it holds ---------------------------------------------------------------------

    @property
    def blocks(self) -> tuple[Block, ...]:
        return self._blocks

    @property
    def rules(self) -> tuple[Rule, ...]:
        """The known and learned rules (not the domain encoding), in the order added: executability
        rules and causal laws."""
        return self._rules

    @property
    def laws(self) -> tuple[Rule, ...]:
        """The causal laws among the rules (CONTRACT section 2c), in the order added."""
        return self._laws

    @property
    def success_rules(self) -> tuple[Rule, ...]:
        """The outcome probabilities among the rules (CONTRACT section 2d), in the order added."""
        return self._rates

    @property
    def planning_laws(self) -> tuple[Rule, ...]:
        """The causal laws planning takes: those no executability rule makes dormant (``kb.rule_kinds.dormant``)."""
        return self._active_laws

    def add_rules(self, rules: Iterable[Rule]) -> None:
        """Add rules (validated again); refuse a set that leaves the initial state inconsistent."""
        new = validated(rules)
        known = {r.text for r in self._rules}
        self._install(self._rules + tuple(r for r in new if r.text not in known))

    def save(self, path: str | Path) -> None:
        """Write the rules to a rule file, atomically."""
        from kb.rules import save_rule_file

        save_rule_file(path, self._rules)

    def load(self, path: str | Path) -> None:
        """Add the rules of a rule file."""
        from kb.rules import load_rule_file

        self.add_rules(load_rule_file(path))

    # --- legal actions ---------------------------------------------------------------------

    def legal_actions(self, state: State) -> list[Action]:
        """Every put the domain and the rules allow in ``state``, sorted."""
        return list(self._query(state)[0])

    def forbids(self, action: Action, state: State) -> bool:
        """True when the domain's executability conditions or a rule forbid ``action`` in ``state``."""
        self._check_action(action)
        answer = self._query(state)  # checks the state first
        rank = self._step_zero.rank.get(action)  # None: a put onto itself
        return rank is None or rank not in answer[1]

    def rules_forbid(self, action: Action, state: State) -> bool:
        """True when the rules alone (without the domain's conditions) forbid ``action`` in ``state``.

        This is what a simulator enforcing hidden rules asks: physics decides the rest.
        """
        self._check_action(action)
        answer = self._query(state)
        rank = self._step_zero.rank.get(action)
        return rank is not None and rank in answer[2]

    # --- outcomes --------------------------------------------------------------------------

    def predict(self, state: State, action: Action) -> State | None:
        """The state ``action`` leaves ``state`` in, as the KB predicts it (CONTRACT section 2c).

        The intended effect ``on(block, target)``, unless learned causal laws derive where the block
        lands (``holds(on(block,L),1)`` from ``occurs(put(block,target),0)`` and the state at step 0):
        then on ``L``. Whether a rule forbids the put is not asked (a prediction is for any put the
        gripper can attempt: ``put_error`` refuses the rest with ``ValueError``). ``None`` when the laws
        predict no state of the vocabulary: two laws disagree on ``L``, or ``L`` is a block that carries
        another (planning treats such a put as impossible).
        """
        self._check_state(state)
        self._check_action(action)
        reason = put_error(state, action)
        if reason is not None:
            raise ValueError(reason)
        if not self._laws:
            return state.apply(action)
        key = (state, action)
        if key in self._predictions:
            return self._predictions[key]
        if self._predictor is None:
            self._predictor = OutcomeProgram(self._blocks, self._laws)
        places = self._predictor.landing(state, action)
        if not places:
            outcome: State | None = state.apply(action)
        elif len(places) == 1 and free_for(state, action.block, places[0]):
            outcome = state.apply(Action(action.block, places[0]))
        else:
            outcome = None
        if self._cache_size:
            self._predictions[key] = outcome
            if len(self._predictions) > self._cache_size:
                self._predictions.popitem(last=False)
        return outcome

    def success_rate(self, state: State, action: Action) -> int:
        """The success rate of ``action`` in ``state`` in whole percent (CONTRACT section 2d): the lowest
        ``P`` of the rules ``p_success(put(X,Y),P,I)`` that apply with the state at step 0; 100 when none
        does. Executability is not asked (a forbidden put has a rate too); a put onto itself or of an
        unknown block is a ``ValueError``."""
        self._check_state(state)
        self._check_action(action)
        if action.block == action.target:
            raise ValueError(f"{action}: a block cannot be put on itself")
        if not self._rates:
            return 100
        rates = self._rate_cache.get(state)
        if rates is None:
            if self._rate_program is None:
                self._rate_program = RateProgram(self._blocks, self._rates)
            rates = self._rate_program.query(state)
            if self._cache_size:
                self._rate_cache[state] = rates
                if len(self._rate_cache) > self._cache_size:
                    self._rate_cache.popitem(last=False)
        return rates.get((action.block, action.target), 100)

    def _query(self, state: State) -> Answer:
        if not isinstance(state, State):
            raise TypeError(f"expected kb.types.State, got {type(state).__name__}")
        cached = self._cache.get(state)  # first in, first out once full
        if cached is not None:
            return cached
        self._check_state(state)
        answer = self._step_zero.query(state)
        if self._cache_size:
            self._cache[state] = answer
            if len(self._cache) > self._cache_size:
                self._cache.popitem(last=False)
        return answer

    # --- planning --------------------------------------------------------------------------

    def plan(self, state: State, goal: Goal, max_horizon: int | None = None, *,
             reliability_slack: int | None = None) -> PlanResult:
        """A shortest plan from ``state`` to ``goal``, one put per step (or none: a waiting step).

        Only rules that read the step can make a shortest plan wait; with them, the plan is one
        with the fewest puts among the shortest, so its waiting steps hold no useless puts.
        ``actions`` lists the puts in order, without the waiting steps.

        The default bound, twice the number of blocks, is complete for blocks
        worlds whose rules forbid puts by the blocks' attributes alone and never a
        put onto the table: if any plan reaches the goal, one within the bound does
        (every block that moves goes to the table, then the goal towers are built
        bottom-up with puts the rules allow everywhere). Without a plan within it the
        goal is unreachable under this KB (``reachable=False``, ``complete=True``,
        ``horizon`` = the bound). Rules that read the step get the waiting steps they may
        call for added to the bound (``default_bound``), but neither they, nor rules that
        read the state, nor rules that forbid a put onto the table make the bound a
        proof (``complete=False``). No bound exceeds ``kb.limits.MAX_HORIZON``. Where rules read
        the state but not the step and the scene has at most ``kb.limits.SEARCH_BLOCKS`` blocks, a
        search of every state the KB's puts reach (its laws' outcomes) then decides: no state of the
        goal among them proves it unreachable (``complete=True``), and one found further than the
        default bound is planned at that distance.

        With outcome probabilities (CONTRACT section 2d) the plan is the most reliable one among the
        plans of at most the shortest length plus ``reliability_slack`` steps (default: the knowledge
        base's, ``RELIABILITY_SLACK`` = 1) and the bound: the highest product of success rates; ties go
        to fewer puts. A put with rate 0 is used only when every such plan has one (then the plan's
        probability is 0). ``success_probability`` gives the product; ``horizon`` is the plan's length.
        The rates never change whether a plan exists (``reachable``, ``complete``). Pruning (``prune.lp``)
        stays on only when the rates, as the rules, read neither the state nor the step (then reordering
        or merging puts keeps each put's rate); the goal-directed pruning is left out.
        """
        self._check_state(state)
        relations, one_tower = self._goal_atoms(goal)
        planning = self._exec_rules + self._active_laws
        independent = rules_state_independent(planning)
        bound = default_bound(len(self._names), planning) if max_horizon is None else int(max_horizon)
        if not 0 <= bound <= MAX_HORIZON:
            raise ValueError(f"max_horizon must be in 0..{MAX_HORIZON}")
        slack = self.reliability_slack if reliability_slack is None else _slack(reliability_slack)
        complete = independent and bound >= 2 * len(self._names) and not self._table_puts_ruled_out()
        rates = self._rates
        prune = independent and rules_state_independent(rates)
        start = time.perf_counter()
        planner = Planner(self._blocks, self._exec_rules, state, relations, one_tower, prune=prune,
                           fewest_puts=rules_read_step(planning + rates), laws=self._active_laws,
                           rates=rates, slack=slack, conflicts=self.reliability_conflicts)
        deadline = start + self.time_limit_s
        actions, horizon = planner.plan(bound, deadline=deadline, limit_s=self.time_limit_s)
        if actions is None and not complete and len(self._names) <= SEARCH_BLOCKS \
                and not rules_read_step(planning + rates) and not rules_read_start(planning):
            decided, distance = self._search(state, goal, deadline)
            if decided and distance is None:
                complete = True  # no state the KB's puts reach holds the goal
            elif distance is not None and max_horizon is None and bound < distance <= MAX_HORIZON:
                # the default bound was short of it: a plan that long exists (with rates, one up to the
                # slack longer may be more reliable)
                searched, bound = bound, min(distance + (slack if rates else 0), MAX_HORIZON)
                actions, horizon = planner.plan(bound, deadline=deadline, limit_s=self.time_limit_s,
                                                start=searched + 1)
        elapsed = time.perf_counter() - start
        if actions is None:
            return PlanResult((), False, bound, elapsed, complete)
        if not rates:
            return PlanResult(actions, True, horizon, elapsed, complete)
        return PlanResult(actions, True, horizon, elapsed, complete, planner.probability, planner.proven)

    def _search(self, state: State, goal: Goal, deadline: float) -> tuple[bool, int | None]:
        """Breadth-first over the states the KB's legal puts lead to (its laws' outcomes):
        ``(True, the fewest puts to a state of the goal)``, ``(True, None)`` when no state reached
        holds it, ``(False, None)`` when the deadline came first."""
        if goal.satisfied(state):
            return True, 0
        seen, frontier, distance = {state}, [state], 0
        while frontier:
            distance += 1
            reached: list[State] = []
            for here in frontier:
                if time.perf_counter() > deadline:
                    return False, None
                for action in self.legal_actions(here):
                    after = self.predict(here, action)
                    if after is None or after in seen:
                        continue
                    if goal.satisfied(after):
                        return True, distance
                    seen.add(after)
                    reached.append(after)
            frontier = reached
        return True, None

    def _table_puts_ruled_out(self) -> bool:
        """Whether a rule forbids some block's put onto the table (for state-independent rules:
        in one state means in every state, so the state with every block on the table decides)."""
        if not self._exec_rules:
            return False
        ruled_out = self._query(State.all_on_table(self._names))[2]
        return any(self._step_zero.actions[rank].target == TABLE for rank in ruled_out)

    # --- internals -------------------------------------------------------------------------

    def _install(self, rules: tuple[Rule, ...]) -> None:
        step_zero = None
        exec_rules: tuple[Rule, ...] = ()
        laws: tuple[Rule, ...] = ()
        rates: tuple[Rule, ...] = ()
        active: tuple[Rule, ...] = ()
        if rules:
            from kb.rule_kinds import dormant, split_rules

            check_grounding(len(self._names), rules)
            exec_rules, laws, rates = split_rules(rules)
            active = tuple(law for law in laws if not dormant(law, exec_rules))
        if exec_rules:  # the domain alone has an answer set in every state _check_state accepts; laws never change it
            step_zero = StepZero(self._blocks, exec_rules)
            if not step_zero.consistent(self._initial):
                # name the rule whose addition first leaves the initial state without an answer set
                culprit = next((r for k, r in enumerate(exec_rules, 1)
                                if not StepZero(self._blocks, exec_rules[:k]).consistent(self._initial)), None)
                source = culprit.origin if culprit else "rules"
                where = f"rule {culprit.text}" if culprit else ""
                raise InputError(source, where, f"with the rules before it, this leaves the initial state "
                                                f"{self._initial} without an answer set (inconsistent)")
        self._rules = rules
        self._exec_rules, self._laws, self._active_laws, self._rates = exec_rules, laws, active, rates
        self._step_zero_program = step_zero
        self._cache: OrderedDict[State, Answer] = OrderedDict()
        self._predictor: OutcomeProgram | None = None
        self._predictions: OrderedDict[tuple[State, Action], State | None] = OrderedDict()
        self._rate_program: RateProgram | None = None
        self._rate_cache: OrderedDict[State, dict[tuple[str, str], int]] = OrderedDict()

    @property
    def _step_zero(self) -> StepZero:
        """Ground on the first query (``plan`` alone never needs it without rules)."""
        if self._step_zero_program is None:
            self._step_zero_program = StepZero(self._blocks, self._exec_rules)
        return self._step_zero_program

    def _check_state(self, state: State) -> None:
        if not isinstance(state, State):
            raise TypeError(f"expected kb.types.State, got {type(state).__name__}")
        check_state(state, self._names)  # the one state check (kb.types), as the simulator's

    def _check_action(self, action: Action) -> None:
        if action.block not in self._names:
            raise ValueError(f"{action}: unknown block {action.block!r}")
        if action.target != TABLE and action.target not in self._names:
            raise ValueError(f"{action}: unknown location {action.target!r}")

    def _goal_atoms(self, goal: Goal) -> tuple[tuple[tuple[str, str], ...], bool]:
        if goal.kind == "stack_all":
            return (), True
        relations = goal.on_relations()
        for block, loc in relations:
            if block not in self._names or (loc != TABLE and loc not in self._names) or block == loc:
                raise ValueError(f"goal {goal.describe()}: on({block},{loc}) is not a relation of these blocks")
        return tuple(relations), False


def _slack(value: int) -> int:
    slack = int(value)
    if not 0 <= slack <= MAX_HORIZON:
        raise ValueError(f"reliability_slack must be in 0..{MAX_HORIZON}")
    return slack


def _check_blocks(blocks: tuple[Block, ...]) -> None:
    seen: set[str] = set()
    for b in blocks:
        if not isinstance(b, Block):
            raise TypeError(f"expected kb.types.Block, got {type(b).__name__}")
        if not NAME_RE.fullmatch(b.name) or b.name in RESERVED_NAMES or b.name.startswith(RESERVED_PREFIX):
            raise ValueError(f"block name {b.name!r} must match ^[a-z][a-z0-9_]*$, not be 'table' or 'not' "
                             f"and not start with {RESERVED_PREFIX!r}")
        if b.name in seen:
            raise ValueError(f"duplicate block name {b.name!r}")
        seen.add(b.name)
        for value in (b.color, b.shape, b.size):
            if not NAME_RE.fullmatch(value):
                raise ValueError(f"block {b.name}: attribute {value!r} is not a constant")
