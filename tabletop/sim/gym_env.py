"""A Gymnasium adapter over ``Simulator`` (one step = one put in physics).

``import tabletop`` registers ``tabletop/<scenario>-v0`` for every bundled scenario
(``tabletop.gym_registration``): ``gymnasium.make("tabletop/seed-triangle-v0", kb=...)``
builds this class with ``scene="seed-triangle"``, ``max_puts=None`` and Gymnasium's
``TimeLimit`` at ``max_episode_steps`` (50 unless ``make`` is given another).

* ``scene``: a ``Scene``, or a bundled scenario's name or a scenario file's path.
* ``action_space``: ``Discrete(len(scene.actions()))``, an index into ``scene.actions()``;
  ``info["action_mask"]`` (int8) marks the puts the gripper can physically attempt
  now (not blocked by a block on top or an occupied target). Choosing another
  one is a failed action with ``FAILURE_REWARD`` and no physics, never an error.
* ``info["kb_action_mask"]`` (int8, the same order) marks the puts the knowledge base
  allows in the current state: the domain's executability conditions plus the scene's
  known rules and the rules given as ``kb=`` (a rule file, rule text, or a list of them;
  ``tabletop.kb_mask``), decided by clingo through ``kb.knowledge_base.KnowledgeBase.legal_actions``.
  The KB also refuses a put onto where the block already is, so this mask is always
  within ``action_mask``; it is advice, not enforced: a put outside it is attempted
  in physics like any other (hidden rules and physics decide). Bad rules raise
  ``kb.errors.InputError`` at construction.
* ``observation_space``: ``Dict(on=MultiDiscrete([n+1]*n), poses=Box((n, 7)))``:
  the symbolic state (0 = on the table, k = on block k-1) and the block poses.
* reward: ``tabletop.sim.outcome``; ``terminated`` when the goal holds,
  ``truncated`` after ``max_puts`` puts (``None``: never; the registered ids leave the
  time limit to Gymnasium's ``TimeLimit``).
* ``reset(seed=...)`` seeds through ``super().reset`` and re-seeds the simulator
  (jitter, release spin) from ``self.np_random``; ``options={"state": State}``
  starts from another layout.
* ``render_mode="rgb_array"``: an offscreen camera image (``None`` without GL).

Every keyword is checked at construction, before the simulator is built, with the bounds the
command line and the scenario files use: ``jitter``, ``settle_cap_s`` and ``early_settle`` as a
scenario's ``[physics]`` table (``tabletop.sim.params.check_value``: ``jitter`` in [0, 0.05] m,
``settle_cap_s`` in (0, 10] s, ``early_settle`` a ``bool``), ``seed`` as ``--seed``
(``tabletop.settings.RANGES``: 0 to 2^32 - 1), ``max_puts`` ``None`` or a whole number from 1 to
``RANGES["max_puts"]``. A bad one raises ``kb.errors.InputError`` naming
``gymnasium.make(...).<keyword>`` (``gymnasium.make(...).jitter: 1000000.0 is outside [0.0, 0.05]``):
unchecked, ``jitter=1e6`` hung the first put and ``inf`` overflowed inside it.
"""

from __future__ import annotations

import numbers
import os
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from kb.errors import InputError, toml_value
from kb.types import State
from tabletop.gym_registration import MAX_EPISODE_STEPS
from tabletop.kb_mask import KbMask, KbSource
from tabletop.scenario import Scene, load_scene, locate_scene
from tabletop.settings import check_number
from tabletop.sim.params import check_value
from tabletop.sim.physics_loop import SettleConfig
from tabletop.sim.simulator import Simulator

DEFAULT_MAX_PUTS = MAX_EPISODE_STEPS
POSE_BOUND = 2.0
SOURCE = "gymnasium.make(...)"  # what a bad keyword's error names: gymnasium.make(...).jitter


