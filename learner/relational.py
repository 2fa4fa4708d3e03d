"""Relational Q-learning: states and puts described by the KB's relational features.

The paper's learner (``learner.qlearning``) keys its Q-table and its transition memory by
the whole concrete state, so at 8 blocks almost every step is a new MuJoCo put. Here, as
relational RL does (Dzeroski, De Raedt & Driessens 2001; Sridharan, Devarakonda & Gupta
2016), both are keyed by features:

* the Q-function by ``(state shape, put features, the moved block's level)``: the state's
  shape is its sorted tower heights plus, for ``tower``/``on`` goals, how many goal
  relations hold; the put's features are ``kb.features.PutFeatures`` (moved and target
  attributes, the target's support and level, whether the put builds the goal). One update
  moves the value of every concrete put that shares them. The step size is
  ``max(alpha, 1/n)`` for a key's n-th update (a sample average until it reaches alpha):
  shared keys are met at very different rates, and with the paper's alpha = 0.01 a put
  met once would stay near 0 while a common one reaches -100, so Algorithm 1 would only
  ever see the commonest failure as a state's worst action;
* the outcomes by the abstract transition (``learner.outcomes.OutcomeModel``): a put runs in
  MuJoCo only when its transition is new and the rule language cannot settle it, or its
  trials disagree (``RelationalSource``).

Actions are still only those the knowledge base allows, and Algorithm 1 still reads the
learned policy: ``Policy.q`` holds, for every concrete state visited, the values of the
legal puts whose features were updated, so ``UtilityTable.add_policy`` works unchanged.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from feedback.policies import draw_action
from kb.features import PutFeatures, StateView, attributes
from kb.types import Action, Block, Goal, State
from learner.config import LearningConfig
from learner.exploration import Explorer
from learner.memory import Observed, TransitionMemory
from learner.outcomes import OutcomeModel, apply_role
from learner.protocol import Environment, Observer
from learner.qlearning import Policy, Progress, q_learning
from learner.transitions import FeedbackHooks, PhysicsBudget, TransitionSource


class RelationalSource(TransitionSource):
    """Answers the learner's puts from the outcome model, and from MuJoCo only when it must.

    An answer from the model is no physics trial and no trainer watches it (``replayed``).
    Puts whose outcome cannot be carried to another state (a failure that moved other blocks)
    fall back to the concrete per-state memory of the paper's ``cached`` mode.
    """

    def __init__(self, env: Environment, blocks: tuple[Block, ...], goal: Goal, memory: TransitionMemory,
                 model: OutcomeModel, budget: PhysicsBudget, *, feedback: FeedbackHooks | None = None,
                 observer: Observer | None = None, heed_advice: str = LearningConfig.heed_advice) -> None:
        super().__init__(env, blocks, goal, memory, mode="cached", feedback=feedback, observer=observer,
                         budget=budget)
        self.heed_advice = heed_advice  # LearningConfig.heed_advice
        self.blocks = {b.name: b for b in blocks}
        self.attributes = attributes(self.blocks)  # shared by the features of every state
        self.model = model
        self.predicted = 0   # puts answered by the model
        self._views: dict[State, StateView] = {}  # states met again reuse their view (bounded)
        self._keep = described_states(len(self.blocks))

    def features(self, state: State, action: Action) -> PutFeatures:
        view = self._views.get(state)
        if view is None:
            if len(self._views) >= self._keep:
                self._views.clear()
            view = self._views[state] = StateView(self.attributes, state, self.goal)
        return view.features(action)

    def _heeds(self, state: State, action: Action) -> bool:
        """``where-failed``: a "no" stops the put only where physics has seen its attributes fail."""
        return self.heed_advice == "always" or self.model.has_failed(self.features(state, action))

    def step(self, state: State, action: Action) -> Observed:
        features = self.features(state, action)
        prediction = self.model.predict(features)
        if prediction is not None:
            after = state.apply(action) if prediction.succeeded else apply_role(state, action, prediction.role)
            reached = self.goal.satisfied(after)
            reward = self.model.rewards.get((prediction.succeeded, reached))
            if reward is not None:  # a reward never observed for such an outcome is no prediction
                self.replayed = True
                self.predicted += 1
                return Observed(after, reward, prediction.succeeded, reached)
        before = self.env.physics_trials
        observed = super().step(state, action)  # the concrete memory, else MuJoCo (within the budget)
        if self.env.physics_trials > before:
            realised = self._realised.get(state, state)  # the layout physics really held
            self.record(realised, action, observed, features if realised == state else None)
        return observed

    def record(self, state: State, action: Action, observed: Observed, features: PutFeatures | None = None) -> None:
        """File one physics outcome under its abstract transition."""
        self.model.file(features or self.features(state, action), self.blocks.values(), state, action, observed)


DESCRIBED_STATES = 4000  # states whose put features one scene's learning keeps at once, at most ...
DESCRIBED_PUTS = 100_000  # ... and puts over those states: 1,000 states of 10 blocks (100 puts each)


def described_states(n_blocks: int) -> int:
    """How many states' descriptions a cache keeps: ``DESCRIBED_STATES``, fewer for large scenes so the
    puts described stay within ``DESCRIBED_PUTS`` (a state met again is described again: same result)."""
    puts = max(1, n_blocks * n_blocks)  # onto every other block and the table
    return max(250, min(DESCRIBED_STATES, DESCRIBED_PUTS // puts))


def state_shape(goal: Goal, state: State) -> tuple:
    """The Q-function's view of a state: sorted tower heights, and the goal relations that hold."""
    heights = tuple(sorted((len(t) for t in state.towers()), reverse=True))
    if goal.kind == "stack_all":
        return heights
    have = state.as_dict()
    return heights, sum(have.get(b) == loc for b, loc in goal.on_relations())


