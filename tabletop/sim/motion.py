"""The gripper's scripted trajectory for one ``put``: phases, waypoints and a smooth profile.

Pure numpy. A put is a list of ``Segment`` values (approach, descend, grasp,
lift, transfer, lower, release, ...); each holds the mocap targets it visits, one
per control chunk of ``CHUNK`` physics steps (minimum-jerk interpolation, so the
weld drags the held block without jerks). ``physics_loop.PhysicsLoop`` plays them back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# Physics steps per control update of the mocap target: the controller runs at
# 1 / (CHUNK * timestep) = 100 Hz with the arena's 2 ms timestep. MuJoCo steps a
# whole chunk in one C call, which keeps the task's overhead over raw stepping small.
CHUNK = 5


@dataclass(frozen=True)
class MotionConfig:
    """Speeds (m/s), clearances (m) and the grasp's dwell time (s) of the scripted gripper.

    ``free_speed`` moves the empty gripper, ``carry_speed`` a held block,
    ``probe_speed`` is the slow final descent that stops at the first contact.
    ``clearance`` is the gap kept above every block while carrying;
    ``probe_from`` the height above the expected contact where the slow descent
    starts; ``probe_depth`` how far below the expected contact it may search.
    """

    free_speed: float = 1.5
    carry_speed: float = 0.5
    probe_speed: float = 0.08
    clearance: float = 0.025
    probe_from: float = 0.006
    probe_depth: float = 0.03
    grasp_dwell_s: float = 0.03
    retreat_height: float = 0.06


@dataclass(frozen=True)
class Segment:
    """One phase of the trajectory: mocap targets ``(n, 3)``, one per chunk.

    ``stop_on_contact`` makes the physics loop end the segment as soon as the held
    block touches anything (the "lower until contact" phase).
    """

    phase: str
    targets: np.ndarray
    stop_on_contact: bool = False

    @property
    def chunks(self) -> int:
        return int(self.targets.shape[0])


def min_jerk(start: np.ndarray, end: np.ndarray, chunks: int) -> np.ndarray:
    """``chunks`` points from just after ``start`` to ``end`` on a minimum-jerk profile."""
    s = np.arange(1, chunks + 1, dtype=float) / chunks
    blend = 10 * s**3 - 15 * s**4 + 6 * s**5
    return start[None, :] + blend[:, None] * (end - start)[None, :]


def linear(start: np.ndarray, end: np.ndarray, chunks: int) -> np.ndarray:
    """``chunks`` evenly spaced points from just after ``start`` to ``end`` (constant speed)."""
    s = np.arange(1, chunks + 1, dtype=float) / chunks
    return start[None, :] + s[:, None] * (end - start)[None, :]


def chunks_for(distance: float, speed: float, chunk_s: float, minimum: int = 1) -> int:
    """Chunks needed to cover ``distance`` at an average ``speed``."""
    return max(minimum, math.ceil(distance / (speed * chunk_s)))


def move(phase: str, start: np.ndarray, end: np.ndarray, speed: float, chunk_s: float) -> Segment:
    """A smooth point-to-point move (minimum jerk, average ``speed``)."""
    distance = float(np.linalg.norm(end - start))
    return Segment(phase, min_jerk(start, end, chunks_for(distance, speed, chunk_s, minimum=2)))


def dwell(phase: str, at: np.ndarray, seconds: float, chunk_s: float) -> Segment:
    """Hold still at ``at`` for ``seconds``."""
    n = max(1, round(seconds / chunk_s))
    return Segment(phase, np.repeat(at[None, :], n, axis=0))


def put_trajectory(gripper: np.ndarray, grasp: np.ndarray, travel_z: float, release_above: np.ndarray,
                   probe_to_z: float, config: MotionConfig, chunk_s: float) -> list[Segment]:
    """The segments of one put, up to (not including) the release.

    ``gripper`` is where the gripper is now, ``grasp`` the grasp point (the
    centre of the moved block's top), ``travel_z`` the carrying height of the
    grasp point, ``release_above`` the grasp point's position just above the
    expected contact over the target, from where the slow descent goes down to
    at most ``probe_to_z`` and stops at the first contact.
    """
    above_block = np.array([grasp[0], grasp[1], max(travel_z, gripper[2])])
    lifted = np.array([grasp[0], grasp[1], travel_z])
    over_target = np.array([release_above[0], release_above[1], travel_z])
    probe_end = np.array([release_above[0], release_above[1], probe_to_z])
    start_up = np.array([gripper[0], gripper[1], above_block[2]])
    segments = []
    if start_up[2] - gripper[2] > 1e-4:
        segments.append(move("approach", gripper, start_up, config.free_speed, chunk_s))
        gripper = start_up
    segments += [
        move("approach", gripper, above_block, config.free_speed, chunk_s),
        move("descend", above_block, grasp, config.free_speed, chunk_s),
        dwell("grasp", grasp, config.grasp_dwell_s, chunk_s),
        move("lift", grasp, lifted, config.carry_speed, chunk_s),
        move("transfer", lifted, over_target, config.carry_speed, chunk_s),
        move("lower", over_target, release_above, config.carry_speed, chunk_s),
        Segment("probe", linear(release_above, probe_end,
                                chunks_for(release_above[2] - probe_to_z, config.probe_speed, chunk_s)),
                stop_on_contact=True),
    ]
    return segments


def retreat_targets(at: np.ndarray, height: float, config: MotionConfig, chunk_s: float) -> np.ndarray:
    """The empty gripper's way up after a release (played during the settle phase)."""
    top = np.array([at[0], at[1], at[2] + height])
    return move("retreat", at, top, config.free_speed * 0.5, chunk_s).targets
