"""The scripted put: the gripper's trajectory for ``put(B, L)``, played in a ``PhysicsLoop``.

Phase by phase (``motion.put_trajectory``): the empty gripper rises to the
carrying height, moves over the block and descends to the centre of its top;
the weld switches on, holding the block upright in the orientation nearest to
how it lies (``layout.carry_orientation``); lift above every block, transfer,
lower to just above the target's top (a block: its highest point; the table: a
free spot, ``layout.free_table_spot``), then descend slowly until the held block
touches something; release (with ``RELEASE_SPIN``); the gripper retreats upwards
while the settle phase runs.

A put the hidden rules forbid (``hidden_rules.HiddenRules``) is scripted the same
way up to the release point, which lies off-centre: the block's centre of mass
beyond the target's edge (``OFF_CENTRE_OVERHANG``), so it tips off and falls
where physics takes it. Placement jitter and release spin come from the
generator the task passes in, so the same seed gives the same puts.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from kb.types import TABLE, Action, Block
from tabletop.sim.arena import TableArena
from tabletop.sim.faults import Injection
from tabletop.sim.geometry import BlockGeometry, block_geometry
from tabletop.sim.layout import UPRIGHT, carry_orientation, free_table_spot, horizontal_reach, vertical_extent
from tabletop.sim.motion import MotionConfig, put_trajectory, retreat_targets
from tabletop.sim.physics_loop import PhysicsLoop, SettleConfig

# A forbidden put lowers the block with its centre this fraction of its own half
# size beyond the target's edge: it overhangs, touches the target's rim, tips off.
OFF_CENTRE_OVERHANG = 0.6
# The opening gripper gives the released block a small spin (rad/s) about a
# random diagonal horizontal axis, as the fingers of a real gripper do. It decides
# unstable equilibria (a block balanced on a ridge, on a ball) the way the world
# does; a block that rests stably does not move from it.
RELEASE_SPIN = 0.15
_DIRECTIONS = (np.array([1.0, 0.0]), np.array([-1.0, 0.0]), np.array([0.0, 1.0]), np.array([0.0, -1.0]))


def release_spin(rng: np.random.Generator) -> np.ndarray:
    """``RELEASE_SPIN`` rad/s about a random diagonal horizontal axis (world frame).

    Diagonal, so the spin always has a component about both horizontal axes
    (a rectangle on a ridge tips about one of them, whichever way it lies).
    """
    signs = np.where(rng.random(2) < 0.5, -1.0, 1.0)
    return RELEASE_SPIN / np.sqrt(2.0) * np.array([signs[0], signs[1], 0.0])


class ScriptedPut:
    """The put's script for the blocks of one scene on ``arena``: motion, settle and jitter settings.

    ``jitter = j > 0`` metres moves every release point by a random offset drawn
    uniformly from a disc of radius ``j``.
    """

    def __init__(self, blocks: Sequence[Block], arena: TableArena, *, motion: MotionConfig | None = None,
                 settle: SettleConfig | None = None, jitter: float = 0.0) -> None:
        if jitter < 0:
            raise ValueError(f"jitter must be >= 0 metres, got {jitter}")
        self._names = tuple(b.name for b in blocks)
        self._shapes = {b.name: b.shape for b in blocks}
        self._geometries: dict[str, BlockGeometry] = {b.name: block_geometry(b) for b in blocks}
        self._arena = arena
        self.motion = motion or MotionConfig()
        self.settle = settle or SettleConfig()
        self.jitter = float(jitter)

    def run(self, loop: PhysicsLoop, action: Action, *, forbidden: bool, rng: np.random.Generator,
            injection: Injection | None = None) -> None:
        """Approach, grasp, lift, transfer, lower until contact, release, retreat while settling."""
        data, index, motion = loop.data, loop.index, self.motion
        i = self._names.index(action.block)
        geo = self._geometries[action.block]
        height = 2.0 * geo.half_extents[2]
        pos = data.xpos[index.body].copy()
        quat = data.xquat[index.body].copy()
        grasp = pos[i] + np.array([0.0, 0.0, geo.half_extents[2]])

        tops = [pos[j, 2] + vertical_extent(self._geometries[n], quat[j])[1]
                for j, n in enumerate(self._names) if j != i]
        travel_z = max([grasp[2] + 0.02, *(t + motion.clearance + height for t in tops)])
        xy, contact_z = self._release_point(action, forbidden, pos, quat, i)
        if self.jitter > 0:
            radius = self.jitter * np.sqrt(rng.random())
            angle = 2 * np.pi * rng.random()
            xy = xy + radius * np.array([np.cos(angle), np.sin(angle)])
        release_above = np.array([xy[0], xy[1], contact_z + height + motion.probe_from])
        probe_to = max(height * 0.5, contact_z + height - motion.probe_depth)

        for segment in put_trajectory(loop.gripper(), grasp, travel_z, release_above, probe_to, motion, loop.chunk_s):
            if segment.phase == "grasp":
                loop.grasp(i, carry_orientation(geo, self._shapes[action.block], quat[i]))
            inject = injection if injection is not None and segment.phase == injection.phase else None
            loop.play(segment, held=i, injection=inject)
        loop.release_all()
        loop.spin(i, release_spin(rng))
        retreat = retreat_targets(loop.gripper(), motion.retreat_height, motion, loop.chunk_s)
        loop.settle(self.settle, retreat=retreat)

    def _release_point(self, action: Action, forbidden: bool, pos: np.ndarray, quat: np.ndarray,
                       i: int) -> tuple[np.ndarray, float]:
        """Where over the target the held block is let go ``(x, y)``, and the height of the target's top."""
        geo = self._geometries[action.block]
        if action.target == TABLE:
            others = [(self._geometries[n], pos[j], quat[j]) for j, n in enumerate(self._names) if j != i]
            return free_table_spot(geo, others, self._arena.slots, self._arena.half_extents, pos[i]), 0.0
        j = self._names.index(action.target)
        tgeo = self._geometries[action.target]
        xy = pos[j, :2].copy()
        if forbidden:
            xy = xy + self._off_centre(geo, tgeo, pos, quat, i, j)
        return xy, pos[j, 2] + vertical_extent(tgeo, quat[j])[1]

    def _off_centre(self, geo: BlockGeometry, tgeo: BlockGeometry, pos: np.ndarray, quat: np.ndarray,
                    i: int, j: int) -> np.ndarray:
        """Release offset for a forbidden put: centre of mass beyond the target's edge.

        Of the four horizontal directions, the one with the most free table
        beyond it (so the block has somewhere to fall).
        """
        best, best_room = np.zeros(2), -np.inf
        half = np.array(self._arena.half_extents)
        for direction in _DIRECTIONS:
            d3 = np.array([direction[0], direction[1], 0.0])
            offset = (horizontal_reach(tgeo, quat[j], d3)
                      + OFF_CENTRE_OVERHANG * horizontal_reach(geo, UPRIGHT, d3))
            landing = pos[j, :2] + direction * (offset + horizontal_reach(geo, UPRIGHT, d3))
            room = float(np.min(half - np.abs(landing)))
            for k in range(len(self._names)):
                if k not in (i, j):
                    room = min(room, float(np.linalg.norm(pos[k, :2] - landing)) - 0.03)
            if room > best_room:
                best, best_room = direction * offset, room
        return best