def learn_relational(initial: State, goal: Goal, legal: Callable[[State], list[Action]], source: RelationalSource,
                     config: LearningConfig, rng: np.random.Generator, *, n_blocks: int, explorer: Explorer,
                     combiner=None, human=None, on_episode: Callable[[int, float], None] | None = None,
                     on_progress: Progress | None = None, readout: Callable[[State], list[Action]] | None = None
                     ) -> Policy:
    """Q-learning over relational features for one scene; stops early, with what it learned so far,
    when the physics budget runs out (``source.budget.reached``). ``readout``: the puts of a state
    whose values the policy gives Algorithm 1 (default ``legal``'s; ``RelationalValues``)."""
    values = RelationalValues(source, goal, legal, explorer, config.alpha, readout)
    if human is not None:  # the trainer's H kept by the put's features, generalised over their literals
        human.key, human.keys, human.features = values.feedback_key, values.feedback_keys, values.feedback_features
    return q_learning(initial, goal, legal, source, config, rng, values, n_blocks=n_blocks, combiner=combiner,
                      human=human, on_episode=on_episode, on_progress=on_progress)


class RelationalValues:
    """Q-values keyed by ``(state shape, put features, the moved block's level)``.

    The step size is ``max(alpha, 1/n)`` for a key's n-th update. Exploring (probability
    epsilon), the ``Explorer`` picks the put; exploiting, the combiner does (its own epsilon 0).
    """

    def __init__(self, source: RelationalSource, goal: Goal, legal: Callable[[State], list[Action]],
                 explorer: Explorer, alpha: float, readout: Callable[[State], list[Action]] | None = None) -> None:
        self.source, self.goal, self.legal, self.explorer, self.alpha = source, goal, legal, explorer, alpha
        # the puts whose values Algorithm 1 reads (``table``): the legal ones, or, while rules are held
        # (``adopt_rules``), those the KB allows without them, so a held rule keeps its evidence
        self.readout = readout or legal
        self.q: dict[tuple, float] = {}
        self.visits: dict[tuple, int] = {}
        self.visited: dict[State, None] = {}  # the states a put was chosen in, for Algorithm 1
        # per state: (its puts' Q keys, features, each put's key, the keys' numbers, their feedback keys once
        # asked for), and the list of puts they describe
        self._described: dict[State, tuple[tuple[list[tuple], list[PutFeatures], dict[Action, tuple], np.ndarray,
                                                 list[tuple | None]], list[Action]]] = {}
        self._keep = described_states(len(source.blocks))
        # Every Q key described gets a number, and ``_values`` mirrors ``q`` by number (0.0 where ``q`` has
        # none; ``_updated``: where it has one), so a state's row is one numpy take, not a dict lookup (a
        # tuple hash) per put; ``table`` keeps each visited state's readout as numbers (the puts' keys
        # never change), so Algorithm 1's readouts describe no state again
        self._numbers: dict[tuple, int] = {}
        self._values = np.zeros(1024)
        self._updated = np.zeros(1024, dtype=bool)
        self._readouts: dict[State, tuple[list[Action], np.ndarray]] = {}

    def describe(self, state: State, actions: list[Action]
                 ) -> tuple[list[tuple], list[PutFeatures], dict, np.ndarray, list[tuple | None]]:
        """The Q keys and features of a state's legal puts, each put's key, the keys' numbers
        (``_numbers``), and a place for their ``feedback_keys``. ``legal`` gives the same list per state
        until rules held at a checkpoint change it (``adopt_rules``): a new list describes the state again."""
        entry = self._described.get(state)
        if entry is None or entry[1] is not actions:
            if len(self._described) >= self._keep:
                self._described.clear()  # a bound on memory: states are described again when met again
            keys, features = self._keys(state, actions)
            entry = self._described[state] = (keys, features, dict(zip(actions, keys)), self._number(keys), [None]), actions
        return entry[0]

    def _number(self, keys: list[tuple]) -> np.ndarray:
        """The numbers of ``keys``, new keys numbered in turn (``_values`` and ``_updated`` grown to match)."""
        numbers = self._numbers
        out = np.array([numbers.setdefault(k, len(numbers)) for k in keys], dtype=np.intp)
        if len(numbers) > len(self._values):
            size = max(2 * len(self._values), len(numbers))
            self._values = np.concatenate([self._values, np.zeros(size - len(self._values))])
            self._updated = np.concatenate([self._updated, np.zeros(size - len(self._updated), dtype=bool)])
        return out

    def _keys(self, state: State, actions: list[Action]) -> tuple[list[tuple], list[PutFeatures]]:
        view = StateView(self.source.attributes, state, self.goal)
        shape = state_shape(self.goal, state)
        features = [view.features(a) for a in actions]
        # plain tuples of strings hash fast (a frozen dataclass rehashes its fields on every lookup)
        keys = [(shape, f.moved, f.target, f.context.support, f.context.level, f.goal_support,
                 view.levels[a.block]) for f, a in zip(features, actions)]
        return keys, features

    def _key(self, state: State, action: Action) -> tuple:
        """The Q key of a put, also of one not legal now (a late signal about a put that rules held
        since forbid, or Algorithm 1's readout of one)."""
        key = self.describe(state, self.legal(state))[2].get(action)
        return key if key is not None else self._keys(state, [action])[0][0]

    def row(self, state: State, actions: list[Action]) -> np.ndarray:
        numbers = self.describe(state, actions)[3]  # first: describing may grow ``_values``
        return self._values[numbers]  # q.get(k, 0.0) of each put's key, a new array

    def choose(self, state, actions, q, h, delta, epsilon, combiner, rng) -> int:
        self.visited[state] = None
        features = self.describe(state, actions)[1]
        if h.any() or delta.any():  # the trainer's feedback weighs exploring too (policy shaping's labels)
            explore = self.explorer.distribution(features)
            return draw_action(rng, combiner, q, h, delta, epsilon, explore)
        # without feedback on these puts the same distribution, drawn in two steps (as runs without a
        # trainer always were, so they repeat exactly)
        if rng.random() < epsilon:  # explore: uniformly, or where the explanations are tested
            return self.explorer.explore(features, rng)
        return draw_action(rng, combiner, q, h, delta, 0.0)

    def feedback_key(self, state: State, action: Action) -> tuple:
        """What the human model keeps the trainer's feedback by: the put's features (moved and target
        attributes, the target's support and level, whether it builds the goal), not the state."""
        return self._key(state, action)[1:6]

    def feedback_keys(self, state: State, actions: list[Action]) -> tuple[tuple, ...]:
        """``feedback_key`` of each of a state's legal puts, from one description of the state: one tuple
        per description, handed again while it is kept (the human model finds its row by it)."""
        described = self.describe(state, actions)
        kept = described[4]
        if kept[0] is None:
            kept[0] = tuple(k[1:6] for k in described[0])
        return kept[0]

    def feedback_features(self, state: State, action: Action) -> frozenset:
        """What H-hat generalises over: the rule language's literals of the put, and whether it builds the goal."""
        features = self.source.features(state, action)
        return self.source.model.literals(features) | {("goal_support", features.goal_support)}

    def update(self, state: State, action: Action, target: float) -> None:
        key = self._key(state, action)
        old = self.q.get(key, 0.0)
        n = self.visits[key] = self.visits.get(key, 0) + 1
        new = self.q[key] = old + max(self.alpha, 1.0 / n) * (target - old)
        number = self._number([key])[0]
        self._values[number] = new
        self._updated[number] = True

    def table(self) -> dict[State, dict[Action, float]]:
        """Algorithm 1 reads a policy per concrete state: the learned values of each visited state's puts."""
        rows: dict[State, dict[Action, float]] = {}
        for state in self.visited:
            actions = self.readout(state)
            numbers = self._readout_numbers(state, actions)
            updated = self._updated[numbers].tolist()
            if not any(updated):
                continue
            # the values of the puts whose keys ``q`` has, in the order of ``actions`` (floats, as in ``q``)
            row = {a: v for a, v, u in zip(actions, self._values[numbers].tolist(), updated) if u}
            rows[state] = row
        return rows

    def _readout_numbers(self, state: State, actions: list[Action]) -> np.ndarray:
        """The key numbers of the readout's puts in ``state``, kept per state while its list is the same (a
        put's key depends on the state and the put alone: the same keys as ``_key`` gives each)."""
        kept = self._readouts.get(state)
        if kept is not None and kept[0] is actions:
            return kept[1]
        described = self._described.get(state)
        if described is not None and described[1] is actions:
            numbers = described[0][3]
        else:
            numbers = self._number(self._keys(state, actions)[0])
        self._readouts[state] = (actions, numbers)
        return numbers
