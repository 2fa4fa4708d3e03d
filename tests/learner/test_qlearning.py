"""``learn_policy``'s update, pinned on a two-step chain with hand-computed values.

S0 (a on b) --put(a,table), -1--> S1 (both on the table) --put(b,a), +100--> S2 (goal: b on a).
One legal action per state, so the behaviour policy cannot change the numbers.
"""

from __future__ import annotations

import numpy as np
import pytest

from feedback import make_combiner
from kb.types import TABLE, Action, Goal, State
from learner.config import LearningConfig
from learner.memory import Observed
from learner.qlearning import learn_policy

S0 = State.from_mapping({"a": "b", "b": TABLE})
S1 = State.from_mapping({"a": TABLE, "b": TABLE})
A1, A2 = Action("a", TABLE), Action("b", "a")
GOAL = Goal("on", relations=(("b", "a"),))
REWARD = {A1: -1.0, A2: 100.0}


class ChainExecutor:
    replayed = False

    def start_episode(self, initial: State) -> None:
        pass

    def end_episode(self) -> None:
        pass

    def step(self, state: State, action: Action) -> Observed:
        nxt = state.apply(action)
        return Observed(nxt, REWARD[action], True, GOAL.satisfied(nxt))


class OneSignalHuman:
    """H = +1 for put(a,table) in S0, nothing else."""

    def arrays(self, state, actions):
        h = np.array([1.0 if (state, a) == (S0, A1) else 0.0 for a in actions])
        return h, np.zeros(len(actions))

    def h(self, state, action) -> float:
        return 1.0 if (state, action) == (S0, A1) else 0.0

    def count(self, state, action) -> int:
        return int((state, action) == (S0, A1))


def learn(legal, episodes=2, max_steps=5, combiner=None, human=None):
    config = LearningConfig(alpha=0.5, gamma=0.8, episodes=episodes, max_steps=max_steps)
    return learn_policy(S0, GOAL, legal, ChainExecutor(), config, np.random.default_rng(0), n_blocks=2,
                        combiner=combiner, human=human)


def chain(state: State) -> list[Action]:
    return [A1] if state == S0 else [A2] if state == S1 else []


def test_q_values_after_two_episodes():
    policy = learn(chain)
    # episode 1: Q(S0,A1) = .5 (-1 + .8 * 0) = -0.5; Q(S1,A2) = .5 * 100 = 50 (the goal: no bootstrap)
    # episode 2: Q(S0,A1) = -0.5 + .5 (-1 + .8 * 50 + 0.5) = 19.25; Q(S1,A2) = 50 + .5 (100 - 50) = 75
    assert policy.value(S0, A1) == pytest.approx(19.25)
    assert policy.value(S1, A2) == pytest.approx(75.0)
    assert policy.episode_rewards == [99.0, 99.0]


def test_a_dead_end_and_the_step_cap_do_not_bootstrap_from_nothing():
    dead_end = learn(lambda s: [A1] if s == S0 else [])
    assert dead_end.value(S0, A1) == pytest.approx(-0.75)  # -0.5, then -0.5 + .5 (-1 + 0.5)
    capped = learn(chain, max_steps=1)  # the episode stops in S1: the update still bootstraps from it
    assert capped.value(S0, A1) == pytest.approx(-0.75) and capped.value(S1, A2) == 0.0


def test_reward_shaping_adds_beta_h_and_beta_restarts_with_each_learning_run():
    shaping = make_combiner("reward-shaping", {"beta": 1.0, "beta_decay": 0.5, "beta_relative": False})
    first = learn(chain, combiner=shaping, human=OneSignalHuman())
    # episode 1 (beta 1): Q(S0,A1) = .5 (-1 + 1 + .8 * 0) = 0; episode 2 (beta .5): .5 (-0.5 + .8 * 50) = 19.75
    assert first.value(S0, A1) == pytest.approx(19.75)
    assert shaping.beta_now == pytest.approx(0.25)
    second = learn(chain, combiner=shaping, human=OneSignalHuman())  # the next scene: beta starts at 1 again
    assert second.value(S0, A1) == pytest.approx(19.75)


def test_a_relative_beta_is_measured_in_the_reward_magnitude():
    relative = make_combiner("reward-shaping", {"beta": 0.01, "beta_decay": 0.5})  # 0.01 x 100 = 1
    absolute = make_combiner("reward-shaping", {"beta": 1.0, "beta_decay": 0.5, "beta_relative": False})
    values = [learn(chain, combiner=c, human=OneSignalHuman()).value(S0, A1) for c in (relative, absolute)]
    assert values[0] == pytest.approx(values[1]) == pytest.approx(19.75)
    full = learn(chain, combiner=make_combiner("reward-shaping", {"beta": 1.0, "beta_decay": 0.5}),
                 human=OneSignalHuman())
    # episode 1: .5 (-1 + 100) = 49.5; episode 2 (beta .5 x 100): 49.5 + .5 (-1 + 50 + .8 * 50 - 49.5) = 69.25
    assert full.value(S0, A1) == pytest.approx(69.25)


