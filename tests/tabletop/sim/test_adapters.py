"""The outside test suites: dm_env's EnvironmentTestMixin and Gymnasium's check_env."""

from __future__ import annotations

import warnings

import dm_env
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils
from gymnasium.utils.env_checker import check_env

from kb.types import Action
from tabletop.scenario import load_scene, resolve_scene_path
from tabletop.sim.dm_env_adapter import make_environment
from tabletop.sim.gym_env import TabletopGymEnv
from tabletop.sim.outcome import FAILURE_REWARD, GOAL_REWARD

pytestmark = pytest.mark.physics

SEED = load_scene(resolve_scene_path("seed-triangle"))
ACTIONS = [str(a) for a in SEED.actions()]


def index(text: str) -> int:
    return ACTIONS.index(str(Action.parse(text)))


class DmEnvTabletopTest(test_utils.EnvironmentTestMixin, absltest.TestCase):
    """Kicks the tyres of the composer environment; the action sequence reaches the goal twice."""

    def make_object_under_test(self):
        return make_environment(SEED, seed=0, max_puts=6)

    def make_action_sequence(self):
        # a failing put, an impossible one (b1 carries b3), then the paper's plan to the goal
        plan = ["put(b3,b2)", "put(b3,b1)", "put(b1,b2)", "put(b2,b3)"]
        for _ in range(2):
            for text in plan:
                yield np.int32(index(text))


def test_dm_env_rewards_and_termination():
    env = make_environment(SEED, seed=0)
    first = env.reset()
    assert first.step_type == dm_env.StepType.FIRST
    np.testing.assert_array_equal(first.observation["on"], [0, 0, 0])
    assert first.observation["poses"].shape == (3, 7)
    failed = env.step(index("put(b3,b2)"))
    assert failed.reward == FAILURE_REWARD and failed.discount == 1.0
    env.step(index("put(b3,b1)"))
    impossible = env.step(index("put(b1,b2)"))  # b1 carries b3: refused, no crash
    assert impossible.reward == FAILURE_REWARD and impossible.step_type == dm_env.StepType.MID
    last = env.step(index("put(b2,b3)"))
    assert last.step_type == dm_env.StepType.LAST and last.reward == GOAL_REWARD and last.discount == 0.0
    np.testing.assert_array_equal(last.observation["on"], [0, 3, 1])  # b2 on b3, b3 on b1
    assert env.step(0).step_type == dm_env.StepType.FIRST


def test_gymnasium_check_env_passes():
    env = TabletopGymEnv(SEED)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*alternative render modes.*")
        check_env(env, skip_render_check=True)


def test_gymnasium_action_mask_and_impossible_actions():
    env = TabletopGymEnv(SEED, max_puts=3)
    obs, info = env.reset(seed=7)
    assert env.observation_space.contains(obs)
    assert info["action_mask"].tolist() == [1] * len(ACTIONS)
    obs, reward, terminated, truncated, info = env.step(index("put(b3,b1)"))
    assert reward == -1.0 and not terminated and not truncated and info["succeeded"]
    mask = info["action_mask"]
    assert mask[index("put(b1,b2)")] == 0 and mask[index("put(b2,b1)")] == 0
    assert mask[index("put(b2,b3)")] == 1
    obs, reward, terminated, truncated, info = env.step(index("put(b1,b2)"))
    assert reward == FAILURE_REWARD and not info["succeeded"] and info["physics_steps"] == 0
    obs, reward, terminated, truncated, info = env.step(index("put(b3,b2)"))
    assert truncated and not terminated
    # the same seed gives the same episode
    first = env.reset(seed=11)[0]
    assert np.array_equal(env.reset(seed=11)[0]["poses"], first["poses"])


def test_gymnasium_reset_without_a_seed_is_still_seeded():
    """Every random choice takes a seed: two fresh environments agree without reset(seed=...)."""
    seeds = []
    for _ in range(2):
        env = TabletopGymEnv(SEED)
        env.reset()
        seeds.append(int(env.np_random.integers(2**31 - 1)))
    assert seeds[0] == seeds[1]
    assert TabletopGymEnv(SEED, seed=5).reset()[0]["on"].tolist() == TabletopGymEnv(SEED).reset()[0]["on"].tolist()
    env = TabletopGymEnv(SEED)
    env.reset(seed=11)
    env.reset()  # continues seed 11's stream, as Gymnasium does; not the constructor's seed again
    assert env.np_random_seed == 11
