"""The tabletop task as a ``dm_env.Environment`` (a dm-control composer environment).

* action: ``DiscreteArray`` index into ``scene.actions()`` (every ``put(B,L)``,
  ``B != L``); an impossible one (the block carries another, the target is
  occupied) does not crash: it is a failed action with ``FAILURE_REWARD`` and no
  physics;
* observation: ``on`` (the symbolic state, ``(n,)`` int32: 0 = on the table,
  k = on block k-1, scene order), ``poses`` (``(n, 7)``: position and quaternion
  of every block), and the entities' ``<block>/position``, ``<block>/orientation``
  and ``gripper/position``;
* reward: ``tabletop.sim.outcome`` (+100 goal, -100 failed put, -1 otherwise);
  the episode terminates (discount 0) when the goal holds and is truncated
  (discount 1) after ``max_puts`` puts.

Each step runs one whole put (trajectory and settle) in ``before_step``; composer
then adds its single control substep (one 2 ms physics step).
"""

from __future__ import annotations

import numpy as np

from tabletop.gym_registration import MAX_EPISODE_STEPS
from tabletop.scenario import Scene
from tabletop.sim.backend import composer
from tabletop.sim.physics_loop import SettleConfig
from tabletop.sim.task import make_task

# one episode length for both adapters (composer's own time_limit counts physics seconds, and a put's
# physics time varies with how long its blocks take to settle, so the task counts puts)
DEFAULT_MAX_PUTS = MAX_EPISODE_STEPS


def make_environment(scene: Scene, *, seed: int = 0, jitter: float = 0.0,
                     settle_cap_s: float = SettleConfig().cap_s, early_settle: bool = True,
                     max_puts: int | None = DEFAULT_MAX_PUTS) -> composer.Environment:
    """A composer (dm_env) environment over ``scene``; ``seed`` drives jitter and release spin."""
    task = make_task(scene, rng=np.random.default_rng(seed), jitter=jitter,
                     settle=SettleConfig(cap_s=settle_cap_s, early=early_settle))
    task.max_puts = max_puts
    return composer.Environment(task, random_state=seed, raise_exception_on_physics_error=False,
                                strip_singleton_obs_buffer_dim=True, recompile_mjcf_every_episode=False)