def test_q_augmentations_look_ahead_earns_no_human_reward_around_a_cycle():
    """S0 <-> S1 by put(a,table) and put(a,b), both liked (H = 1), and the goal from S1: Knox & Stone's
    bootstrapping through max(Q + beta H) values the cycle above the goal; as a potential it is not."""
    back = Action("a", "b")

    class Cycle(ChainExecutor):
        def step(self, state, action):
            if action == back:
                return Observed(S0, -1.0, True, False)
            return super().step(state, action)

    class LikesBoth:
        def h(self, state, action):
            return 1.0 if action in (A1, back) else 0.0

        def arrays(self, state, actions):
            return np.array([self.h(state, a) for a in actions]), np.zeros(len(actions))

        def count(self, state, action):
            return 1

    def legal(state):
        return [A1] if state == S0 else [back, A2] if state == S1 else []

    def values(look_ahead: bool):
        combiner = make_combiner("q-augmentation", {"beta": 0.6, "beta_decay": 1.0, "look_ahead": look_ahead})
        config = LearningConfig(episodes=300, max_steps=20, alpha=0.5, gamma=0.9)
        policy = learn_policy(S0, GOAL, legal, Cycle(), config, np.random.default_rng(0), n_blocks=2,
                              combiner=combiner, human=LikesBoth())
        return policy.value(S1, back) + 60 * 1.0, policy.value(S1, A2)  # as acting sees them: Q + beta H

    cycle, goal = values(look_ahead=False)
    assert cycle > goal  # the loop pays: each lap earns 60 twice
    cycle, goal = values(look_ahead=True)
    assert goal > cycle  # the goal's 100 against a lap that earns nothing


def test_a_vetoed_put_updates_nothing_and_takes_a_step():
    from learner.memory import Observed

    class Vetoing(ChainExecutor):
        def step(self, state, action):
            if state == S0 and not getattr(self, "vetoed_once", False):
                self.vetoed_once = True
                self.replayed = True
                return Observed(state, 0.0, False, False, None, physical=False, vetoed=True)
            return super().step(state, action)

    config = LearningConfig(alpha=0.5, gamma=0.8, episodes=1, max_steps=2)
    policy = learn_policy(S0, GOAL, chain, Vetoing(), config, np.random.default_rng(0), n_blocks=2)
    # the veto took the first of the two steps: one put made, from S0, nothing learned about the veto itself
    assert policy.value(S0, A1) == pytest.approx(-0.5) and policy.value(S1, A2) == 0.0


def test_adaptive_counts_physics_executed_steps_not_replays():
    class Replaying(ChainExecutor):
        replayed = True

    # H = +1 on put(a,table), reward -1: informative against a baseline of -5, so each execution compares
    human = OneSignalHuman()
    executed = make_combiner("adaptive", {"reward_baseline": -5.0})
    config = LearningConfig(alpha=0.5, gamma=0.8, episodes=3, max_steps=5)
    learn_policy(S0, GOAL, chain, ChainExecutor(), config, np.random.default_rng(0), n_blocks=2,
                 combiner=executed, human=human)
    assert executed.comparisons == 3 and executed.agreements == 3  # H +1 and R -1 > -5 agree, once per episode
    replays = make_combiner("adaptive", {"reward_baseline": -5.0})
    learn_policy(S0, GOAL, chain, Replaying(), config, np.random.default_rng(0), n_blocks=2,
                 combiner=replays, human=human)
    assert replays.comparisons == 0


class NaNTarget(type(make_combiner("env-only", {}))):
    def target_reward(self, env_reward, h):
        return float("nan")


class OneBootstrap(type(make_combiner("env-only", {}))):
    def bootstrap_values(self, q, h):
        return np.zeros(len(q) + 1)


class OneArgTarget(type(make_combiner("env-only", {}))):
    def target_reward(self, env_reward):
        return env_reward


@pytest.mark.parametrize(("combiner", "message"), [
    # before, the NaN went into Q and was blamed on action_probabilities, a method not overridden
    (NaNTarget(), "combiner NaNTarget.target_reward returned nan: expected a finite number"),
    (OneBootstrap(), "combiner OneBootstrap.bootstrap_values returned shape (2,): expected 1 values"),
    (OneArgTarget(), ("combiner OneArgTarget.target_reward(env_reward) cannot be called as "
                      "target_reward(env_reward, h)")),
])
def test_a_combiner_of_ones_own_is_told_which_method_returned_what(combiner, message):
    with pytest.raises((TypeError, ValueError)) as caught:
        learn(chain, combiner=combiner)
    assert str(caught.value).startswith(message)
    assert "\n" not in str(caught.value)


S2 = State.from_mapping({"a": TABLE, "b": "a"})
UNDO = Action("b", TABLE)


class LikesUndoingTheGoal:
    """H = +1 for the put out of the goal state; nothing else."""

    def arrays(self, state, actions):
        return np.array([1.0 if (state, a) == (S2, UNDO) else 0.0 for a in actions]), np.zeros(len(actions))

    def h(self, state, action) -> float:
        return 1.0 if (state, action) == (S2, UNDO) else 0.0

    def count(self, state, action) -> int:
        return int((state, action) == (S2, UNDO))


def test_the_goal_is_terminal_for_the_bootstrap():
    def legal(state):
        return [A1] if state == S0 else [A2] if state == S1 else [UNDO]

    aug = make_combiner("q-augmentation", {"beta": 1.0, "beta_decay": 1.0, "beta_relative": False})
    policy = learn(legal, episodes=1, combiner=aug, human=LikesUndoingTheGoal())
    assert policy.value(S1, A2) == pytest.approx(50.0)  # .5 x 100, no .8 x (Q + H) of the goal's puts
