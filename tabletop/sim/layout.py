"""Where things go on the table: reset layouts, free spots, heights and footprints of posed blocks.

Pure numpy over ``BlockGeometry`` values and poses; no MuJoCo. Poses are
``(pos (3,), quat (4,) w-x-y-z)`` of a block's bounding-box centre.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from kb.types import TABLE, State
from tabletop.sim.geometry import BlockGeometry

UPRIGHT = np.array([1.0, 0.0, 0.0, 0.0])
# Horizontal gap kept between a block put on the table and its neighbours (m).
TABLE_GAP = 0.012
# Where parked blocks stand on the floor, far from the table (m).
PARKING_START = (1.5, 1.5)
PARKING_SPACING = 0.25


def quat_to_mat(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = quat
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def mat_to_quat(rot: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix, with w >= 0."""
    m = rot
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = np.array([0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s])
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = np.array([(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s])
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = np.array([(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s])
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = np.array([(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s])
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def _signed_permutations(allow_permutation: bool) -> list[np.ndarray]:
    """Proper rotations that map the axes onto (signed) axes: 24 with permutations, 4 without."""
    perms = ([(0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)]
             if allow_permutation else [(0, 1, 2)])
    result = []
    for perm in perms:
        for signs in np.ndindex(2, 2, 2):
            rot = np.zeros((3, 3))
            for row, col in enumerate(perm):
                rot[row, col] = 1.0 if signs[row] == 0 else -1.0
            if np.linalg.det(rot) > 0:
                result.append(rot)
    return result


# Rotations that leave each shape looking the same, all keeping the carrying pose
# "upright" (resting face down): the gripper may hold a block in any of them.
_CUBE_TURNS = _signed_permutations(True)
_BOX_TURNS = _signed_permutations(False)
_PRISM_TURNS = [np.eye(3), np.diag([-1.0, -1.0, 1.0])]


def carry_orientation(geo: BlockGeometry, shape: str, quat: np.ndarray) -> np.ndarray:
    """The orientation the gripper holds a block in: upright, yaw 0, as near to ``quat`` as the
    block's symmetry allows (a cube may be held on any face, a flat rectangle either side up,
    a cylinder at its current yaw, a ball as it is). Returns a quaternion (w, x, y, z).
    """
    current = quat_to_mat(quat)
    if geo.kind == "sphere":
        return np.asarray(quat, dtype=float) / np.linalg.norm(quat)
    if geo.kind == "cylinder":
        axis = current[:, 2]
        target = np.array([0.0, 0.0, 1.0 if axis[2] >= 0 else -1.0])
        return mat_to_quat(_swing(axis, target) @ current)
    turns = _CUBE_TURNS if shape == "square" else _PRISM_TURNS if geo.kind == "mesh" else _BOX_TURNS
    best = max(turns, key=lambda turn: float(np.trace(current.T @ turn)))
    return mat_to_quat(best)


def _swing(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector ``a`` to unit vector ``b``."""
    v = np.cross(a, b)
    c = float(a @ b)
    if c < -1 + 1e-9:  # opposite: half turn about any perpendicular axis
        perp = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        perp /= np.linalg.norm(perp)
        return 2 * np.outer(perp, perp) - np.eye(3)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1 + c)


def hull_points(geo: BlockGeometry) -> np.ndarray:
    """Points in the block frame whose convex hull is the block (a cylinder as a 32-gon prism)."""
    hx, hy, hz = geo.half_extents
    if geo.kind == "mesh" and geo.vertices is not None:
        return np.asarray(geo.vertices, dtype=float)
    if geo.kind == "cylinder":
        angles = np.linspace(0.0, 2 * np.pi, 32, endpoint=False)
        ring = np.stack([hx * np.cos(angles), hx * np.sin(angles)], axis=1)
        return np.concatenate([np.column_stack([ring, np.full(32, -hz)]),
                               np.column_stack([ring, np.full(32, hz)])])
    return np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])


def vertical_extent(geo: BlockGeometry, quat: np.ndarray) -> tuple[float, float]:
    """How far the block reaches below and above its centre (both >= 0) in this orientation."""
    if geo.kind == "sphere":
        return geo.half_extents[0], geo.half_extents[0]
    z = hull_points(geo) @ quat_to_mat(quat)[2]
    return float(-z.min()), float(z.max())


def footprint_radius(geo: BlockGeometry, quat: np.ndarray = UPRIGHT) -> float:
    """Horizontal distance from the centre to the farthest point of the block, in this orientation."""
    if geo.kind == "sphere":
        return geo.half_extents[0]
    world = hull_points(geo) @ quat_to_mat(quat).T
    return float(np.linalg.norm(world[:, :2], axis=1).max())


def horizontal_reach(geo: BlockGeometry, quat: np.ndarray, direction: np.ndarray) -> float:
    """How far the block reaches from its centre along a horizontal unit ``direction``."""
    if geo.kind == "sphere":
        return geo.half_extents[0]
    world = hull_points(geo) @ quat_to_mat(quat).T
    return float((world[:, :2] @ direction[:2]).max())


def tower_layout(state: State, geometries: Mapping[str, BlockGeometry], slots: np.ndarray,
                 order: Sequence[str], parked: Sequence[str] = (), floor_z: float = -0.75, *,
                 jitter: float = 0.0, rng: np.random.Generator | None = None
                 ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Upright poses laying out ``state``: each tower on its bottom block's home slot.

    Block ``order[i]`` has home slot ``i``; every block of a tower stands centred
    on the one below it, touching it, or with ``jitter = j > 0`` metres off that centre
    by a point drawn uniformly from the disc of radius j (from ``rng``), as a put's
    release point is (``tabletop.sim.put``): the tower as puts could have built it.
    Physics then settles the layout (a block stacked on a triangle or a ball falls off
    there, as it would in the world).
    ``parked`` blocks (on the table in ``state``, carrying nothing) stand apart on
    the floor, ``PARKING_SPACING`` apart from ``PARKING_START`` on: out of every
    interaction with the table, and asleep (MuJoCo skips them).
    """
    parked_set = set(parked)
    home = {name: i for i, name in enumerate(n for n in order if n not in parked_set)}
    poses: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for k, name in enumerate(parked):
        if state.location(name) != TABLE or not state.is_clear(name):
            raise ValueError(f"a parked block must stand alone on the table in the state, not {name}")
        half = geometries[name].half_extents[2]
        poses[name] = (np.array([PARKING_START[0] + PARKING_SPACING * k, PARKING_START[1], floor_z + half]),
                       UPRIGHT.copy())
    for tower in state.towers():
        if tower[0] in parked_set:
            continue
        x, y, _ = slots[home[tower[0]]]
        z = 0.0
        for level, name in enumerate(tower):
            if level and jitter > 0:
                if rng is None:
                    raise ValueError("a layout with jitter needs a random generator")
                radius, angle = jitter * np.sqrt(rng.random()), 2 * np.pi * rng.random()
                x, y = x + radius * np.cos(angle), y + radius * np.sin(angle)
            half = geometries[name].half_extents[2]
            poses[name] = (np.array([x, y, z + half]), UPRIGHT.copy())
            z += 2 * half
    missing = set(order) - set(poses)
    if missing:
        raise ValueError(f"state {state} does not place {sorted(missing)} in towers from the table")
    return poses


def free_table_spot(moved: BlockGeometry, others: Sequence[tuple[BlockGeometry, np.ndarray, np.ndarray]],
                    slots: np.ndarray, table_half: tuple[float, float], near: np.ndarray) -> np.ndarray:
    """An ``(x, y)`` on the table where ``moved`` fits without touching any other block.

    The free slot nearest to ``near`` when there is one; otherwise the point of a
    fine grid with the most clearance. ``others`` are ``(geometry, centre, quat)`` of
    every other block (wherever it is: blocks in towers count too).
    """
    radius = footprint_radius(moved)
    centres = np.array([c[:2] for _, c, _ in others]) if others else np.zeros((0, 2))
    radii = np.array([footprint_radius(g, q) for g, _, q in others]) if others else np.zeros(0)
    limit = np.array(table_half) - radius - TABLE_GAP

    def clearance(points: np.ndarray) -> np.ndarray:
        inside = np.all(np.abs(points) <= limit, axis=1)
        if len(centres) == 0:
            gaps = np.full(len(points), np.inf)
        else:
            d = np.linalg.norm(points[:, None, :] - centres[None, :, :], axis=2)
            gaps = (d - radii[None, :] - radius).min(axis=1)
        return np.where(inside, gaps, -np.inf)

    slot_xy = slots[:, :2]
    gaps = clearance(slot_xy)
    free = np.flatnonzero(gaps >= TABLE_GAP)
    if free.size:
        dist = np.linalg.norm(slot_xy[free] - near[:2], axis=1)
        return slot_xy[free[int(np.argmin(dist))]].copy()
    xs = np.linspace(-limit[0], limit[0], 31)
    ys = np.linspace(-limit[1], limit[1], 25)
    grid = np.array([[x, y] for y in ys for x in xs])
    return grid[int(np.argmax(clearance(grid)))].copy()
