"""The closed loop of the paper: plan, execute, learn, induce rules, revise the KB, replan.

    round 0: execute the scenario's first_plan (or the KB's plan) in physics
    learning phase (always at least once by default, or only after a failure):
        for the scene and ``variations`` random re-attributions of its blocks:
            Q-learning over the KB's legal actions  ->  Algorithm 1's utility table
        summed table -> candidate cells -> physics-confirmed -> induced rules
        (``config.rule_source``: ``gated`` as above, ``physics`` outcomes alone, or
        ``utility``: the table alone, as the paper writes Algorithm 1)
        KB := known rules + learned rules
    replan from the initial state; execute; stop on success, on a KB that
    proves the goal unreachable, or after ``max_rounds``.

Known rules are held to physics (``config.revise_known = "physics"``, ``learner.revision``): at the
start of each learning phase, and before giving up when the initial KB proves the goal unreachable,
a few puts each known executability rule forbids are tried in physics (learning trials, within the
budget); a known causal law is checked against the learning's physics trials. A contradicted known
rule leaves the KB, and what induction learns takes its place. Those trials, and the trials of newly
induced rules before adoption (``learner.refutation``), are ``learner.rule_trials``.

``ClosedLoop(...).run()`` is the Python API the CLI and the bench runner call
(through ``tabletop.closed_loop``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace

import numpy as np

from kb.cells import forbidden_pairs
from kb.errors import SolveTimeout
from kb.features import put_features
from kb.knowledge_base import KnowledgeBase
from kb.rules import format_rules
from kb.types import TABLE, Action, Attributes, Block, Rule, State, put_error
from learner import refutation, revision, uncertainty
from learner.causal import failures_from_memory, failures_from_model, learn_laws
from learner.config import LearningConfig
from learner.evidence import (
    BLOCKED_BY,
    context_dependent,
    memory_cells,
    merge_rules,
    rule_evidence,
    suspect_successes,
)
from learner.exploration import Explorer
from learner.induction import LAW_SOURCE, RATE_SOURCE, induce, provenance
from learner.memory import Observed, Signature, TransitionMemory, blocks_of, signature
from learner.monitoring import replan_after_failure
from learner.outcomes import OutcomeModel
from learner.plugin_checks import check_learn, check_make_env, check_policy
from learner.posterior import MIN_TRIALS, sometimes_succeeds
from learner.protocol import (
    CheckedEnvironment,
    Environment,
    NullObserver,
    Observer,
    SceneLike,
    count_of,
    finite_number,
)
from learner.qlearning import Policy, learn_policy
from learner.rate_tree import learn_rate_tree
from learner.relational import RelationalSource, learn_relational
from learner.rule_trials import RuleTrials
from learner.success_rates import learn_success_rates, pooled, trials_from_memory, trials_from_model
from learner.survey import survey
from learner.tabletops import Tabletops, size_for
from learner.transitions import FeedbackHooks, PhysicsBudget, TransitionSource
from learner.utility import Cell, UtilityTable

# When the rules learned so far are noted (for trials_to_rules): after every physics trial up to
# DENSE_TRIALS, where noting is cheap (few states visited) and the rules of small scenes are found;
# beyond, at most every CHECKPOINT_TRIALS, the gap growing by a quarter (a tabular run spends tens
# of thousands), since a note reads the policy of every state visited (0.4 s at 10 blocks)
DENSE_TRIALS = 40
CHECKPOINT_TRIALS = 10


def _texts(rules: Iterable[Rule]) -> tuple[str, ...]:
    return tuple(sorted(r.text for r in rules))


def next_checkpoint(trials: int) -> int:
    """The physics trials at which the rules are noted next, after a note at ``trials``."""
    if trials < DENSE_TRIALS:
        return trials + 1
    return max(trials + CHECKPOINT_TRIALS, int(trials * 1.25))


@dataclass
class LoopResult:
    first_plan: list[str]
    first_plan_succeeded: bool
    failures: list[dict] = field(default_factory=list)
    learned_rules: list[Rule] = field(default_factory=list)
    final_plan: list[str] | None = None
    final_plan_succeeded: bool = False
    goal_reachable: bool = True
    physics_trials: int = 0
    episodes: int = 0
    feedback_signals: int = 0
    episode_rewards: list[float] = field(default_factory=list)
    episode_goals: list[bool | None] = field(default_factory=list)  # None: a plug-in learner did not say
    # episodes of each scene learned, in order (each learning phase: the scenario's own scene first, then its
    # variations), so episode_rewards and episode_goals split by scene whatever episodes a learner ran
    scene_episodes: list[int] = field(default_factory=list)
    utility_rows: list[tuple[str, float]] = field(default_factory=list)
    rounds: int = 0
    plans: list[list[str]] = field(default_factory=list)
    faults: list[str] = field(default_factory=list)   # solver timeouts, physics instabilities
    learner: str = "relational"
    physics_failures: int = 0          # physics trials whose put did not have its intended effect
    learning_trials: int = 0           # physics trials spent by learning (what the budget bounds)
    physics_budget: int = 0
    physics_budget_reached: bool = False
    predicted_puts: int = 0            # relational learner: puts answered by the outcome model
    advice_vetoes: int = 0             # puts the trainer's advice stopped before physics (never evidence)
    # (physics trials so far, the rules induction would give then): after each physics trial up to
    # DENSE_TRIALS, then every CHECKPOINT_TRIALS or more, and after each scene; then the rules adopted at the
    # end of each learning phase, after the trials that tried them
    rule_history: list[tuple[int, tuple[str, ...]]] = field(default_factory=list)
    revision_trials: int = 0  # of learning_trials, those that tested known rules (``learner.revision``)
    refutation_trials: int = 0  # of learning_trials, those that tried learned rules before adoption (``learner.refutation``)
    # known rules physics contradicted, dropped from the KB (``learner.revision``): {rule, reason, evidence}
    revised_rules: list[dict[str, str]] = field(default_factory=list)
    final_known: list[Rule] = field(default_factory=list)  # the known rules still in the final KB
    success_rates: bool = False  # outcomes read as success rates (``LearningConfig.success_rates``)
    rate_trials: int = 0  # of learning_trials, those spent on the goal's least certain puts (``learner.uncertainty``)
    survey_trials: int = 0  # of learning_trials, those of the survey of the attribute space (``learner.survey``)
    replans: int = 0  # replans from the observed state after a failure the KB expected (execution monitoring)


class ClosedLoop(RuleTrials):
    """One scenario's learn-and-replan loop.

    ``make_env(blocks)`` builds a physical tabletop for those blocks;
    ``make_feedback(blocks)`` (optional) a trainer + human model for them;
    ``combiner`` (optional, default ``env-only``) mixes their feedback into learning: the
    trainer watches only when the combiner's ``uses_feedback`` is true;
    ``config.learner_kind`` chooses the relational learner (:func:`learner.relational.learn_relational`)
    or the tabular one (:func:`learner.qlearning.learn_policy`); ``learn`` plugs in another: it is
    called as ``learn_policy`` is (concrete states, the tabular ``TransitionSource``), returns an object with
    its ``q``, ``episodes`` and ``episode_rewards``, and the result's ``learner`` reads ``custom``.
    """

    def __init__(self, scene: SceneLike, *, make_env: Callable[[tuple[Block, ...]], Environment],
                 known_rules: Iterable[Rule] = (), config: LearningConfig | None = None,
                 rng: np.random.Generator | None = None,
                 make_feedback: Callable[[tuple[Block, ...]], FeedbackHooks] | None = None,
                 combiner=None, observer: Observer | None = None,
                 learn: Callable[..., Policy] | None = None) -> None:
        self.scene = scene
        check_make_env(make_env)
        self.make_env = make_env
        self.known = tuple(known_rules)
        if not all(isinstance(rule, Rule) for rule in self.known):  # rule text reached rule.text deep inside
            raise TypeError("known_rules: expected kb.types.Rule objects; parse rule text with "
                            "kb.rules.parse_rules(text, source=...) first")
        self.config = config or LearningConfig()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.make_feedback = make_feedback
        self.combiner = combiner
        if learn is not None:
            check_learn(learn)
        self.learn = learn or learn_policy
        self.observer = observer or NullObserver()
        self.memory = TransitionMemory()
        self.relational = learn is None and self.config.learner_kind == "relational"
        self._learner_name = "custom" if learn is not None else self.config.learner_kind
        # success rates (``config.success_rates``; "auto" is resolved by ``tabletop.settings`` from the
        # scenario's physics, and reads as off here)
        self.rates_on = self.config.success_rates == "on" and self.config.rule_source != "utility"
        self.model = OutcomeModel(max_literals=self.config.max_literals, verify_trials=self.config.verify_trials,
                                  state_literals=self.config.rule_language == "state", noisy=self.rates_on)
        self.explorer = Explorer(self.config.exploration, self.model)
        self.budget = PhysicsBudget(self.config.physics_budget)
        self._history: list[tuple[int, tuple[str, ...]]] = []
        self._next_checkpoint = 0
        self._candidates: set[Cell] = set()  # Algorithm 1's candidates of earlier rounds
        self._plan_failures: list[revision.Example] = []  # the puts at which an executed plan failed
        self.utility = UtilityTable()
        self.learned: list[Rule] = []
        self._state_seen = False  # the tabular memory showed the state matter (``state``)
        self._cells_cache: tuple = (None, None)
        self._entry_cells: dict = {}  # the cell of each tabular memory entry
        self.laws: list[Rule] = []  # causal laws of the learned rules' failures (CONTRACT 2c, ``learner.causal``)
        self.rates: list[Rule] = []  # learned success rates (CONTRACT 2d, ``learner.success_rates``)
        # ``adopt_rules = "at-checkpoints"``: the executability rules induction gives from the evidence so
        # far, restricting the legal puts for the rest of the learning phase (``_learning_phase``)
        self._provisional: list[Rule] = []
        self._rate_trials = 0
        self._survey_trials = 0
        self._survey_physics = 0  # physics trials of the survey's tabletops, which are not kept
        self._replans = 0
        self._envs: dict[Signature, Environment] = {}
        self._plan_step = 0  # the observer's ``step``: puts of plan executions, counted over the whole run
        self._feedback: dict[Signature, FeedbackHooks] = {}
        self._episode = 0
        self._rewards: list[float] = []
        self._goals: list[bool | None] = []
        self._scene_episodes: list[int] = []  # episodes of each scene learned (``LoopResult.scene_episodes``)
        self._faults: list[str] = []
        self._sources: list[TransitionSource] = []
        self._unproven = False  # the last planning ended without a proof (timeout or incomplete bound)
        self._combos = [Attributes(c, s, z) for c in scene.space.colors for s in scene.space.shapes
                        for z in scene.space.sizes]
        # what a learned rule must forbid something new among: the space, and the scene's own blocks
        # (a [space] may leave out the values of the scene's blocks)
        self._judged = list(dict.fromkeys([*self._combos, *(b.attrs for b in scene.blocks)]))
        self._rule_literals: dict[str, frozenset] = {}  # an induced rule's text -> its body's literals
        self._init_rule_trials(_child_rng(self.rng), _child_rng(self.rng))  # revision's stream, refutation's
        self._survey_rng = _child_rng(self.rng)  # spawned last: the streams above stay as they were
        self._scenes: list[tuple[Block, ...]] = [scene.blocks]  # the last learning phase's scenes

    # -- public -----------------------------------------------------------------------------
    def run(self) -> LoopResult:
        scene, config = self.scene, self.config
        kb = self._kb(scene.blocks)
        if scene.first_plan is not None:
            plan = list(scene.first_plan)
            self.observer.log_plan([str(a) for a in plan], horizon=len(plan), reachable=True, label="first_plan")
        else:
            plan = self._plan(kb, "plan 0")
        result = LoopResult(first_plan=[str(a) for a in plan] if plan is not None else [],
                            first_plan_succeeded=False)
        ok = False
        if plan is None:  # the initial KB already proves the goal unreachable (or timed out) ...
            self._test_known([scene.blocks])
            if not self._revised:  # ... and no known rule of it was contradicted: nothing to learn for
                result.goal_reachable = self._unproven
                return self._finish(result)
            result.goal_reachable = True  # a revised KB plans again after a learning phase
        else:
            ok = self._execute(plan, kb, result)
            result.first_plan_succeeded = ok
            result.final_plan, result.final_plan_succeeded = [str(a) for a in plan], ok
            result.plans.append([str(a) for a in plan])

        for round_ in range(1, config.max_rounds + 1):
            if ok and (config.learn == "after-failure" or round_ > 1):
                break
            result.rounds = round_
            self._learning_phase(round_)
            kb = self._kb(scene.blocks)
            self.observer.log_rules(format_rules(self._known_now() + self.learned + self.laws + self.rates))
            plan = self._plan(kb, f"plan {round_}")
            if plan is None:
                result.goal_reachable = self._unproven  # a timeout proves nothing
                result.final_plan, result.final_plan_succeeded = None, False
                break
            ok = self._execute(plan, kb, result)
            result.final_plan, result.final_plan_succeeded = [str(a) for a in plan], ok
            result.plans.append([str(a) for a in plan])
        return self._finish(result)

    # -- phases -----------------------------------------------------------------------------
    def _learning_phase(self, round_: int) -> None:
        """Algorithm 1 over the scene and its random variations; then rule induction."""
        config = self.config
        scenes = [self.scene.blocks] + [self._variation() for _ in range(config.variations)]
        self._scenes = scenes
        self._test_known(scenes)  # before Q-learning: a contradicted rule no longer limits it
        table = UtilityTable()
        for blocks in scenes:
            policy = self._learn_scene(blocks, table)
            table.add_policy(policy.q, blocks, per_state=self.relational)
            first = self._episode - policy.episodes
            self.observer.log_series("learning/curves/reward", range(first, self._episode),
                                     policy.episode_rewards)
            induced = self._induced_now(table)
            self._history.append((self._physics_trials(), _texts(induced)))
            if self._adopt_at_checkpoints:
                self._hold_provisional(induced)
            if self.budget.reached:
                break  # learning stops; the rules learned so far are kept
        self._provisional = []  # induction decides now, with its trials
        self.utility.merge(table)
        self.observer.log_utility_table(self.utility.rows())
        self._induce(round_)
        if self._explore_uncertain():  # trials for the goal's least certain puts, then induction again
            self._induce(round_)
        if self._survey():  # trials where the space's rates are least known, then induction again
            self._induce(round_)
        # the rules as adopted, after the trials that tried them (``_induced_now`` reads no such trial)
        self._history.append((self._physics_trials(), _texts(self.learned)))

    def _learn_scene(self, blocks: tuple[Block, ...], done: UtilityTable):
        """Algorithm 1's Q-learning on one scene of the phase (``done``: the utility table of the
        scenes before it, which the rules noted at a progress checkpoint read too); its policy."""
        config = self.config
        current = {"kb": self._kb(blocks)}
        legal, legal_cache = self._cached_legal(lambda current=current: current["kb"])
        readout = None  # Algorithm 1 reads the puts allowed without held rules (``adopt_rules``)
        if self._adopt_at_checkpoints:
            base = self._kb(blocks, held=False)
            readout = self._cached_legal(lambda base=base: base)[0]

        hooks = self._hooks(blocks)
        human = hooks.human if hooks else None

        def progress(values_now, blocks=blocks, done=done, current=current, cache=legal_cache) -> None:
            """Note the rules induction would give now, when ``next_checkpoint`` says so."""
            trials = self._physics_trials()
            if trials < self._next_checkpoint:
                return
            partial = UtilityTable()
            partial.merge(done)
            partial.add_policy(values_now(), blocks, per_state=self.relational)
            induced = self._induced_now(partial)
            self._history.append((trials, _texts(induced)))
            self._next_checkpoint = next_checkpoint(trials)
            if self._adopt_at_checkpoints and self._hold_provisional(induced):
                current["kb"] = self._kb(blocks)
                cache.clear()

        started = self._episode
        if self.relational:
            source = RelationalSource(self._env(blocks), blocks, self.scene.goal, self.memory, self.model,
                                      self.budget, feedback=hooks, observer=self.observer,
                                      heed_advice=config.heed_advice)
            policy = learn_relational(self.scene.initial, self.scene.goal, legal, source, config, self.rng,
                                      n_blocks=len(blocks), explorer=self.explorer, combiner=self.combiner,
                                      human=human, on_episode=self._on_episode, on_progress=progress,
                                      readout=readout)
        else:
            source = TransitionSource(self._env(blocks), blocks, self.scene.goal, self.memory, mode=config.physics,
                                      feedback=hooks, observer=self.observer, budget=self.budget)
            extra = {"on_progress": progress} if self.learn is learn_policy else {}  # plug-ins need not take it
            counted = self._episode
            policy = self.learn(self.scene.initial, self.scene.goal, legal, source, config, self.rng,
                                n_blocks=len(blocks), combiner=self.combiner, human=human,
                                on_episode=self._on_episode, **extra)
            check_policy(policy, self.learn, blocks, calls=self._episode - counted)
            if self._episode == counted:  # on_episode never called: the returned rewards are the curve
                for i, reward in enumerate(policy.episode_rewards):
                    self._on_episode(i, reward)
        self._sources.append(source)
        self._scene_episodes.append(self._episode - started)
        goals = getattr(policy, "episode_goals", None)
        self._goals.extend([bool(g) for g in goals] if goals else [None] * policy.episodes)
        return policy

    @property
    def _adopt_at_checkpoints(self) -> bool:
        """``adopt_rules = "at-checkpoints"`` (relational learner only; the tabular one is the paper's)."""
        return self.relational and self.config.adopt_rules == "at-checkpoints"

    def _hold_provisional(self, induced: list[Rule]) -> bool:
        """Restrict the phase's remaining puts by the executability rules ``induced`` from the evidence
        so far (no trials tried them); whether they changed."""
        now = [r for r in induced if not r.is_law]
        if [r.text for r in now] == [r.text for r in self._provisional]:
            return False
        self._provisional = now
        return True

    def _rules_now(self, table: UtilityTable) -> tuple[str, ...]:
        """The texts of ``_induced_now``, sorted: what the loop's history notes."""
        return _texts(self._induced_now(table))

    def _induced_now(self, table: UtilityTable) -> list[Rule]:
        """The rules induction would give from the evidence so far, under the config's rule source
        (no verification trials)."""
        utility = UtilityTable()
        utility.merge(self.utility)
        utility.merge(table)
        candidates, blockers, failing = self._split_evidence(utility)
        induced = induce(candidates, blockers, utility.view(self.state).utility, failing,
                         max_literals=self.config.max_literals, blocked_by=BLOCKED_BY[self.config.rule_source],
                         state=self.state)
        return self._merge([r.rule(scenes=utility.scenes, round_=0) for r in self._supported(induced)])

    def _induce(self, round_: int) -> None:
        """Candidates that physics confirmed -> general rules that contradict no observed success.

        A cell counts as observed to succeed when at least half of its physics trials
        succeeded, and as confirmed failing when most of them failed: physics with
        contact noise can, rarely, balance a block where it normally falls. That is the
        ``gated`` rule source; ``physics`` takes every cell confirmed failing as a candidate,
        ``utility`` the table's strongly negative rows with its other rows as blockers and no
        verification (``evidence.rule_evidence``).
        """
        self._check_known_laws()
        self._verify_surprises()
        if not self.relational and not self._state_seen and self.config.rule_language == "state":
            self._state_seen = context_dependent(*self._memory_cells(True), noisy=self.rates_on)  # for good
        for _ in range(refutation.MAX_ROUNDS):  # again while a trial refutes a newly induced rule
            candidates, blockers, failing = self._split_evidence()
            self._candidates.update(candidates)
            induced = induce(candidates, blockers, self.utility.view(self.state).utility, failing,
                             max_literals=self.config.max_literals, blocked_by=BLOCKED_BY[self.config.rule_source],
                             state=self.state)
            supported = self._supported(induced)
            rules = [r.rule(scenes=self.utility.scenes, round_=round_) for r in supported]
            self._rule_literals.update({rule.text: frozenset(r.literals) for rule, r in zip(rules, supported)})
            self.learned = self._merge(rules)
            if not self._refute_learned():
                break
        failures = failures_from_model(self.model) if self.relational else failures_from_memory(self.memory)
        scenes = self.utility.scenes
        self.laws = [provenance(law, LAW_SOURCE, scenes) for law in learn_laws(failures, self.learned)]
        if self.rates_on:
            trials = self._rate_evidence()
            if self.config.rate_tree:
                rates = learn_rate_tree(trials, state=self.state, forbidden=self._forbidden_by_learned())
            else:
                rates = learn_success_rates(trials, max_literals=self.config.max_literals, state=self.state,
                                            forbidden=self._forbidden_by_learned())
            self.rates = [provenance(rate, RATE_SOURCE, scenes) for rate in rates]

    def _forbidden_by_learned(self) -> Callable[[Cell], bool]:
        """Whether a learned executability rule forbids a cell's put (its body's literals hold)."""
        bodies = [self._rule_literals[r.text] for r in self.learned if r.text in self._rule_literals]
        return lambda cell: any(all(lit.holds(cell) for lit in body) for body in bodies)

    def _explore_uncertain(self) -> bool:
        """With success rates on: up to ``rate_trials`` physics trials for the least certain puts of the
        plans that reach the goal (``learner.uncertainty``); whether any ran."""
        if not self.rates_on or self.config.rate_trials <= 0 or self.budget.reached:
            return False
        scene = self.scene
        kb = self._kb(scene.blocks)
        try:
            shortest = kb.plan(scene.initial, scene.goal, reliability_slack=0)
        except SolveTimeout as exc:
            self._faults.append(f"rate trials: {exc}")
            return False
        if not shortest.reachable:
            return False

        def legal(state: State) -> list[Action]:
            try:
                return kb.legal_actions(state)
            except ValueError:
                return []

        puts = uncertainty.goal_puts(legal, scene.initial, scene.goal, len(shortest.actions) + kb.reliability_slack)
        trials = self._rate_evidence()
        env = self._env(scene.blocks)

        def attempt(put: uncertainty.Put) -> tuple[bool, bool] | None:
            observed = self._try(env, scene.blocks, *put)
            return None if observed is None else (observed.physical, observed.succeeded)

        made = uncertainty.spend_trials(puts, uncertainty.put_cell(scene.blocks, self.state),
                                        pooled(trials, state=self.state), self.config.rate_trials, attempt,
                                        more=lambda: not self.budget.reached, target_std=self.config.rate_std)
        self._rate_trials += made
        return made > 0

    def _survey(self) -> bool:
        """With success rates on: up to ``survey_trials`` physics trials of a put of one block onto
        another, the scene's blocks all on the table and the two given a cell's attributes, over the
        cells of the space the KB allows, where the rates are least known (``learner.survey``); whether
        any ran."""
        if not self.rates_on or self.config.survey_trials <= 0 or self.budget.reached or len(self.scene.blocks) < 2:
            return False
        combos = self._combos
        forbidden = forbidden_pairs(self._known_now() + self.learned, [c.as_dict() for c in combos])
        cells = [Cell(m, t) for i, m in enumerate(combos) for j, t in enumerate(combos) if (i, j) not in forbidden]
        trials = self._rate_evidence()
        allowed = set(cells)
        counts = {c: n for c, n in pooled(trials).items() if c in allowed}  # Cell(m, t): t on the table
        first, second, *rest = self.scene.blocks
        state = State.all_on_table([b.name for b in self.scene.blocks])
        action = Action(first.name, second.name)
        own = signature(self.scene.blocks)
        tabletops = Tabletops(lambda blocks: CheckedEnvironment(self.make_env(blocks)),  # this survey's, dropped after it
                              size_for(len(self.scene.blocks)))

        def attempt(cell: Cell) -> bool | None:
            # the scene's blocks on the table, the first two with the cell's attributes
            blocks = (Block(first.name, *cell.moved), Block(second.name, *cell.target), *rest)
            # the loop's own tabletop where it has one (the scene's, a variation's: counted there, and
            # the scene's is the one drawn in 3-D), else one of the survey's
            sig = signature(blocks)
            env = self._env(blocks) if sig == own else self._envs.get(sig) or tabletops(blocks)
            observed = self._try(env, blocks, state, action)
            return None if observed is None else observed.succeeded

        limit = self.config.survey_trials
        if self.budget.limit:  # so that the budget never cuts a batch short (its trials run sorted)
            limit = min(limit, self.budget.limit - self.budget.spent)
        made = survey(cells, counts, limit, attempt, self._survey_rng,
                      more=lambda: not self.budget.reached, order=lambda c: (c.moved[1:], c.target[1:]))
        self._survey_physics += tabletops.physics_trials
        self._survey_trials += made
        return made > 0

    def _rate_evidence(self) -> list:
        """The physics trials per cell that success rates are learned from (either learner's)."""
        return trials_from_model(self.model) if self.relational else trials_from_memory(self.memory)

    def _try(self, env: Environment, blocks: tuple[Block, ...], state: State, action: Action, *,
             store: Callable[[tuple[Block, ...], State, Action, Observed], None] | None = None,
             possible: bool = True) -> Observed | None:
        """One learning trial of ``action`` from ``state``, filed by ``store`` (``_store`` unless given,
        as every other); None, and no trial, when that layout does not hold in physics, or when
        ``possible`` is false (a put ``kb.types.put_error`` refuses: the layout is still made)."""
        if env.reset(state) != state or not possible:
            return None
        observed = Observed.from_outcome(env.execute(action))
        self.budget.spent += 1
        (store or self._store)(blocks, state, action, observed)
        return observed

    def _supported(self, induced: list) -> list:
        """The induced executability rules; with success rates on, only those whose covered cells failed
        at least ``posterior.MIN_TRIALS`` times: under noisy outcomes three failures of a put that works
        half of the time are no proof that it never does (until then it stays legal, and a put on the
        goal's plans gets rate trials)."""
        if not self.rates_on:
            return induced
        return [r for r in induced if r.failures >= MIN_TRIALS]

    @property
    def state(self) -> bool:
        """Whether rules may read where the target stands now: the rule language allows it
        (``rule_language = "state"``, not under the ``utility`` rule source, whose rows are the paper's)
        and physics showed a put's outcome depend on it (``evidence.context_dependent``): the simpler
        language first, the richer one once the evidence needs it."""
        if self.config.rule_language != "state" or self.config.rule_source == "utility":
            return False
        if self.relational:
            return self.model.state_active
        return self._state_seen  # the tabular memory is read at each induction (``_induce``)

    def _memory_cells(self, context: bool) -> tuple[dict[Cell, int], dict[Cell, int]]:
        """``evidence.memory_cells`` of the tabular memory, kept until the memory changes."""
        key = (self.memory.version, context)
        if self._cells_cache[0] != key:
            self._cells_cache = (key, memory_cells(self.memory, context, self._entry_cells))
        return self._cells_cache[1]

    def _merge(self, rules: list[Rule]) -> list[Rule]:
        successes, failures = self._evidence()  # the contexts physics met: where rules about the state apply
        contexts = sorted({c for c in (*successes, *failures) if c.target is not None and not c.on_table},
                          key=Cell.sort_key)
        return merge_rules(rules, self._known_now(), self._judged, contexts)

    def _split_evidence(self, utility: UtilityTable | None = None) -> tuple[list[Cell], list[Cell], dict[Cell, int]]:
        """(candidates, blockers, failure counts): ``evidence.rule_evidence`` under the config's rule
        source, over this run's evidence and utility table."""
        successes, failures = self._evidence()
        table = (utility or self.utility).view(self.state)
        candidates, blockers, failing = rule_evidence(self.config.rule_source, successes, failures, table.utility,
                                                      table.candidates(self.config.threshold),
                                                      self._candidates | self._revision_candidates()
                                                      | self._plan_failure_cells())
        if self.rates_on:  # a put physics saw succeed now and then gets a success rate, not a rule that forbids it
            sometimes = {c for c in failing if sometimes_succeeds(successes.get(c, 0), failures.get(c, 0))}
            candidates = [c for c in candidates if c not in sometimes]
            blockers = [*blockers, *sorted(sometimes - set(blockers), key=Cell.sort_key)]
        return candidates, blockers, failing

    def _verify_surprises(self) -> None:
        """Repeat in physics the few successes that stand against a general rule.

        Contact physics can, rarely, balance a block where it normally slides off. When
        a single literal covers several candidates and is blocked only by a few successes
        (at most a quarter as many, and at least one), each blocking put is executed again (up to
        ``verify_trials`` trials in all) so the majority of real outcomes decides. Not under the
        ``utility`` rule source: no physics outcome gates its rules.
        """
        trials = self.config.verify_trials
        if trials <= 1 or self.config.rule_source == "utility":
            return
        candidates, succeeding, _ = self._split_evidence()
        suspects = suspect_successes(candidates, succeeding, self.state)
        if self.relational:
            repeat = [((signature(ex[0]), ex[1], ex[2]), ev.count)
                      for _features, ev in self.model.items() if (ex := ev.example) is not None]
        else:
            repeat = [(key, record.count) for key, record in self.memory.items()]
        for (sig, state, action), count in repeat:
            if action.target == TABLE or count == 0 or count >= trials:
                continue  # count 0: never physically attempted, nothing to repeat
            blocks = blocks_of(sig)
            if Cell.of(action, {b.name: b for b in blocks}, state if self.state else None) not in suspects:
                continue
            env = self._env(blocks)
            for _ in range(trials - count):
                if self.budget.reached or self._try(env, blocks, state, action,
                                                    possible=put_error(state, action) is None) is None:
                    break

    # -- physics -----------------------------------------------------------------------------
    def _execute(self, plan: list[Action], kb: KnowledgeBase, result: LoopResult) -> bool:
        """Run a plan from the initial state in physics; stop at the first failure. With success rates on,
        a failure the KB expected (the put's success rate under 100 %) is met by replanning from the state
        physics left (execution monitoring), at most ``config.replans`` times per execution."""
        env = self._env(self.scene.blocks)
        state = env.reset(self.scene.initial)
        todo = list(plan)
        replans = self.config.replans if self.rates_on else 0
        while todo:
            action = todo.pop(0)
            self.observer.set_time(step=self._plan_step)  # numbered through the run: first plan, then later ones
            self._plan_step += 1
            if getattr(self.observer, "enabled", False):  # a solver call only when someone records it
                self.observer.log_legal_actions(state.atoms(), [str(a) for a in kb.legal_actions(state)])
            reason = put_error(state, action)
            if reason is not None:  # a basic impossibility: the plan does not fit the observed state
                result.failures.append({"action": str(action), "expected": state.apply(action).atoms(),
                                        "observed": state.atoms(), "reason": reason})
                self.observer.log_failure(str(action), state.apply(action).atoms(), state.atoms(), action.block)
                return False
            outcome = env.execute(action)
            self._store(self.scene.blocks, state, action, Observed.from_outcome(outcome))
            if not outcome.succeeded:
                failure = {"action": str(action), "expected": outcome.expected.atoms(),
                           "observed": outcome.state_after.atoms()}
                if outcome.fault:
                    failure["fault"] = outcome.fault
                    self._faults.append(f"{action}: {outcome.fault}")
                result.failures.append(failure)
                if not outcome.fault:
                    self._plan_failures.append((self.scene.blocks, state, action))
                # the environment told the observer of the failure (``CheckedEnvironment``), as of every one
                self.observer.capture(env, f"failure of {action}")
                rest = self._replan(kb, state, action, outcome) if replans > 0 and not outcome.fault else None
                if rest is None:
                    return False
                replans -= 1
                todo = rest
            state = outcome.state_after
        self.observer.capture(env, "end of plan")
        return self.scene.goal.satisfied(state)

    def _replan(self, kb: KnowledgeBase, state: State, action: Action, outcome) -> list[Action] | None:
        """After ``action`` failed in ``state``: the plan from the state physics left when the KB expected
        the failure (``learner.monitoring``); None when it did not (the KB is wrong: the loop learns), or
        no plan goes on from there."""
        actions, fault = replan_after_failure(kb, state, action, outcome.state_after, self.scene.goal)
        if fault is not None:
            self._faults.append(fault)
        if actions is None:
            return None
        self._replans += 1
        self.observer.log_plan([str(a) for a in actions], horizon=len(actions), reachable=True,
                               label=f"replan {self._replans}")
        return actions

    # -- helpers -----------------------------------------------------------------------------
    def _plan(self, kb: KnowledgeBase, label: str) -> list[Action] | None:
        """The KB's shortest plan; None when it proves the goal unreachable (or the solver timed out)."""
        try:
            result = kb.plan(self.scene.initial, self.scene.goal)
        except SolveTimeout as exc:
            self._faults.append(f"{label}: {exc}")
            self._unproven = True
            return None
        if result.success_probability is not None:  # success rates known: the plan is the most reliable one
            label = f"{label} (success probability {result.success_probability:.2f})"
        self.observer.log_plan([str(a) for a in result.actions], horizon=result.horizon,
                               reachable=result.reachable, label=label)
        if not result.reachable and not result.complete:
            self._faults.append(f"{label}: no plan within {result.horizon} steps, which is no proof "
                                f"(rules that read the state or the step)")
            self._unproven = True  # goal_reachable stays true: nothing was proven
        return list(result.actions) if result.reachable else None

    def _store(self, blocks: tuple[Block, ...], state: State, action: Action, observed: Observed) -> None:
        """File a physics outcome outside learning (a plan's put, a verification trial)."""
        self.memory.store(signature(blocks), state, action, observed)
        self._file(blocks, state, action, observed)

    def _file(self, blocks: tuple[Block, ...], state: State, action: Action, observed: Observed) -> None:
        """File a physics outcome in the relational learner's outcome model."""
        if self.relational:
            features = put_features({b.name: b for b in blocks}, state, action, self.scene.goal)
            self.model.file(features, blocks, state, action, observed)

    def _physics_trials(self) -> int:
        return sum(count_of(env, "physics_trials", "environment") for env in self._envs.values()) \
            + self._survey_physics

    def _kb(self, blocks: tuple[Block, ...], *, held: bool = True) -> KnowledgeBase:
        """The KB of now: known rules physics has not contradicted, learned rules, causal laws and
        success rates, and (``held``) the rules held at checkpoints (``adopt_rules``)."""
        provisional = self._provisional if held else []
        return KnowledgeBase(blocks, self._known_now() + self.learned + provisional + self.laws + self.rates)

    def _cached_legal(self, kb_of: Callable[[], KnowledgeBase]
                      ) -> tuple[Callable[[State], list[Action]], dict[State, list[Action]]]:
        """A state's legal puts under ``kb_of()``, each state solved once (one list per state until
        the cache, also returned, is cleared)."""
        cache: dict[State, list[Action]] = {}

        def legal(state: State) -> list[Action]:
            if state not in cache:
                try:
                    cache[state] = kb_of().legal_actions(state)
                except ValueError as exc:  # physics left a configuration outside the vocabulary
                    self._faults.append(f"state outside the vocabulary: {exc}")
                    cache[state] = []  # the episode ends there
            return cache[state]

        return legal, cache

    def _env(self, blocks: tuple[Block, ...]) -> Environment:
        sig = signature(blocks)
        if sig not in self._envs:  # the scenario's own scene tells the observer of every failed put
            own = blocks == tuple(self.scene.blocks)
            self._envs[sig] = CheckedEnvironment(self.make_env(blocks), self.observer if own else None)
        return self._envs[sig]

    def _hooks(self, blocks: tuple[Block, ...]) -> FeedbackHooks | None:
        if self.make_feedback is None or not getattr(self.combiner, "uses_feedback", False):
            return None  # nobody listens (no combiner is env-only): the trainer would only cost effort
        sig = signature(blocks)
        if sig not in self._feedback:
            hooks = self.make_feedback(blocks)
            if self.relational and self._feedback:
                # the relational learner's H is over attribute literals, which mean the same in every
                # variation: one human model for them all (each variation still has its own trainer)
                hooks = replace(hooks, human=next(iter(self._feedback.values())).human)
            self._feedback[sig] = hooks
        return self._feedback[sig]

    def _variation(self) -> tuple[Block, ...]:
        """The scene's blocks with attributes drawn at random from the space (Algorithm 1)."""
        picks = self.rng.integers(len(self._combos), size=len(self.scene.blocks))
        return tuple(Block(b.name, *self._combos[int(i)]) for b, i in zip(self.scene.blocks, picks))

    def _evidence(self) -> tuple[dict[Cell, int], dict[Cell, int]]:
        """Observed successes and failures per cell, over every physics-executed put onto a block."""
        return self.model.cells() if self.relational else self._memory_cells(self.state)

    def _on_episode(self, _episode: int, reward: float) -> None:
        if not finite_number(reward):
            raise ValueError(f"on_episode: an episode's reward must be a finite number, got {reward!r}")
        self._rewards.append(float(reward))
        self._episode += 1
        self.observer.set_time(episode=self._episode)

    def _finish(self, result: LoopResult) -> LoopResult:
        learned = revision.replacements(self.learned, self._revised.values(), self._failed_tests(), self._judged)
        learned = [replace(r, comments=(*r.comments, self._trial_notes[r.text])) if r.text in self._trial_notes
                   else r for r in learned]
        result.learned_rules = learned + list(self.laws) + list(self.rates)  # what learned.lp holds
        result.success_rates, result.rate_trials, result.replans = self.rates_on, self._rate_trials, self._replans
        result.survey_trials = self._survey_trials
        result.revised_rules = [r.as_dict() for r in self._revised.values()]
        result.revision_trials = self._revision_trials
        result.refutation_trials = self._refutation_trials
        result.final_known = self._known_now()
        result.physics_trials = self._physics_trials()
        result.learner = self._learner_name
        result.physics_failures = sum(record.failures for _key, record in self.memory.items())
        result.learning_trials = self.budget.spent
        result.physics_budget = self.budget.limit
        result.physics_budget_reached = self.budget.reached
        result.predicted_puts = sum(getattr(ex, "predicted", 0) for ex in self._sources)
        result.advice_vetoes = sum(getattr(ex, "vetoes", 0) for ex in self._sources)
        result.rule_history = list(self._history)
        result.episodes = self._episode
        result.feedback_signals = sum(h.signals_given() for h in self._feedback.values())
        result.episode_rewards = list(self._rewards)
        result.episode_goals = list(self._goals)
        result.scene_episodes = list(self._scene_episodes)
        result.utility_rows = self.utility.rows()
        result.faults = self._faults + [f for ex in self._sources for f in ex.faults]
        return result


def _child_rng(rng: np.random.Generator) -> np.random.Generator:
    """An independent stream spawned from ``rng`` (its own draws are left as they were)."""
    try:
        return rng.spawn(1)[0]
    except (AttributeError, TypeError, ValueError):  # a generator without a seed sequence
        return np.random.default_rng(0)
