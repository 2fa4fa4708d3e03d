"""The MJCF side of a scene and its binding to one compiled physics.

``TableModel`` is the composer scene graph (arena, block entities, mocap gripper,
grasp welds). It depends only on the blocks' names, shapes and sizes
(``model_signature``), not on their colours, because building it through PyMJCF
costs far more than a put: the simulator compiles one per signature and shares
it read-only between scenes that differ only in colour (the learner's scene
variations, the probe's cells), repainting each copy (``paint``).

``bind`` turns a compiled physics into what the task drives: the integer
handles (``perception.ModelIndex``), the stepping loop (``physics_loop.PhysicsLoop``)
and the ``StateReader``, so that nothing is looked up by name while physics runs.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kb.types import Block, State, geometry
from tabletop.sim.arena import TableArena
from tabletop.sim.backend import mujoco
from tabletop.sim.block import BlockEntity
from tabletop.sim.geometry import BlockGeometry, block_geometry
from tabletop.sim.gripper import Gripper
from tabletop.sim.layout import vertical_extent
from tabletop.sim.perception import ModelIndex, read_placement
from tabletop.sim.physics_loop import FrameCallback, PhysicsLoop

# Where the empty gripper waits at reset, above the middle of the table (m).
HOME = np.array([0.0, 0.0, 0.30])
# Stiffness of the grasp weld (MuJoCo solref: time constant, damping ratio).
WELD_SOLREF = (0.01, 1.0)


def model_signature(blocks: tuple[Block, ...]) -> tuple[tuple[str, str, str], ...]:
    """What a ``TableModel`` depends on: ``kb.types.geometry``, every block's name, shape and size."""
    return geometry(blocks)


class TableModel:
    """The arena with its block entities, the gripper and one (inactive) grasp weld per block."""

    def __init__(self, blocks: tuple[Block, ...]) -> None:
        self.signature = model_signature(blocks)
        self.arena = TableArena()
        self.entities = {b.name: BlockEntity(b) for b in blocks}
        self.frames = {name: self.arena.add_free_entity(e) for name, e in self.entities.items()}
        self.gripper = Gripper()
        gripper_frame = self.gripper.mount(self.arena)
        gripper_frame.pos = HOME
        self.welds = {}
        for name, entity in self.entities.items():
            hz = entity.geometry.half_extents[2]
            self.welds[name] = self.arena.mjcf_model.equality.add(
                "weld", name=f"grasp_{name}", body1=gripper_frame, body2=self.frames[name],
                active="false", relpose=[0.0, 0.0, -hz, 1.0, 0.0, 0.0, 0.0], solref=list(WELD_SOLREF))
        for entity in self.entities.values():
            entity.observables.position.enabled = True
            entity.observables.orientation.enabled = True
        self.gripper.observables.position.enabled = True

    def index(self, physics, names: tuple[str, ...]) -> ModelIndex:
        """The integer handles of this model compiled into ``physics`` (blocks in ``names`` order)."""
        model = physics.model.ptr
        body = np.array([physics.bind(self.frames[n]).element_id for n in names], dtype=int)
        geom = np.array([physics.bind(self.entities[n].geom).element_id for n in names], dtype=int)
        jnt = model.body_jntadr[body]
        dof = model.jnt_dofadr[jnt]
        if not np.array_equal(dof, 6 * np.arange(len(names))):
            raise RuntimeError("block free joints are expected to own the first 6n dofs, in scene order")
        gripper_body = model.body(self.gripper.frame.full_identifier).id
        return ModelIndex(
            names=names, body=body, geom=geom, qpos=model.jnt_qposadr[jnt].astype(int), dof=dof.astype(int),
            weld=np.array([physics.bind(self.welds[n]).element_id for n in names], dtype=int),
            table_geoms=frozenset(int(physics.bind(g).element_id) for g in self.arena.table_geoms()),
            mocap=int(model.body_mocapid[gripper_body]), gripper_body=int(gripper_body))


def paint(physics, index: ModelIndex, blocks: tuple[Block, ...]) -> None:
    """Colour the blocks of a copied compiled model as ``blocks`` say (same names, same order)."""
    rgba = physics.model.ptr.geom_rgba
    for i, block in enumerate(blocks):
        rgba[index.geom[i]] = block_geometry(block).rgba


class StateReader:
    """Reads the symbolic state of a physics on a private copy of its model that never sleeps.

    MuJoCo skips contacts between sleeping bodies, and reading the state must neither miss
    them nor disturb the simulation, so the reader copies the positions into its own data
    and computes the contacts there afresh (``perception.read_placement`` interprets them).
    """

    def __init__(self, model, index: ModelIndex, geometries: Sequence[BlockGeometry]) -> None:
        self._model = copy.deepcopy(model)
        self._model.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        self._data = mujoco.MjData(self._model)
        self._index = index
        self._geometries = list(geometries)
        self._reach = [max(g.half_extents[:2]) for g in self._geometries]
        self._round = [g.kind == "sphere" for g in self._geometries]

    def read_placement(self, data) -> tuple[State, frozenset[str]]:
        """The state of ``data`` (data of the model copied) from its positions alone, and the blocks
        it puts on a block they do not rest on (stand-ins, ``perception.read_placement``)."""
        seeing = self._data
        seeing.qpos[:] = data.qpos
        seeing.mocap_pos[:] = data.mocap_pos
        seeing.mocap_quat[:] = data.mocap_quat
        mujoco.mj_fwdPosition(self._model, seeing)
        quat = seeing.xquat[self._index.body]
        bottoms = [vertical_extent(g, quat[k])[0] for k, g in enumerate(self._geometries)]
        return read_placement(seeing, self._index, bottoms, reach=self._reach, round_=self._round)


@dataclass(frozen=True)
class Binding:
    """What the task drives in one compiled physics; ``data_id`` tells a rebuilt physics apart."""

    index: ModelIndex
    loop: PhysicsLoop
    reader: StateReader
    data_id: int


def bind(physics, index: ModelIndex, blocks: tuple[Block, ...], *,
         frame_callback: FrameCallback | None, frame_every: int) -> Binding:
    """The stepping loop and the state reader of ``physics``, over the handles ``index``."""
    loop = PhysicsLoop(physics, index, frame_callback=frame_callback, frame_every=frame_every)
    reader = StateReader(physics.model.ptr, index, [block_geometry(b) for b in blocks])
    return Binding(index, loop, reader, id(physics.data.ptr))
