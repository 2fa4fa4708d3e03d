"""The knowledge base: the one class that owns clingo ``Control`` objects.

``KnowledgeBase`` holds a scene's blocks and the known or learned rules and
answers five questions in the types of ``kb.types``: which puts are legal in a
state (``legal_actions``), whether one put is forbidden (``forbids``; by the rules
alone: ``rules_forbid``), what a put leaves (``predict``: the intended effect,
unless a learned causal law of CONTRACT section 2c says otherwise), how often a
put succeeds (``success_rate``, CONTRACT section 2d), and what a shortest plan to
a goal is (``plan``).
No clingo object leaves this module: symbols are copied into ``Action`` values
inside ``on_model``.

Four kinds of ground program:

* the *step-zero* program (``domain.lp`` part ``state(0)``, the executability
  rules, ``legal.lp``) answers the legal and forbidden puts. It is ground once
  per rule set, when first needed; a state is
  switched in by assigning the ``init(B,L)`` externals that changed since the
  previous query, so a query is one propagation-only solve (the program is
  stratified: rules derive only ``-occurs``, and their bodies read only domain
  predicates). States are checked in Python first (one place per block, no
  cycles), so the reality checks of ``valid(0)`` with their recursive ``above``
  are left out here (they tripled the query time), and so is the state
  constraint, which only inertia reads (a seventh of the query time at 14
  blocks). The planner keeps all of them;
* one *planning* program per ``plan`` call, grown by clingo's incremental
  grounding (``step(t)``/``check(t)`` with ``#external query(t)``) from the
  start state and the goal given as facts. Facts let clingo ground only the
  fluents and puts that can occur from that start (and, without rules, only the
  puts onto the table or onto a goal support): far fewer rules than externals
  for every state and goal needed, and faster (measured: docs/performance.md).
  Callers plan once per rule set and goal, so a kept program would rarely be
  asked twice. For ``stack_all`` goals, blocks that nothing tells apart (same
  attributes, alone on the table at the start, named by no rule) are taken in
  name order (``symmetry.lp``): without it, 15 identical blocks time out;
* the *outcome* program (``predict.lp`` and the causal laws), ground once per rule
  set when ``predict`` is first asked, the state and the put switched in by externals;
* the *rate* program (``reliability.lp`` and the outcome probabilities at step 0),
  ground once per rule set when ``success_rate`` is first asked, the state switched in
  by externals.

Bounds (``kb.limits``, docs/limits.md): a rule set whose estimated grounding
exceeds ``MAX_GROUND_INSTANCES`` for the scene is refused (``InputError``) before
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

import itertools
import math
import time
from collections import OrderedDict
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import clingo

from kb.bounds import moves_lower_bound
from kb.errors import InputError, SolveTimeout
from kb.limits import MAX_GROUND_INSTANCES, MAX_HORIZON, SEARCH_BLOCKS, TIME_LIMIT_S
from kb.program import (
    encoding,
    laws_part,
    rates_part,
    rules_part,
    rules_read_start,
    rules_read_step,
    rules_state_independent,
    rules_waiting_steps,
    scene_facts,
)
from kb.solving import Externals, external_literals, solve_within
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

_CLINGO_ARGS = ["--warn=none"]
# How many steps longer than the shortest a plan may be when outcome probabilities make it more
# reliable (KnowledgeBase(reliability_slack=...), plan(reliability_slack=...)).
RELIABILITY_SLACK = 1
# The conflicts each reliability optimisation may take before the best plan so far is taken unproven
# (a machine-independent budget; on the reference machine about 0.1 ms a conflict).
RELIABILITY_CONFLICTS = 10_000
# The weight of a planned put of success rate P (0 < P < 100), in thousandths of -ln(P/100).
RATE_SCALE = 1000
# A step-zero answer: the legal puts (sorted), then the ranks (in _StepZero.actions) of the
# legal puts and of the puts the rules alone forbid.
_Answer = tuple[tuple[Action, ...], frozenset[int], frozenset[int]]
# A plan a planner's model holds: its puts by step, and the success rate of each step's put that an
# outcome probability speaks of (CONTRACT section 2d; the others succeed with 100).
_Found = tuple[tuple[tuple[int, Action], ...], dict[int, int]]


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
        self._install(_validated(rules))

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
        new = _validated(rules)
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
            self._predictor = _Predictor(self._blocks, self._laws)
        places = self._predictor.landing(state, action)
        if not places:
            outcome: State | None = state.apply(action)
        elif len(places) == 1 and _free_for(state, action.block, places[0]):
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
                self._rate_program = _Rates(self._blocks, self._rates)
            rates = self._rate_program.query(state)
            if self._cache_size:
                self._rate_cache[state] = rates
                if len(self._rate_cache) > self._cache_size:
                    self._rate_cache.popitem(last=False)
        return rates.get((action.block, action.target), 100)

    def _query(self, state: State) -> _Answer:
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
        call for added to the bound (``_default_bound``), but neither they, nor rules that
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
        bound = _default_bound(len(self._names), planning) if max_horizon is None else int(max_horizon)
        if not 0 <= bound <= MAX_HORIZON:
            raise ValueError(f"max_horizon must be in 0..{MAX_HORIZON}")
        slack = self.reliability_slack if reliability_slack is None else _slack(reliability_slack)
        complete = independent and bound >= 2 * len(self._names) and not self._table_puts_ruled_out()
        rates = self._rates
        prune = independent and rules_state_independent(rates)
        start = time.perf_counter()
        planner = _Planner(self._blocks, self._exec_rules, state, relations, one_tower, prune=prune,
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

            _check_grounding(len(self._names), rules)
            exec_rules, laws, rates = split_rules(rules)
            active = tuple(law for law in laws if not dormant(law, exec_rules))
        if exec_rules:  # the domain alone has an answer set in every state _check_state accepts; laws never change it
            step_zero = _StepZero(self._blocks, exec_rules)
            if not step_zero.consistent(self._initial):
                # name the rule whose addition first leaves the initial state without an answer set
                culprit = next((r for k, r in enumerate(exec_rules, 1)
                                if not _StepZero(self._blocks, exec_rules[:k]).consistent(self._initial)), None)
                source = culprit.origin if culprit else "rules"
                where = f"rule {culprit.text}" if culprit else ""
                raise InputError(source, where, f"with the rules before it, this leaves the initial state "
                                                f"{self._initial} without an answer set (inconsistent)")
        self._rules = rules
        self._exec_rules, self._laws, self._active_laws, self._rates = exec_rules, laws, active, rates
        self._step_zero_program = step_zero
        self._cache: OrderedDict[State, _Answer] = OrderedDict()
        self._predictor: _Predictor | None = None
        self._predictions: OrderedDict[tuple[State, Action], State | None] = OrderedDict()
        self._rate_program: _Rates | None = None
        self._rate_cache: OrderedDict[State, dict[tuple[str, str], int]] = OrderedDict()

    @property
    def _step_zero(self) -> _StepZero:
        """Ground on the first query (``plan`` alone never needs it without rules)."""
        if self._step_zero_program is None:
            self._step_zero_program = _StepZero(self._blocks, self._exec_rules)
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


def legal_actions_one_shot(blocks: Iterable[Block], rules: Iterable[Rule], state: State) -> list[Action]:
    """``legal_actions`` with a fresh ``Control`` per call: the baseline the benchmark compares with."""
    blocks = tuple(blocks)
    rules = _validated(rules)
    text = (scene_facts(blocks) + encoding("domain") + encoding("sizes") + encoding("legal")
            + rules_part(rules) + "#program base.\n"
            + "".join(f"init({b},{loc}).\n" for b, loc in state.on))
    ctl = clingo.Control(_CLINGO_ARGS)
    ctl.add("base", [], text)
    zero = [clingo.Number(0)]
    ctl.ground([("base", []), ("state", zero), ("rules", zero), ("legal", zero)])
    found: list[Action] = []

    def on_model(model: clingo.Model) -> None:
        for sym in model.symbols(shown=True):
            if sym.name == "legal":
                found.append(Action(str(sym.arguments[0]), str(sym.arguments[1])))

    ctl.solve(on_model=on_model)
    return sorted(found)


class _StepZero:
    """The step-zero program, ground once; states are switched through ``init/2`` externals."""

    def __init__(self, blocks: tuple[Block, ...], rules: tuple[Rule, ...]) -> None:
        names = [b.name for b in blocks]
        text = scene_facts(blocks) + encoding("domain") + encoding("sizes") + encoding("legal") + rules_part(rules)
        self._ctl = clingo.Control(_CLINGO_ARGS)
        self._ctl.add("base", [], text)
        zero = [clingo.Number(0)]
        self._ctl.ground([("base", []), ("state_externals", []), ("state", zero), ("rules", zero), ("legal", zero)])
        init = external_literals(self._ctl, "init", _pairs(names))
        self._state = Externals(self._ctl, init)
        # Every put B != L, sorted, and its rank there: answers carry ranks (ints hash in C, an
        # Action's dataclass hash runs Python code, a tenth of a query with a hundred of them).
        self.actions = sorted(Action(b, loc) for b, loc in init)
        self.rank = {action: rank for rank, action in enumerate(self.actions)}
        # The shown atoms by the integer behind each clingo Symbol (hashing a Symbol calls into
        # clingo twice per lookup, a third of a query's time): (legal, else ruled out; rank).
        self._shown: dict[int, tuple[bool, int]] = {}
        for rank, action in enumerate(self.actions):
            args = [clingo.Function(action.block), clingo.Function(action.target)]
            self._shown[_symbol_key(clingo.Function("legal", args))] = (True, rank)
            ruled = clingo.Function("kb_ruled_out", [clingo.Function("put", args), clingo.Number(0)])
            self._shown[_symbol_key(ruled)] = (False, rank)
        self._legal: list[int] = []
        self._ruled: list[int] = []

    def _on_model(self, model: clingo.Model) -> None:
        shown, legal, ruled = self._shown, self._legal, self._ruled
        for sym in model.symbols(shown=True):
            entry = shown.get(_symbol_key(sym))  # None: a rule's put(B,B), never legal anyway
            if entry is not None:
                (legal if entry[0] else ruled).append(entry[1])

    def _solve(self, state: State) -> bool:
        self._state.switch(state.on)
        self._legal, self._ruled = [], []
        # Propagation only (stratified program, one answer set at most): a plain solve is safe.
        result = self._ctl.solve(on_model=self._on_model)
        return bool(result.satisfiable)

    def consistent(self, state: State) -> bool:
        return self._solve(state)

    def query(self, state: State) -> _Answer:
        if not self._solve(state):
            return (), frozenset(), frozenset()
        legal = frozenset(self._legal)
        return tuple(self.actions[rank] for rank in sorted(legal)), legal, frozenset(self._ruled)


class _Planner:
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
        self._ctl = clingo.Control(_CLINGO_ARGS)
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


class _Rates:
    """The outcome probabilities at step 0, ground once; the state is switched through externals."""

    def __init__(self, blocks: tuple[Block, ...], rates: tuple[Rule, ...]) -> None:
        names = [b.name for b in blocks]
        text = (scene_facts(blocks) + encoding("domain") + encoding("sizes") + encoding("legal")
                + encoding("reliability") + rates_part(rates) + "#program base.\n#show kb_low/3.\n")
        self._ctl = clingo.Control(_CLINGO_ARGS)
        self._ctl.add("base", [], text)
        zero = [clingo.Number(0)]
        self._ctl.ground([("base", []), ("state_externals", []), ("state", zero), ("rates", zero)])
        self._state = Externals(self._ctl, external_literals(self._ctl, "init", _pairs(names)))

    def query(self, state: State) -> dict[tuple[str, str], int]:
        """The rate of every put some outcome probability speaks of in ``state``, by (block, location)."""
        self._state.switch(state.on)
        found: dict[tuple[str, str], int] = {}

        def on_model(model: clingo.Model) -> None:
            for sym in model.symbols(shown=True):
                if sym.name == "kb_low" and sym.arguments[0].name == "put":
                    put = sym.arguments[0].arguments
                    found[(str(put[0]), str(put[1]))] = sym.arguments[1].number

        # stratified (the rates read only step 0, which the externals fix): one answer set, by propagation
        self._ctl.solve(on_model=on_model)
        return found


class _Predictor:
    """The causal laws at one step, ground once; the state and the put are switched through externals."""

    def __init__(self, blocks: tuple[Block, ...], laws: tuple[Rule, ...]) -> None:
        names = [b.name for b in blocks]
        text = scene_facts(blocks) + encoding("domain") + encoding("sizes") + encoding("predict") + laws_part(laws)
        self._ctl = clingo.Control(_CLINGO_ARGS)
        self._ctl.add("base", [], text)
        self._ctl.ground([("base", []), ("predict", []), ("laws", [clingo.Number(1)])])
        self._state = Externals(self._ctl, external_literals(self._ctl, "init", _pairs(names)))
        self._put = Externals(self._ctl, external_literals(self._ctl, "kb_put", _pairs(names)))

    def landing(self, state: State, action: Action) -> list[str]:
        """Where the laws say ``action`` leaves its block, sorted (empty: no law fires)."""
        self._state.switch(state.on)
        self._put.switch([(action.block, action.target)])
        found: set[str] = set()

        def on_model(model: clingo.Model) -> None:
            for sym in model.symbols(shown=True):
                if sym.name == "kb_effect" and str(sym.arguments[0]) == action.block:
                    found.add(str(sym.arguments[1]))

        # stratified (laws read only step 0, which the externals fix): one answer set, by propagation
        self._ctl.solve(on_model=on_model)
        return sorted(found)


def _pairs(names: Sequence[str]) -> list[tuple[str, str]]:
    """Every ``(block, location)`` of a put or an ``on`` among ``names``: the keys of the externals
    ``init(B,L)`` and ``kb_put(B,L)``."""
    return [(b, loc) for b in names for loc in [TABLE, *names] if b != loc]


def _free_for(state: State, block: str, location: str) -> bool:
    """Whether ``block`` can rest on ``location`` after moving: the table, or a block other than itself
    that carries nothing but ``block``."""
    if location == TABLE:
        return True
    if location == block or location not in state.blocks:
        return False
    return all(b == block for b, loc in state.on if loc == location)


def _slack(value: int) -> int:
    slack = int(value)
    if not 0 <= slack <= MAX_HORIZON:
        raise ValueError(f"reliability_slack must be in 0..{MAX_HORIZON}")
    return slack


def rate_weight(rate: int) -> int:
    """The weight of a planned put of success rate ``rate`` (whole percent, 1..100) in the planner's
    optimisation: ``round(-1000 ln(rate/100))`` (100 weighs 0); a rate of 0 has its own priority."""
    if not 0 < rate <= 100:
        raise ValueError(f"a weight is for rates 1..100, not {rate}")
    return round(-RATE_SCALE * math.log(rate / 100))


def _default_bound(blocks: int, rules: tuple[Rule, ...]) -> int:
    """The planner's default horizon: twice the blocks, plus, when a rule reads the state or the step,
    the most waiting steps a rule may call for (``RuleShape.waits``: the step after the one where a
    comparison of the step with integers meets, ``I < 8``, ``I <= 8`` and ``-I > -8`` 9, ``I > -1000``
    none; any other integer by its absolute value); at most ``MAX_HORIZON``."""
    bound = 2 * blocks
    if not rules_state_independent(rules):
        bound += rules_waiting_steps(rules)
    return min(bound, MAX_HORIZON)


def _check_grounding(blocks: int, rules: tuple[Rule, ...]) -> None:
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
    steps = _default_bound(blocks, tuple(r for r in rules if not r.is_p_success)) + 1  # rates: no waiting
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


def _validated(rules: Iterable[Rule]) -> tuple[Rule, ...]:
    """``kb.rules.validate_rules``, imported only when there are rules: it and clingo.ast are a
    start-up cost of ``tabletop plan`` (measured: docs/performance.md)."""
    rules = tuple(rules)
    if not rules:
        return ()
    from kb.rules import validate_rules

    return validate_rules(rules)


def _symbol_key(symbol: clingo.Symbol) -> int:
    """The integer a clingo ``Symbol`` wraps (equal symbols, equal integers, within one process).

    A private attribute of clingo's Python API (``Symbol.__slots__ == ("_rep",)`` since 5.5);
    the legal-action tests compare every answer with a fresh ``Control``'s, so a change shows.
    """
    return symbol._rep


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
