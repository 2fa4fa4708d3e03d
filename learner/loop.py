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

``ClosedLoop(...).run()`` is the Python API the CLI and the bench runner call
(through ``tabletop.closed_loop``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace

import numpy as np

from kb.errors import SolveTimeout
from kb.features import put_features
from kb.knowledge_base import KnowledgeBase
from kb.rules import format_rules
from kb.types import TABLE, Action, Attributes, Block, Rule, State, put_error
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
from learner.induction import induce
from learner.memory import Observed, Signature, TransitionMemory, signature
from learner.outcomes import OutcomeModel
from learner.protocol import Environment, NullObserver, Observer, SceneLike
from learner.qlearning import Policy, learn_policy
from learner.relational import RelationalSource, learn_relational
from learner.transitions import FeedbackHooks, PhysicsBudget, TransitionSource
from learner.utility import Cell, UtilityTable

# physics trials between two notes of the rules learned so far (for trials_to_rules): 10, growing
# by a quarter past 40 (a tabular run spends tens of thousands)
CHECKPOINT_TRIALS = 10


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
    # (physics trials so far, the rules induction would give then): at an episode's end every
    # CHECKPOINT_TRIALS physics trials or more, and after each scene
    rule_history: list[tuple[int, tuple[str, ...]]] = field(default_factory=list)


class ClosedLoop:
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
        self.make_env = make_env
        self.known = tuple(known_rules)
        self.config = config or LearningConfig()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.make_feedback = make_feedback
        self.combiner = combiner
        self.learn = learn or learn_policy
        self.observer = observer or NullObserver()
        self.memory = TransitionMemory()
        self.relational = learn is None and self.config.learner_kind == "relational"
        self._learner_name = "custom" if learn is not None else self.config.learner_kind
        self.model = OutcomeModel(max_literals=self.config.max_literals, verify_trials=self.config.verify_trials,
                                  state_literals=self.config.rule_language == "state")
        self.explorer = Explorer(self.config.exploration, self.model)
        self.budget = PhysicsBudget(self.config.physics_budget)
        self._history: list[tuple[int, tuple[str, ...]]] = []
        self._next_checkpoint = 0
        self._candidates: set[Cell] = set()  # Algorithm 1's candidates of earlier rounds
        self.utility = UtilityTable()
        self.learned: list[Rule] = []
        self.laws: list[Rule] = []  # causal laws of the learned rules' failures (CONTRACT 2c, ``learner.causal``)
        self._envs: dict[Signature, Environment] = {}
        self._feedback: dict[Signature, FeedbackHooks] = {}
        self._episode = 0
        self._rewards: list[float] = []
        self._goals: list[bool | None] = []
        self._faults: list[str] = []
        self._sources: list[TransitionSource] = []
        self._unproven = False  # the last planning ended without a proof (timeout or incomplete bound)
        self._combos = [Attributes(c, s, z) for c in scene.space.colors for s in scene.space.shapes
                        for z in scene.space.sizes]
        # what a learned rule must forbid something new among: the space, and the scene's own blocks
        # (a [space] may leave out the values of the scene's blocks)
        self._judged = list(dict.fromkeys([*self._combos, *(b.attrs for b in scene.blocks)]))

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
        if plan is None:  # the initial KB already proves the goal unreachable (or timed out)
            result.goal_reachable = self._unproven
            return self._finish(result)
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
            self.observer.log_rules(format_rules(list(self.known) + self.learned + self.laws))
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
        table = UtilityTable()
        for blocks in scenes:
            kb = self._kb(blocks)
            legal_cache: dict[State, list[Action]] = {}

            def legal(state: State, kb=kb, cache=legal_cache) -> list[Action]:
                if state not in cache:
                    try:
                        cache[state] = kb.legal_actions(state)
                    except ValueError as exc:  # physics left a configuration outside the vocabulary
                        self._faults.append(f"state outside the vocabulary: {exc}")
                        cache[state] = []  # the episode ends there
                return cache[state]

            hooks = self._hooks(blocks)
            human = hooks.human if hooks else None

            def progress(values_now, blocks=blocks, done=table) -> None:
                """Note the rules induction would give now, every ``CHECKPOINT_TRIALS`` physics trials or more."""
                trials = self._physics_trials()
                if trials < self._next_checkpoint:
                    return
                partial = UtilityTable()
                partial.merge(done)
                partial.add_policy(values_now(), blocks, per_state=self.relational)
                self._history.append((trials, self._rules_now(partial)))
                self._next_checkpoint = max(trials + CHECKPOINT_TRIALS, int(trials * 1.25))

            if self.relational:
                source = RelationalSource(self._env(blocks), blocks, self.scene.goal, self.memory, self.model,
                                            self.budget, feedback=hooks, observer=self.observer)
                policy = learn_relational(self.scene.initial, self.scene.goal, legal, source, config, self.rng,
                                          n_blocks=len(blocks), explorer=self.explorer, combiner=self.combiner,
                                          human=human, on_episode=self._on_episode, on_progress=progress)
            else:
                source = TransitionSource(self._env(blocks), blocks, self.scene.goal, self.memory, mode=config.physics,
                                    feedback=hooks, observer=self.observer, budget=self.budget)
                extra = {"on_progress": progress} if self.learn is learn_policy else {}  # plug-ins need not take it
                policy = self.learn(self.scene.initial, self.scene.goal, legal, source, config, self.rng,
                                    n_blocks=len(blocks), combiner=self.combiner, human=human,
                                    on_episode=self._on_episode, **extra)
            self._sources.append(source)
            self._goals.extend(getattr(policy, "episode_goals", None) or [None] * policy.episodes)
            table.add_policy(policy.q, blocks, per_state=self.relational)
            first = self._episode - policy.episodes
            self.observer.log_series("learning/curves/reward", range(first, self._episode),
                                     policy.episode_rewards)
            self._history.append((self._physics_trials(), self._rules_now(table)))
            if self.budget.reached:
                break  # learning stops; the rules learned so far are kept
        self.utility.merge(table)
        self.observer.log_utility_table(self.utility.rows())
        self._induce(round_)

    def _rules_now(self, table: UtilityTable) -> tuple[str, ...]:
        """The rules induction would give from the evidence so far, under the config's rule source
        (no verification trials)."""
        utility = UtilityTable()
        utility.merge(self.utility)
        utility.merge(table)
        candidates, blockers, failing = self._split_evidence(utility)
        induced = induce(candidates, blockers, utility.view(self.state).utility, failing,
                         max_literals=self.config.max_literals, blocked_by=BLOCKED_BY[self.config.rule_source],
                         state=self.state)
        rules = self._merge([r.rule(scenes=utility.scenes, round_=0) for r in induced])
        return tuple(sorted(r.text for r in rules))

    def _induce(self, round_: int) -> None:
        """Candidates that physics confirmed -> general rules that contradict no observed success.

        A cell counts as observed to succeed when at least half of its physics trials
        succeeded, and as confirmed failing when most of them failed: physics with
        contact noise can, rarely, balance a block where it normally falls. That is the
        ``gated`` rule source; ``physics`` takes every cell confirmed failing as a candidate,
        ``utility`` the table's strongly negative rows with its other rows as blockers and no
        verification (``evidence.rule_evidence``).
        """
        self._verify_surprises()
        candidates, blockers, failing = self._split_evidence()
        self._candidates.update(candidates)
        induced = induce(candidates, blockers, self.utility.view(self.state).utility, failing,
                         max_literals=self.config.max_literals, blocked_by=BLOCKED_BY[self.config.rule_source],
                         state=self.state)
        rules = [r.rule(scenes=self.utility.scenes, round_=round_) for r in induced]
        self.learned = self._merge(rules)
        failures = failures_from_model(self.model) if self.relational else failures_from_memory(self.memory)
        self.laws = learn_laws(failures, self.learned)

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
        return context_dependent(*memory_cells(self.memory, True))

    def _merge(self, rules: list[Rule]) -> list[Rule]:
        successes, failures = self._evidence()  # the contexts physics met: where rules about the state apply
        contexts = sorted({c for c in (*successes, *failures) if c.target is not None and not c.on_table},
                          key=Cell.sort_key)
        return merge_rules(rules, self.known, self._judged, contexts)

    def _split_evidence(self, utility: UtilityTable | None = None) -> tuple[list[Cell], list[Cell], dict[Cell, int]]:
        """(candidates, blockers, failure counts): ``evidence.rule_evidence`` under the config's rule
        source, over this run's evidence and utility table."""
        successes, failures = self._evidence()
        table = (utility or self.utility).view(self.state)
        return rule_evidence(self.config.rule_source, successes, failures, table.utility,
                             table.candidates(self.config.threshold), self._candidates)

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
            blocks = tuple(Block(name, c, s, z) for name, c, s, z in sig)
            if Cell.of(action, {b.name: b for b in blocks}, state if self.state else None) not in suspects:
                continue
            env = self._env(blocks)
            for _ in range(trials - count):
                if self.budget.reached or env.reset(state) != state or put_error(state, action) is not None:
                    break
                outcome = env.execute(action)
                self.budget.spent += 1
                self._store(blocks, state, action, Observed.from_outcome(outcome))

    # -- physics -----------------------------------------------------------------------------
    def _execute(self, plan: list[Action], kb: KnowledgeBase, result: LoopResult) -> bool:
        """Run a plan from the initial state in physics; stop at the first failure."""
        env = self._env(self.scene.blocks)
        state = env.reset(self.scene.initial)
        for i, action in enumerate(plan):
            self.observer.set_time(step=i)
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
                self.observer.log_failure(str(action), outcome.expected.atoms(), outcome.state_after.atoms(),
                                          action.block)
                self.observer.capture(env, f"failure of {action}")
                return False
            state = outcome.state_after
        self.observer.capture(env, "end of plan")
        return self.scene.goal.satisfied(state)

    # -- helpers -----------------------------------------------------------------------------
    def _plan(self, kb: KnowledgeBase, label: str) -> list[Action] | None:
        """The KB's shortest plan; None when it proves the goal unreachable (or the solver timed out)."""
        try:
            result = kb.plan(self.scene.initial, self.scene.goal)
        except SolveTimeout as exc:
            self._faults.append(f"{label}: {exc}")
            self._unproven = True
            return None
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
        if self.relational:
            features = put_features({b.name: b for b in blocks}, state, action, self.scene.goal)
            self.model.file(features, blocks, state, action, observed)

    def _physics_trials(self) -> int:
        return sum(env.physics_trials for env in self._envs.values())

    def _kb(self, blocks: tuple[Block, ...]) -> KnowledgeBase:
        return KnowledgeBase(blocks, list(self.known) + self.learned + self.laws)

    def _env(self, blocks: tuple[Block, ...]) -> Environment:
        sig = signature(blocks)
        if sig not in self._envs:
            self._envs[sig] = self.make_env(blocks)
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
        return self.model.cells() if self.relational else memory_cells(self.memory, self.state)

    def _on_episode(self, _episode: int, reward: float) -> None:
        self._rewards.append(reward)
        self._episode += 1
        self.observer.set_time(episode=self._episode)

    def _finish(self, result: LoopResult) -> LoopResult:
        result.learned_rules = list(self.learned) + list(self.laws)  # what learned.lp holds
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
        result.feedback_signals = sum(int(h.trainer.signals_given) for h in self._feedback.values())
        result.episode_rewards = list(self._rewards)
        result.episode_goals = list(self._goals)
        result.utility_rows = self.utility.rows()
        result.faults = self._faults + [f for ex in self._sources for f in ex.faults]
        return result
