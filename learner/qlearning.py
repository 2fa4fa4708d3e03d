"""Q-learning over the actions the knowledge base allows (paper, section 3.3).

States are block configurations, actions the puts that ``KnowledgeBase.legal_actions``
allows in them; an episode runs from the scene's initial state to the goal or
the step cap. Exploration is epsilon-greedy with a linear decay
(``LearningConfig.epsilon``); with a combiner, action choice and the learning
target mix in the human-reward model as the combiner says. A put the trainer's advice
stopped (``Observed.vetoed``) takes a step of the episode and updates nothing.

``q_learning`` is the loop both learners share; what the values are keyed by, how a put
is chosen and how a value is updated is its ``Values``. ``TabularValues`` is the paper's
table over concrete states (``learn_policy``); ``learner.relational`` keys them by
relational features.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from feedback import make_combiner
from feedback.policies import draw_action
from kb.types import Action, Goal, State
from learner.combiner_calls import check_signatures, checked_bootstrap, checked_target
from learner.config import LearningConfig
from learner.protocol import REWARD_SCALE
from learner.transitions import BudgetSpent, TransitionSource


@dataclass
class Policy:
    """A learned Q-table (only updated entries) and the per-episode returns."""

    q: dict[State, dict[Action, float]] = field(default_factory=lambda: defaultdict(dict))
    episode_rewards: list[float] = field(default_factory=list)
    episode_goals: list[bool] = field(default_factory=list)  # whether each episode ended in the goal
    episodes: int = 0

    def value(self, state: State, action: Action) -> float:
        return self.q.get(state, {}).get(action, 0.0)


class Values(Protocol):
    """What a Q-learner keeps: values of puts, how it chooses and updates them."""

    def row(self, state: State, actions: list[Action]) -> np.ndarray:
        """The values of ``actions`` in ``state``."""

    def choose(self, state: State, actions: list[Action], q: np.ndarray, h: np.ndarray, delta: np.ndarray,
               epsilon: float, combiner, rng: np.random.Generator) -> int:
        """The index of the put to take."""

    def update(self, state: State, action: Action, target: float) -> None:
        """Move the value of the put towards ``target``."""

    def table(self) -> Mapping[State, Mapping[Action, float]]:
        """State -> put -> value, for Algorithm 1 (the states the learner visited)."""


class TabularValues:
    """The paper's Q-table: one value per concrete state and put, step size ``alpha``; the
    combiner's behaviour policy explores (epsilon-greedy on its mix of Q and H)."""

    def __init__(self, alpha: float) -> None:
        self.alpha = alpha
        self.q: dict[State, dict[Action, float]] = defaultdict(dict)

    def row(self, state: State, actions: list[Action]) -> np.ndarray:
        values = self.q.get(state, {})
        return np.array([values.get(a, 0.0) for a in actions])

    def choose(self, state, actions, q, h, delta, epsilon, combiner, rng) -> int:
        return draw_action(rng, combiner, q, h, delta, epsilon)

    def update(self, state: State, action: Action, target: float) -> None:
        old = self.q.get(state, {}).get(action, 0.0)
        self.q[state][action] = old + self.alpha * (target - old)

    def table(self) -> Mapping[State, Mapping[Action, float]]:
        return self.q


Progress = Callable[[Callable[[], Mapping[State, Mapping[Action, float]]]], None]


def human_rows(human, state: State, actions: list[Action]) -> tuple[np.ndarray, np.ndarray]:
    """H-hat and Griffith's Delta for each action (zeros without a trainer)."""
    if human is None:
        zeros = np.zeros(len(actions))
        return zeros, zeros
    return human.arrays(state, actions)


def learn_policy(initial: State, goal: Goal, legal: Callable[[State], list[Action]], source: TransitionSource,
                 config: LearningConfig, rng: np.random.Generator, *, n_blocks: int,
                 combiner=None, human=None, on_episode: Callable[[int, float], None] | None = None,
                 on_progress: Progress | None = None) -> Policy:
    """Tabular Q-learning for one scene. ``legal`` gives the KB-allowed puts in a state (cache it).

    ``combiner`` defaults to ``env-only`` (epsilon-greedy on Q, the environment's reward).
    """
    return q_learning(initial, goal, legal, source, config, rng, TabularValues(config.alpha), n_blocks=n_blocks,
                      combiner=combiner, human=human, on_episode=on_episode, on_progress=on_progress)


def q_learning(initial: State, goal: Goal, legal: Callable[[State], list[Action]], source: TransitionSource,
               config: LearningConfig, rng: np.random.Generator, values: Values, *, n_blocks: int,
               combiner=None, human=None, on_episode: Callable[[int, float], None] | None = None,
               on_progress: Progress | None = None) -> Policy:
    """Episodes of Q-learning for one scene, the values kept by ``values``.

    A physics budget, once spent (``BudgetSpent`` from the source), ends learning with what
    it learned so far. ``on_progress(table)`` is called after every put physics executed and after
    every episode, with a function that gives the values learned so far as Algorithm 1 reads them
    (called only when needed).
    """
    combiner = combiner if combiner is not None else make_combiner("env-only", {})
    check_signatures(combiner)
    combiner.start_learning(reward_scale=REWARD_SCALE)  # beta anneals within this run, as epsilon does
    policy = Policy()
    cap = config.step_cap(n_blocks)
    try:
        for episode in range(config.episodes):
            epsilon = config.epsilon(episode)
            state = initial
            source.start_episode(initial)
            total = 0.0
            for _ in range(cap):
                if goal.satisfied(state):
                    break
                actions = legal(state)
                if not actions:
                    break
                q = values.row(state, actions)
                h, delta = human_rows(human, state, actions)
                action = actions[values.choose(state, actions, q, h, delta, epsilon, combiner, rng)]
                observed = source.step(state, action)
                if observed.vetoed:  # the trainer said "no" first: nothing happened, nothing to learn from
                    continue
                reward = observed.reward
                h_value = human.h(state, action) if human is not None else 0.0
                target = checked_target(combiner, reward, h_value)
                nxt = observed.next_state
                if not observed.goal_reached:
                    next_actions = legal(nxt)
                    if next_actions:
                        target += config.gamma * checked_bootstrap(combiner, values.row(nxt, next_actions),
                                                                   human_rows(human, nxt, next_actions)[0])
                values.update(state, action, target)
                if not source.replayed:  # one sample per put physics executed and the trainer could judge
                    combiner.observe(reward, h_value, human is not None and human.count(state, action) > 0)
                    if on_progress is not None:
                        on_progress(values.table)
                total += reward
                state = nxt
            source.end_episode()
            combiner.end_episode()
            policy.episode_rewards.append(total)
            policy.episode_goals.append(goal.satisfied(state))
            policy.episodes += 1
            if on_episode is not None:
                on_episode(episode, total)
            if on_progress is not None:
                on_progress(values.table)
    except BudgetSpent:
        pass
    policy.q = values.table()
    return policy
