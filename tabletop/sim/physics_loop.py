"""Playing a trajectory in MuJoCo: the hot loop of a put, with settling and fault checks.

``PhysicsLoop`` steps the raw ``mujoco.MjModel``/``MjData`` in chunks of
``motion.CHUNK`` steps (one C call each), sets the gripper's mocap target between
chunks, watches MuJoCo's warning counters, and calls the frame callback every
``frame_every`` steps when there is one. Everything it needs is looked up once
(``perception.ModelIndex``), so its overhead over raw ``mj_step`` stays small.
``PhysicsLoop.guarded`` runs one put's physics so that an instability undoes it.
(The module keeps its old name: ``benchmarks/bench_physics.py`` imports ``replay`` from it.)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from tabletop.sim.backend import mujoco
from tabletop.sim.faults import Injection, PhysicsFault, apply_injection, capture_warnings, describe_fault
from tabletop.sim.motion import CHUNK, Segment
from tabletop.sim.params import DEFAULT_SETTLE_CAP_S
from tabletop.sim.perception import ModelIndex, read_poses

FrameCallback = Callable[[float, dict[str, list[float]]], None]
# MuJoCo's warning counters are read every CHECK_EVERY chunks and at the end of every
# phase: an instability is caught within 20 steps (MuJoCo has reset the state by then,
# and the put restores the one from before it anyway).
CHECK_EVERY = 4
# What a put snapshots to undo itself after a fault (positions, velocities, warm start).
_STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION | mujoco.mjtState.mjSTATE_WARMSTART


@dataclass(frozen=True)
class SettleConfig:
    """When the blocks count as at rest after a put (the settle phase).

    The settle phase runs at most ``cap_s`` seconds of simulated time. With
    ``early`` it ends once every block has moved slower than ``rest_linear``
    (m/s) and turned slower than ``rest_angular`` (rad/s) for ``rest_window_s``
    without a break, but never before ``min_s``.
    """

    cap_s: float = DEFAULT_SETTLE_CAP_S
    early: bool = True
    rest_linear: float = 0.004
    rest_angular: float = 0.05
    rest_window_s: float = 0.08
    min_s: float = 0.06


class PhysicsLoop:
    """Steps one compiled model for the task; counts every physics step it takes."""

    def __init__(self, physics, index: ModelIndex, *, frame_callback: FrameCallback | None = None,
                 frame_every: int = 10) -> None:
        self.model = physics.model.ptr
        self.data = physics.data.ptr
        self.index = index
        self.timestep = float(self.model.opt.timestep)
        self.chunk_s = CHUNK * self.timestep
        self.frame_callback = frame_callback
        self.frame_every = max(1, int(frame_every))
        self.steps = 0
        self._since_frame = 0
        self._mocap = self.data.mocap_pos
        self._qvel = self.data.qvel
        self._warnings = self.data.warning
        self._baseline = np.zeros(len(self._warnings.number), dtype=int)
        self.messages: list[str] = []
        # When a list, every input the put gives MuJoCo is appended to it (``replay`` plays
        # it back with bare mj_step calls: the benchmark's raw-stepping baseline).
        self.log: list[tuple] | None = None

    # -- bookkeeping -------------------------------------------------------------------------
    def begin(self, messages: list[str]) -> None:
        """Start a put: remember the warning counters so new warnings are noticed."""
        self._baseline = self._warnings.number.copy()
        self.messages = messages
        self._since_frame = 0

    def _check(self) -> None:
        if (self._warnings.number > self._baseline).any():
            raise PhysicsFault(describe_fault(self.data, self._baseline, self.messages))

    def _frame(self) -> None:
        self._since_frame += CHUNK
        if self._since_frame >= self.frame_every:
            self._since_frame = 0
            self.emit_frame()

    def emit_frame(self) -> None:
        """Send the current poses (and the gripper's) to the frame callback."""
        if self.frame_callback is None:
            return
        poses = read_poses(self.data, self.index)
        poses["gripper"] = [float(v) for v in (*self._mocap[self.index.mocap], 1.0, 0.0, 0.0, 0.0)]
        self.frame_callback(float(self.data.time), poses)

    # -- the gripper -------------------------------------------------------------------------
    def gripper(self) -> np.ndarray:
        return self._mocap[self.index.mocap].copy()

    def place_gripper(self, position: np.ndarray) -> None:
        self._mocap[self.index.mocap] = position

    def grasp(self, block: int, orientation: np.ndarray) -> None:
        """Switch the block's weld on, holding it in ``orientation`` (world, w-x-y-z)."""
        weld = self.index.weld[block]
        self.model.eq_data[weld, 6:10] = orientation  # relpose quaternion (gripper frame = world)
        self.data.eq_active[weld] = 1
        self.wake(block)
        if self.log is not None:
            self.log.append(("weld", int(weld), np.array(orientation, dtype=float), 1))

    def wake(self, block: int) -> None:
        """Wake a sleeping block (and its island). A weld to the mocap gripper does not wake it:
        MuJoCo treats the mocap side as static, so the grasp nudges its velocity by 1e-9 m/s."""
        dof = int(self.index.dof[block])
        if not self._qvel[dof:dof + 6].any():
            self._qvel[dof + 2] = 1e-9
            if self.log is not None:
                self.log.append(("qvel", dof, self._qvel[dof:dof + 6].copy()))

    def wake_all(self) -> None:
        """Wake every block (after the state was overwritten, e.g. restored after a fault)."""
        for block in range(len(self.index.names)):
            self.wake(block)

    def release_all(self) -> None:
        self.data.eq_active[self.index.weld] = 0
        if self.log is not None:
            self.log.append(("release", self.index.weld.copy()))

    def spin(self, block: int, world_angular_velocity: np.ndarray) -> None:
        """Add an angular velocity (world frame, rad/s) to a block."""
        dof = int(self.index.dof[block])
        rot = self.data.xmat[self.index.body[block]].reshape(3, 3)
        self.data.qvel[dof + 3:dof + 6] += rot.T @ world_angular_velocity  # free joints: local frame
        if self.log is not None:
            self.log.append(("qvel", dof, self._qvel[dof:dof + 6].copy()))

    def touching(self, block: int) -> bool:
        """Does the block touch any other geom (table or block)?"""
        ncon = self.data.ncon
        if ncon == 0:
            return False
        geoms = self.data.contact.geom[:ncon]
        return bool(np.any(geoms == self.index.geom[block]))

    # -- stepping ----------------------------------------------------------------------------
    def guarded(self, move: Callable[[], None]) -> str | None:
        """Run ``move`` (one put's physics) with MuJoCo's warnings captured; return None, or what
        went wrong when the physics became unstable, after putting the state from before back
        (a fault is a failed put, never a broken simulator)."""
        model, data = self.model, self.data
        snapshot = np.empty(mujoco.mj_stateSize(model, _STATE_SPEC))
        mujoco.mj_getState(model, data, snapshot, _STATE_SPEC)
        fault: str | None = None
        with capture_warnings() as messages:
            self.begin(messages)
            try:
                move()
            except (PhysicsFault, mujoco.FatalError) as exc:
                fault = str(exc) or type(exc).__name__
        if fault is not None:
            mujoco.mj_setState(model, data, snapshot, _STATE_SPEC)
            data.xfrc_applied[:] = 0.0
            self.release_all()
            self.wake_all()
        mujoco.mj_forward(model, data)
        return fault

    def settle_quietly(self, config: SettleConfig) -> None:
        """Settle without frames (the layout of an episode; frames are for puts only)."""
        callback, self.frame_callback = self.frame_callback, None
        try:
            with capture_warnings() as messages:
                self.begin(messages)
                self.settle(config)
        finally:
            self.frame_callback = callback

    def play(self, segment: Segment, held: int | None = None, injection: Injection | None = None) -> None:
        """Drive the mocap through the segment's targets, one chunk each."""
        model, data, mocap, gid = self.model, self.data, self._mocap, self.index.mocap
        callback = self.frame_callback is not None
        if not (callback or injection is not None or segment.stop_on_contact or self.log is not None):
            # the common case, kept lean: set the target, step a chunk
            row = mocap[gid]
            for k, target in enumerate(segment.targets):
                row[:] = target
                mujoco.mj_step(model, data, CHUNK)
                if k % CHECK_EVERY == 0:
                    self._check()
            self.steps += CHUNK * segment.chunks
            self._check()
            return
        for k, target in enumerate(segment.targets):
            mocap[gid] = target
            if self.log is not None:
                self.log.append(("chunk", gid, target.copy()))
            if injection is not None and k == 0 and held is not None:
                apply_injection(injection, data, int(self.index.body[held]), int(self.index.dof[held]))
            mujoco.mj_step(model, data, CHUNK)
            self.steps += CHUNK
            if k % CHECK_EVERY == 0 or segment.stop_on_contact:
                self._check()
            if callback:
                self._frame()
            if segment.stop_on_contact and held is not None and self.touching(held):
                return
        self._check()

    def settle(self, config: SettleConfig, retreat: np.ndarray | None = None) -> None:
        """Let the blocks come to rest (see ``SettleConfig``); the gripper follows ``retreat``."""
        model, data, mocap, gid = self.model, self.data, self._mocap, self.index.mocap
        callback = self.frame_callback is not None
        cap = max(1, round(config.cap_s / self.chunk_s))
        minimum = math.ceil(config.min_s / self.chunk_s)
        window = max(1, math.ceil(config.rest_window_s / self.chunk_s))
        n = len(self.index.names)
        velocity = self._qvel[: 6 * n] if n else None
        # one weighted max: linear dofs scaled by 1/rest_linear, angular by 1/rest_angular
        scale = np.tile(np.r_[np.full(3, 1.0 / config.rest_linear), np.full(3, 1.0 / config.rest_angular)], n)
        resting = 0
        retreat_chunks = 0 if retreat is None else len(retreat)
        for k in range(cap):
            if k < retreat_chunks:
                mocap[gid] = retreat[k]
            if self.log is not None:
                self.log.append(("chunk", gid, mocap[gid].copy()))
            mujoco.mj_step(model, data, CHUNK)
            self.steps += CHUNK
            if k % CHECK_EVERY == 0:
                self._check()
            if callback:
                self._frame()
            if config.early and velocity is not None and k % 2:  # every other chunk
                if (np.abs(velocity) * scale).max() < 1.0:
                    resting += 2
                    if resting >= window and k + 1 >= minimum:
                        break
                else:
                    resting = 0
        self._check()


def replay(model, data, log: list[tuple], *, batched: bool = False) -> int:
    """Play a recorded put back with bare ``mujoco.mj_step`` calls; return the steps taken.

    ``data`` must be a copy of the ``MjData`` from the start of the put (``copy.copy``
    keeps the sleep state too); the replay then reproduces the put exactly. With
    ``batched`` each chunk is one ``mj_step(m, d, CHUNK)`` call, else ``CHUNK`` calls.
    """
    steps = 0
    mocap, qvel, eq_active, eq_data = data.mocap_pos, data.qvel, data.eq_active, model.eq_data
    for entry in log:
        kind = entry[0]
        if kind == "chunk":
            mocap[entry[1]] = entry[2]
            if batched:
                mujoco.mj_step(model, data, CHUNK)
            else:
                for _ in range(CHUNK):
                    mujoco.mj_step(model, data)
            steps += CHUNK
        elif kind == "qvel":
            qvel[entry[1]:entry[1] + 6] = entry[2]
        elif kind == "weld":
            eq_data[entry[1], 6:10] = entry[2]
            eq_active[entry[1]] = entry[3]
        elif kind == "release":
            eq_active[entry[1]] = 0
    return steps