class TabletopGymEnv(gym.Env):
    """The tabletop as a Gymnasium environment with discrete put actions."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(self, scene: Scene | str | os.PathLike[str], *, kb: KbSource = None, jitter: float = 0.0,
                 settle_cap_s: float = SettleConfig().cap_s, early_settle: bool = True,
                 max_puts: int | None = DEFAULT_MAX_PUTS, render_mode: str | None = None,
                 seed: int = 0) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(f"{SOURCE}.render_mode", toml_value(render_mode),
                             f"must be one of {self.metadata['render_modes']} or None")
        # the physics as a scenario's [physics] table and the seed as --seed are checked: a jitter of
        # 1e6 hung the first put, inf overflowed in it, and a text settle_cap_s failed deep inside;
        # numpy's scalars (np.float32(0.01), np.int64(5)) are taken as the Python numbers they hold
        jitter, settle_cap_s, early_settle, seed, max_puts = (
            v.item() if isinstance(v, np.generic) else v for v in (jitter, settle_cap_s, early_settle, seed, max_puts))
        physics = {key: check_value(key, value, f"{SOURCE}.{key}", "")
                   for key, value in (("jitter", jitter), ("settle_cap_s", settle_cap_s),
                                      ("early_settle", early_settle))}
        check_number(seed, "seed", f"{SOURCE}.seed")
        if max_puts is not None:  # a put cap of 0, -1 or 2.5 is no cap anyone means
            check_number(max_puts, "max_puts", f"{SOURCE}.max_puts")
        if not isinstance(scene, (Scene, str, os.PathLike)):
            raise TypeError(f"{SOURCE}.scene: a Scene, a bundled scenario's name or a scenario file's path, "
                            f"not {type(scene).__name__}")
        if not isinstance(scene, Scene):
            scene = load_scene(locate_scene(os.fspath(scene)))
        self.scene = scene
        self.render_mode = render_mode
        self.max_puts = max_puts
        self._kb_mask = KbMask(scene, kb)  # before the simulator: bad rules fail fast
        self._actions = scene.actions()
        self._names = scene.block_names
        n = len(self._names)
        self.action_space = spaces.Discrete(len(self._actions))
        self.observation_space = spaces.Dict({
            "on": spaces.MultiDiscrete(np.full(n, n + 1, dtype=np.int64)),
            "poses": spaces.Box(-POSE_BOUND, POSE_BOUND, shape=(n, 7), dtype=np.float32),
        })
        self._sim = Simulator(scene, seed=seed, **physics)
        self._seed: int | None = seed  # the first reset without a seed uses this one, not OS entropy
        self._puts = 0

    @property
    def simulator(self) -> Simulator:
        return self._sim

    @property
    def knowledge_base(self):
        """The ``kb.knowledge_base.KnowledgeBase`` behind ``kb_action_mask`` (known plus ``kb=`` rules)."""
        return self._kb_mask.knowledge_base

    def _observation(self) -> dict[str, np.ndarray]:
        poses = self._sim.poses()
        return {
            "on": self._sim.task.state_array().astype(np.int64),
            "poses": np.clip(np.array([poses[b] for b in self._names], dtype=np.float32),
                             -POSE_BOUND, POSE_BOUND),
        }

    def action_mask(self) -> np.ndarray:
        return np.array([self._sim.possible(a) for a in self._actions], dtype=np.int8)

    def kb_action_mask(self) -> np.ndarray:
        return self._kb_mask(self._sim.state)

    def _info(self, **extra: Any) -> dict[str, Any]:
        return {"action_mask": self.action_mask(), "kb_action_mask": self.kb_action_mask(),
                "state": self._sim.state.atoms(), **extra}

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
        index = _action_index(action, len(self._actions))
        if index is None:  # a negative index would pick a put from the end of the list
            raise ValueError(f"action {action!r} is not in the action space {self.action_space}: an index into "
                             f"the puts of the scene (info['action'] names the one taken)")
        chosen = self._actions[index]
        outcome = self._sim.attempt(chosen)
        self._puts += 1
        terminated = outcome.goal_reached
        truncated = not terminated and self.max_puts is not None and self._puts >= self.max_puts
        info = self._info(action=str(chosen), succeeded=outcome.succeeded, fault=outcome.fault,
                          physics_steps=outcome.physics_steps)
        return self._observation(), float(outcome.reward), terminated, truncated, info

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array":
            return self._sim.render()
        return None


def _action_index(action: Any, n: int) -> int | None:
    """``action`` as an index in [0, n): any integer, numpy's (of any width) and 0-d integer arrays
    included, as ``int()`` took them; None for anything else (a bool, a float, a text, out of range)."""
    if isinstance(action, np.ndarray) and action.shape == () and action.dtype.kind in "iu":
        action = action.item()
    if isinstance(action, (bool, np.bool_)) or not isinstance(action, numbers.Integral):
        return None
    index = int(action)
    return index if 0 <= index < n else None
