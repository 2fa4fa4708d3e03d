"""Tabular Q-learning over the actions the knowledge base allows (paper, section 3.3).

States are block configurations, actions the puts that ``KnowledgeBase.legal_actions``
allows in them; an episode runs from the scene's initial state to the goal or
the step cap. Exploration is epsilon-greedy with a linear decay
(``LearningConfig.epsilon``); with a combiner, action choice and the learning
target mix in the human-reward model as the combiner says.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from feedback import make_combiner
from kb.types import Action, Goal, State
from learner.config import LearningConfig
from learner.executor import BudgetSpent, Executor


@dataclass
class Policy:
    """A learned Q-table (only updated entries) and the per-episode returns."""

    q: dict[State, dict[Action, float]] = field(default_factory=lambda: defaultdict(dict))
    episode_rewards: list[float] = field(default_factory=list)
    episodes: int = 0

    def value(self, state: State, action: Action) -> float:
        return self.q.get(state, {}).get(action, 0.0)


def human_rows(human, state: State, actions: list[Action]) -> tuple[np.ndarray, np.ndarray]:
    """H-hat and Griffith's Delta for each action (zeros without a trainer)."""
    if human is None:
        zeros = np.zeros(len(actions))
        return zeros, zeros
    return human.arrays(state, actions)


def learn_policy(initial: State, goal: Goal, legal: Callable[[State], list[Action]], executor: Executor,
                 config: LearningConfig, rng: np.random.Generator, *, n_blocks: int,
                 combiner=None, human=None, on_episode: Callable[[int, float], None] | None = None) -> Policy:
    """Q-learning for one scene. ``legal`` gives the KB-allowed puts in a state (cache it).

    ``combiner`` defaults to ``env-only`` (epsilon-greedy on Q, the environment's reward).
    """
    combiner = combiner if combiner is not None else make_combiner("env-only", {})
    combiner.start_learning()  # beta anneals within this run, as epsilon does
    policy = Policy()
    cap = config.step_cap(n_blocks)
    try:  # a physics budget, once spent, ends learning with what it learned so far
        for episode in range(config.episodes):
            epsilon = config.epsilon(episode)
            state = initial
            executor.start_episode(initial)
            total = 0.0
            for _ in range(cap):
                if goal.satisfied(state):
                    break
                actions = legal(state)
                if not actions:
                    break
                q = np.array([policy.value(state, a) for a in actions])
                h, delta = human_rows(human, state, actions)
                probs = combiner.action_probabilities(q, h, delta, epsilon)
                action = actions[int(rng.choice(len(actions), p=probs))]
                observed = executor.step(state, action)
                reward = observed.reward
                h_value = human.h(state, action) if human is not None else 0.0
                target = combiner.target_reward(reward, h_value)
                nxt = observed.next_state
                if not observed.goal_reached:
                    next_actions = legal(nxt)
                    if next_actions:
                        q_next = np.array([policy.value(nxt, a) for a in next_actions])
                        q_next = combiner.bootstrap_values(q_next, human_rows(human, nxt, next_actions)[0])
                        target += config.gamma * float(np.max(q_next))
                old = policy.value(state, action)
                policy.q[state][action] = old + config.alpha * (target - old)
                if not executor.replayed:  # one sample per put physics executed and the trainer could judge
                    combiner.observe(reward, h_value, human is not None and human.count(state, action) > 0)
                total += reward
                state = nxt
            executor.end_episode()
            combiner.end_episode()
            policy.episode_rewards.append(total)
            policy.episodes += 1
            if on_episode is not None:
                on_episode(episode, total)
    except BudgetSpent:
        pass
    return policy
