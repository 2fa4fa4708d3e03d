"""A Gymnasium adapter over ``Simulator`` (one step = one put in physics).

* ``action_space``: ``Discrete(len(scene.actions()))``, an index into ``scene.actions()``;
  ``info["action_mask"]`` (int8) marks the puts the gripper can physically attempt
  now (not blocked by a block on top or an occupied target). Choosing another
  one is a failed action with ``FAILURE_REWARD`` and no physics, never an error.
* ``observation_space``: ``Dict(on=MultiDiscrete([n+1]*n), poses=Box((n, 7)))``:
  the symbolic state (0 = on the table, k = on block k-1) and the block poses.
* reward: ``tabletop.sim.outcome``; ``terminated`` when the goal holds,
  ``truncated`` after ``max_puts`` puts.
* ``reset(seed=...)`` seeds through ``super().reset`` and re-seeds the simulator
  (jitter, release spin) from ``self.np_random``; ``options={"state": State}``
  starts from another layout.
* ``render_mode="rgb_array"``: an offscreen camera image (``None`` without GL).
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from kb.types import State
from tabletop.scenario import Scene
from tabletop.sim.executor import SettleConfig
from tabletop.sim.simulator import Simulator

DEFAULT_MAX_PUTS = 50
POSE_BOUND = 2.0


class TabletopGymEnv(gym.Env):
    """The tabletop as a Gymnasium environment with discrete put actions."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(self, scene: Scene, *, jitter: float = 0.0, settle_cap_s: float = SettleConfig().cap_s,
                 early_settle: bool = True, max_puts: int = DEFAULT_MAX_PUTS,
                 render_mode: str | None = None, seed: int = 0) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None")
        self.scene = scene
        self.render_mode = render_mode
        self.max_puts = int(max_puts)
        self._actions = scene.actions()
        self._names = scene.block_names
        n = len(self._names)
        self.action_space = spaces.Discrete(len(self._actions))
        self.observation_space = spaces.Dict({
            "on": spaces.MultiDiscrete(np.full(n, n + 1, dtype=np.int64)),
            "poses": spaces.Box(-POSE_BOUND, POSE_BOUND, shape=(n, 7), dtype=np.float32),
        })
        self._sim = Simulator(scene, seed=seed, jitter=jitter, settle_cap_s=settle_cap_s, early_settle=early_settle)
        self._seed: int | None = seed  # the first reset without a seed uses this one, not OS entropy
        self._puts = 0

    @property
    def simulator(self) -> Simulator:
        return self._sim

    def _observation(self) -> dict[str, np.ndarray]:
        poses = self._sim.poses()
        return {
            "on": self._sim.task.state_array().astype(np.int64),
            "poses": np.clip(np.array([poses[b] for b in self._names], dtype=np.float32),
                             -POSE_BOUND, POSE_BOUND),
        }

    def action_mask(self) -> np.ndarray:
        return np.array([self._sim.possible(a) for a in self._actions], dtype=np.int8)

    def _info(self, **extra: Any) -> dict[str, Any]:
        return {"action_mask": self.action_mask(), "state": self._sim.state.atoms(), **extra}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        seed = self._seed if seed is None else seed  # the first reset is seeded either way; later
        self._seed = None                            # ones without a seed continue the stream
        super().reset(seed=seed)
        state = (options or {}).get("state")
        if state is not None and not isinstance(state, State):
            raise TypeError("options['state'] must be a kb.types.State")
        self._sim.reset(state, seed=int(self.np_random.integers(2**31 - 1)))
        self._puts = 0
        return self._observation(), self._info()

    def step(self, action):
        chosen = self._actions[int(action)]
        outcome = self._sim.attempt(chosen)
        self._puts += 1
        terminated = outcome.goal_reached
        truncated = not terminated and self._puts >= self.max_puts
        info = self._info(action=str(chosen), succeeded=outcome.succeeded, fault=outcome.fault,
                          physics_steps=outcome.physics_steps)
        return self._observation(), float(outcome.reward), terminated, truncated, info

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array":
            return self._sim.render()
        return None
