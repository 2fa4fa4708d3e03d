"""Episode setup: the blocks laid out exactly in a requested state, then settled by physics.

The task's ``initialize_episode`` delegates here, as dm_control's manipulation
tasks delegate to ``initializers.PropPlacer``. Towers stand on their bottom
block's home slot, each block exactly on the one below (``layout.tower_layout``; or,
with a layout jitter, up to that far off its centre, as the transition probe asks);
every block set down on another gets the same release spin as after a put, and
physics then settles the layout, so an unstable one (a block on a triangle)
resolves as it would in the world. Under ``[physics] friction_variation`` /
``mass_variation`` (``variation.BlockVariation``) each reset first draws the blocks'
friction and mass anew.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from kb.types import TABLE, Block, State
from tabletop.sim.arena import TableArena
from tabletop.sim.backend import mujoco
from tabletop.sim.geometry import block_geometry
from tabletop.sim.layout import tower_layout
from tabletop.sim.model import HOME
from tabletop.sim.physics_loop import PhysicsLoop, SettleConfig
from tabletop.sim.put import release_spin
from tabletop.sim.variation import BlockVariation


class TowerPlacer:
    """Lays out states of ``blocks`` on ``arena`` and settles them (``settle``: as after a put)."""

    def __init__(self, blocks: Sequence[Block], arena: TableArena, settle: SettleConfig,
                 variation: BlockVariation | None = None) -> None:
        self._names = tuple(b.name for b in blocks)
        self.variation = variation
        self._geometries = {b.name: block_geometry(b) for b in blocks}
        self._arena = arena
        self._settle = settle

    def place(self, loop: PhysicsLoop, state: State, *, rng: np.random.Generator,
              home: Sequence[str] | None = None, parked: Sequence[str] = (), jitter: float = 0.0) -> None:
        """Reset the physics of ``loop`` to ``state`` and settle it (the gripper waits at ``HOME``).

        ``home`` orders the blocks for the home slots (default: scene order);
        ``parked`` blocks stand on the floor far from the table, out of the
        experiment (the probe keeps one model for many block pairs this way);
        ``jitter`` sets each block off the centre of the one below (``layout.tower_layout``).
        """
        model, data, index = loop.model, loop.data, loop.index
        if self.variation is not None:
            self.variation.apply(model, data, index, rng)
        mujoco.mj_resetData(model, data)
        order = list(home) + [n for n in self._names if n not in home] if home else list(self._names)
        poses = tower_layout(state, self._geometries, self._arena.slots, order, parked, self._arena.floor_z,
                             jitter=jitter, rng=rng)
        for i, name in enumerate(self._names):
            pos, quat = poses[name]
            adr = index.qpos[i]
            data.qpos[adr:adr + 3] = pos
            data.qpos[adr + 3:adr + 7] = quat
        data.qvel[:] = 0.0
        loop.release_all()
        loop.place_gripper(HOME)
        mujoco.mj_forward(model, data)
        where = state.as_dict()
        for i, name in enumerate(self._names):
            if where[name] != TABLE:
                loop.spin(i, release_spin(rng))
        loop.settle_quietly(self._settle)
        mujoco.mj_forward(model, data)
