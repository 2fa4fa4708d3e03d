"""Reading the world back: block poses and the symbolic state ``on(B, L)`` from contacts.

``ModelIndex`` caches the integer ids the hot loop needs (bodies, geoms, free
joint addresses, grasp welds, the mocap body) once per compiled model, so
nothing is looked up by name while physics runs.

The symbolic state after settling: a contact *supports* block B when its normal
pushes B upwards (normal z component above ``SUPPORT_NORMAL_Z``). B is
``on(B, table)`` when the table (top, rim or floor) supports it, even if it also
leans on a block; otherwise it is on the supporting block whose centre is
nearest to its own in the horizontal plane, provided B *rests* on it: B's centre
lies over that block's footprint and B lies on a face (a body axis within
``REST_TILT_DEG`` of vertical; balls excepted). A block wedged at an angle
between a triangle's slope and its neighbour rests on neither: it has fallen,
and counts as on the table like anything else that did not stay where it was put. A block touching nothing from below
(possible only when the settle cap cut a fall short) is on the block right below
its centre if there is one, else on the table.

The vocabulary lets a block carry one block (``_one_per_support``). A block that came to rest on a
block that already carries another (fallen off a triangle onto the large block the triangle stands
on, beside it) is read on the top of that tower, so that the state stays one the knowledge base can
read and nothing is believed clear that is not; ``read_placement`` also names such *stand-ins*: they
rest on no block the state puts them on, and a put that leaves its block a stand-in did not succeed
(``tabletop.sim.outcome.PutOutcome.observed``), whatever the state says.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kb.types import TABLE, State

SUPPORT_NORMAL_Z = 0.3
REST_TILT_DEG = 20.0
_REST_COS = float(np.cos(np.radians(REST_TILT_DEG)))


@dataclass(frozen=True)
class ModelIndex:
    """Integer handles into one compiled model (block order = the scene's block order)."""

    names: tuple[str, ...]
    body: np.ndarray        # (n,) body id of each block
    geom: np.ndarray        # (n,) geom id of each block
    qpos: np.ndarray        # (n,) qpos address of each block's free joint
    dof: np.ndarray         # (n,) dof address of each block's free joint
    weld: np.ndarray        # (n,) equality id of each block's grasp weld
    table_geoms: frozenset[int]
    mocap: int              # mocap id of the gripper
    gripper_body: int

    @functools.cached_property
    def _geom_to_block(self) -> dict[int, int]:
        return {int(g): i for i, g in enumerate(self.geom)}

    def block_of_geom(self) -> dict[int, int]:
        """Geom id -> block index (scene order)."""
        return self._geom_to_block


def read_poses(data, index: ModelIndex) -> dict[str, list[float]]:
    """Block -> ``[x, y, z, qw, qx, qy, qz]`` (bounding-box centre and orientation)."""
    pos = data.xpos[index.body]
    quat = data.xquat[index.body]
    return {name: [float(v) for v in (*pos[i], *quat[i])] for i, name in enumerate(index.names)}


def supports(data, index: ModelIndex) -> list[list[int]]:
    """For every block, the geoms that push it upwards (contacts after ``mj_forward``/a step)."""
    n = len(index.names)
    result: list[list[int]] = [[] for _ in range(n)]
    ncon = data.ncon
    if ncon == 0:
        return result
    contact = data.contact
    geoms = contact.geom[:ncon].tolist()
    normals = contact.frame[:ncon, 2].tolist()  # z component of the normal (geom[0] -> geom[1])
    dist = contact.dist[:ncon].tolist()
    of_geom = index.block_of_geom()
    for (g0, g1), nz, d in zip(geoms, normals, dist):
        if d > 1e-3:
            continue
        if g1 in of_geom and nz > SUPPORT_NORMAL_Z:      # g0 pushes g1 up
            result[of_geom[g1]].append(g0)
        if g0 in of_geom and -nz > SUPPORT_NORMAL_Z:     # g1 pushes g0 up
            result[of_geom[g0]].append(g1)
    return result


def read_placement(data, index: ModelIndex, bottoms: Sequence[float], *, reach: Sequence[float] | None = None,
                   round_: Sequence[bool] | None = None) -> tuple[State, frozenset[str]]:
    """The symbolic state from contacts and poses, and the stand-ins: the blocks that state puts on a
    block they do not rest on (see the module docstring).

    ``bottoms[i]`` is how far block i reaches below its centre in its current
    orientation (for the no-contact fallback); ``reach[i]`` its largest horizontal
    half extent (its footprint) and ``round_[i]`` whether it is a ball (no face to
    lie on). Without ``reach`` every supporting block counts as carrying.
    """
    of_geom = index.block_of_geom()
    pos = data.xpos[index.body]
    mapping: dict[str, str] = {}
    touching: dict[str, list[str]] = {}
    for i, geoms in enumerate(supports(data, index)):
        name = index.names[i]
        if any(g in index.table_geoms for g in geoms):
            mapping[name] = TABLE
            continue
        below = [of_geom[g] for g in geoms if g in of_geom and of_geom[g] != i]
        if not below:
            below = [j for j in range(len(index.names)) if j != i and pos[j, 2] < pos[i, 2]
                     and np.linalg.norm(pos[j, :2] - pos[i, :2]) < 0.03]
            if not below or pos[i, 2] - bottoms[i] < 0.004:
                mapping[name] = TABLE
                continue
        below.sort(key=lambda j: float(np.linalg.norm(pos[j, :2] - pos[i, :2])))
        if reach is not None:
            flat = bool(round_ and round_[i]) or _lies_on_a_face(data.xmat[index.body[i]])
            below = [j for j in below if flat and np.linalg.norm(pos[j, :2] - pos[i, :2]) <= reach[j] + 0.002]
            if not below:  # leaning or wedged, resting on no block: fallen
                mapping[name] = TABLE
                continue
        mapping[name] = index.names[below[0]]
        touching[name] = [index.names[j] for j in below]
    heights = {name: float(pos[i, 2]) for i, name in enumerate(index.names)}
    stand_ins: set[str] = set()
    state = _break_cycles(_one_per_support(mapping, touching, heights, stand_ins))
    return state, frozenset(stand_ins)


def _lies_on_a_face(xmat: np.ndarray) -> bool:
    """Some body axis is within ``REST_TILT_DEG`` of vertical (row 2 of the rotation matrix)."""
    return float(np.max(np.abs(np.asarray(xmat).reshape(3, 3)[2]))) >= _REST_COS


def _one_per_support(mapping: dict[str, str], touching: dict[str, list[str]],
                     heights: dict[str, float], stand_ins: set[str] | None = None) -> dict[str, str]:
    """The vocabulary lets one block carry at most one block. When two claim the same
    support (a block that fell leans on a tower and its base), the lowest keeps it; a
    higher one is on another block it touches that carries nothing yet, else on the top
    of the tower that rises from the shared support: a stand-in (added to ``stand_ins``).
    """
    for _ in range(len(mapping) + 1):
        claims: dict[str, list[str]] = {}
        for block, loc in mapping.items():
            if loc != TABLE:
                claims.setdefault(loc, []).append(block)
        crowded = next(((loc, bs) for loc, bs in claims.items() if len(bs) > 1), None)
        if crowded is None:
            return mapping
        keeper, *others = sorted(crowded[1], key=lambda b: heights[b])
        for block in others:
            carried = {loc for b, loc in mapping.items() if loc != TABLE and b != block}
            free = [b for b in touching.get(block, ()) if b not in carried and heights[b] < heights[block]]
            mapping[block] = free[0] if free else _tower_top(keeper, mapping, heights, exclude=block)
            if stand_ins is not None and not free:
                stand_ins.add(block)
    return mapping


def _tower_top(start: str, mapping: dict[str, str], heights: dict[str, float], *, exclude: str) -> str:
    """The highest block reached by climbing from ``start`` (the lowest claimant at each level)."""
    cur, seen = start, {start}
    while True:
        above = [b for b, loc in mapping.items() if loc == cur and b != exclude and b not in seen]
        if not above:
            return cur
        cur = min(above, key=lambda b: heights[b])
        seen.add(cur)


def _break_cycles(mapping: dict[str, str]) -> State:
    """Guard against a support cycle (physically impossible, numerically conceivable):
    the block where the cycle closes is put on the table."""
    for start in list(mapping):
        seen: list[str] = []
        cur = start
        while cur != TABLE and cur not in seen:
            seen.append(cur)
            cur = mapping[cur]
        if cur != TABLE:
            mapping[cur] = TABLE
    return State.from_mapping(mapping)
