"""The tabletop as a dm-control composer task, handed its parts and delegating to them.

Shaped like ``dm_control/manipulation/lift.py``: the task holds episode logic
only, and each job has its own helper:

* the scene graph, ``model.TableModel`` (arena, block entities, gripper, welds),
  and its binding to a compiled physics, ``model.bind`` (handles, stepping loop
  ``physics_loop.PhysicsLoop``, state reader);
* episode setup, ``placer.TowerPlacer``: ``initialize_episode`` lays the blocks
  out in the requested state (towers placed exactly, then settled by physics);
* the gripper's script, ``put.ScriptedPut``: ``before_step`` executes one
  ``put(B, L)`` (the action is an index into ``scene.actions()``) as a scripted
  trajectory and a settle phase; a put's physical duration varies, so it drives
  the physics itself and the composer control step adds a single step after it;
* the hidden-rule judge, ``hidden_rules.HiddenRules``: a put it forbids is
  released off-centre and falls; nothing robot-facing mentions it;
* which puts can be attempted at all, ``kb.types.put_error``.

``get_reward`` / ``get_discount`` / ``should_terminate_episode`` report the put's
reward (``tabletop.sim.outcome``) and end the episode when the goal holds.
``put`` is also the Python API that ``Simulator`` uses directly; ``make_task``
builds a task with its parts.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from dm_env import specs

from kb.types import TABLE, Action, Block, State, check_put, check_state, put_error
from tabletop.scenario import Scene
from tabletop.sim.arena import TableArena
from tabletop.sim.backend import composer, observable
from tabletop.sim.faults import Injection
from tabletop.sim.hidden_rules import HiddenRules
from tabletop.sim.model import Binding, TableModel, bind, model_signature, paint
from tabletop.sim.motion import MotionConfig
from tabletop.sim.outcome import FAILURE_REWARD, PutOutcome
from tabletop.sim.perception import ModelIndex, read_poses
from tabletop.sim.physics_loop import FrameCallback, PhysicsLoop, SettleConfig
from tabletop.sim.placer import TowerPlacer
from tabletop.sim.put import ScriptedPut
from tabletop.sim.variation import BlockVariation, Variation


def check_action(scene: Scene, state: State, action: Action) -> None:
    """Old spelling of ``kb.types.check_put(state, action)`` (``scene`` is unused), kept for one release."""
    check_put(state, action)


class TabletopTask(composer.Task):
    """One scene on the table; see the module docstring for the parts and the hooks.

    ``model`` (shared read-only) must have been built for blocks of the scene's
    names, shapes and sizes; ``put`` and ``placer`` for the scene's blocks on its
    arena. ``rng`` drives jitter and release spin; ``rules`` judges hidden rules
    (default: the scene's).
    """

    def __init__(self, scene: Scene, model: TableModel, put: ScriptedPut, placer: TowerPlacer, *,
                 rng: np.random.Generator, rules: HiddenRules | None = None,
                 frame_callback: FrameCallback | None = None, frame_every: int = 10) -> None:
        if model.signature != model_signature(scene.blocks):
            raise ValueError("the table model was built for other blocks")
        self._scene = scene
        self._model = model
        self._put = put
        self._placer = placer
        self._rules = HiddenRules(scene.blocks, scene.hidden_rules) if rules is None else rules
        self._own_rules = rules is not None  # a judge of the caller's: ``recolour`` cannot rebuild it
        self._rng = rng
        self._frame_callback = frame_callback
        self._frame_every = frame_every
        self._actions = scene.actions()
        self._names = scene.block_names
        self._task_observables = {
            "on": observable.Generic(lambda physics: self.state_array()),
            "poses": observable.Generic(lambda physics: self.pose_array(physics)),
        }
        for obs in self._task_observables.values():
            obs.enabled = True
        self._bound: Binding | None = None
        self._state = scene.initial
        self._last: PutOutcome | None = None
        self._injection: Injection | None = None
        self._puts = 0
        self.max_puts: int | None = None

    # -- composer plumbing -------------------------------------------------------------------
    @property
    def root_entity(self) -> TableArena:
        return self._model.arena

    @property
    def task_observables(self) -> dict:
        return self._task_observables

    @property
    def scene(self) -> Scene:
        return self._scene

    @property
    def actions(self) -> list[Action]:
        return list(self._actions)

    @property
    def state(self) -> State:
        """The symbolic state last read back from physics."""
        return self._state

    @property
    def loop(self) -> PhysicsLoop | None:
        """The stepping loop of the compiled model (None before ``after_compile``)."""
        return None if self._bound is None else self._bound.loop

    @property
    def factors(self):
        """The friction and mass factors the last reset drew (``variation.Factors``); None without
        ``[physics]`` variation."""
        variation = self._placer.variation
        return None if variation is None else variation.factors

    @property
    def rng(self) -> np.random.Generator:
        return self._rng

    @rng.setter
    def rng(self, rng: np.random.Generator) -> None:
        self._rng = rng

    def action_spec(self, physics) -> specs.DiscreteArray:
        return specs.DiscreteArray(num_values=len(self._actions), dtype=np.int32, name="put")

    @property
    def model(self) -> TableModel:
        return self._model

    @property
    def index(self) -> ModelIndex | None:
        """Integer handles into the compiled model (None before ``after_compile``)."""
        return None if self._bound is None else self._bound.index

    def after_compile(self, physics, random_state) -> None:
        index = self._model.index(physics, self._names)
        paint(physics, index, self._scene.blocks)  # the colours of now (``recolour`` may come first)
        self._bind(physics, index)

    def bind_copy(self, physics, index: ModelIndex) -> None:
        """Use a copy of a model compiled before from the same ``TableModel`` (same ids),
        painting the blocks in this scene's colours."""
        paint(physics, index, self._scene.blocks)
        self._bind(physics, index)

    def recolour(self, physics, blocks: tuple[Block, ...]) -> None:
        """Give the blocks other colours, their names, shapes and sizes unchanged: the same
        compiled model serves them (colour changes no physics), repainted, with the hidden rules
        judging the new colours."""
        if model_signature(blocks) != self._model.signature:
            raise ValueError("recolour changes only colours: the blocks' names, shapes and sizes must stay")
        if self._own_rules:
            raise ValueError("recolour rebuilds the scene's hidden-rule judge; this task was given its own")
        self._scene = self._scene.with_blocks(tuple(blocks))
        self._rules = HiddenRules(self._scene.blocks, self._scene.hidden_rules)
        if self._bound is not None:
            paint(physics, self._bound.index, self._scene.blocks)

    def _bind(self, physics, index: ModelIndex) -> None:
        self._bound = bind(physics, index, self._scene.blocks, frame_callback=self._frame_callback,
                           frame_every=self._frame_every)

    def _loop(self, physics) -> PhysicsLoop:
        """The loop of ``physics``, binding it first when it is not the physics bound last."""
        if self._bound is None or self._bound.data_id != id(physics.data.ptr):
            self._bind(physics, self._model.index(physics, self._names))
        assert self._bound is not None
        return self._bound.loop

    # -- episode hooks -----------------------------------------------------------------------
    def initialize_episode(self, physics, random_state) -> None:
        self.lay_out(physics, self._scene.initial)

    def lay_out(self, physics, state: State, *, home: Sequence[str] | None = None,
                parked: Sequence[str] = (), jitter: float = 0.0) -> State:
        """Place the blocks in ``state`` (``TowerPlacer.place``: exactly, or each up to ``jitter`` off the
        one below), settle, read the state back."""
        check_state(state, self._names)
        loop = self._loop(physics)
        self._placer.place(loop, state, rng=self._rng, home=home, parked=parked, jitter=jitter)
        self._state = self._read_placement(loop)[0]
        self._last = None
        self._puts = 0
        return self._state

    def before_step(self, physics, action, random_state) -> None:
        chosen = self._actions[int(np.asarray(action).reshape(()))]
        reason = put_error(self._state, chosen)
        if reason is None:
            self._last = self.put(physics, chosen)
        else:
            self._last = self.refused(chosen, reason, physics)
            self._puts += 1

    def get_reward(self, physics) -> float:
        return 0.0 if self._last is None else float(self._last.reward)

    def get_discount(self, physics) -> float:
        """0 when the goal holds (termination); 1 otherwise, also when ``max_puts`` truncates."""
        return 0.0 if self._last is not None and self._last.goal_reached else 1.0

    def should_terminate_episode(self, physics) -> bool:
        """The goal holds, or the episode has used its ``max_puts`` (when set)."""
        if self._last is None:
            return False
        if self._last.goal_reached:
            return True
        return self.max_puts is not None and self._puts >= self.max_puts

    # -- observations ------------------------------------------------------------------------
    def state_array(self) -> np.ndarray:
        """The symbolic state as ``(n,)`` int32: 0 = on the table, k = on block k-1 (scene order)."""
        where = self._state.as_dict()
        code = {TABLE: 0, **{n: i + 1 for i, n in enumerate(self._names)}}
        return np.array([code[where[n]] for n in self._names], dtype=np.int32)

    def pose_array(self, physics) -> np.ndarray:
        """Block poses ``(n, 7)``: position and quaternion (w, x, y, z), scene order."""
        loop = self._loop(physics)
        body = loop.index.body
        return np.concatenate([loop.data.xpos[body], loop.data.xquat[body]], axis=1)

    def gripper_pose(self, physics) -> list[float]:
        """The gripper's ``[x, y, z, qw, qx, qy, qz]``."""
        loop = self._loop(physics)
        m = loop.index.mocap
        return [float(v) for v in (*loop.data.mocap_pos[m], *loop.data.mocap_quat[m])]

    def poses(self, physics) -> dict[str, list[float]]:
        loop = self._loop(physics)
        return read_poses(loop.data, loop.index)

    # -- the put -----------------------------------------------------------------------------
    def inject_instability(self, kind: str = "force", phase: str = "transfer") -> None:
        """Make the next put's physics blow up in ``phase`` (for tests of fault handling)."""
        self._injection = Injection(kind, phase)

    def refused(self, action: Action, reason: str, physics) -> PutOutcome:
        """The outcome of an impossible action chosen through an adapter: failed, no physics."""
        before = self._state
        return PutOutcome(action, before.apply(action) if action.block in self._names else before, False,
                          before, self.poses(physics), 0, FAILURE_REWARD,
                          self._scene.goal.satisfied(before), f"impossible: {reason}")

    def put(self, physics, action: Action, *, forbidden: bool | None = None) -> PutOutcome:
        """Execute ``put(B, L)`` in physics and observe what happened.

        Raises ``ValueError`` before any physics when the put is impossible
        (``kb.types.put_error``). A MuJoCo instability ends the put as a failure: the
        state from before it is restored and ``fault`` names the warning.
        ``forbidden`` overrides the hidden rules' verdict (the probe shares one
        model between cells that differ only in colour); ``None`` asks them.
        """
        check_put(self._state, action)
        loop = self._loop(physics)
        before = self._state
        injection, self._injection = self._injection, None
        verdict = self._rules.forbid(action, before) if forbidden is None else forbidden
        start = loop.steps
        fault = loop.guarded(lambda: self._put.run(loop, action, forbidden=verdict, rng=self._rng,
                                                   injection=injection))
        stand_ins: frozenset[str] = frozenset()
        if fault is None:
            self._state, stand_ins = self._read_placement(loop)
        self._puts += 1
        self._last = PutOutcome.observed(action, before, self._state, self._scene.goal,
                                         read_poses(loop.data, loop.index), loop.steps - start, fault,
                                         stand_in=action.block in stand_ins)
        return self._last

    def _read_placement(self, loop: PhysicsLoop) -> tuple[State, frozenset[str]]:
        assert self._bound is not None
        return self._bound.reader.read_placement(loop.data)


def make_task(scene: Scene, *, rng: np.random.Generator, jitter: float = 0.0, settle: SettleConfig | None = None,
              motion: MotionConfig | None = None, frame_callback: FrameCallback | None = None,
              frame_every: int = 10, model: TableModel | None = None,
              variation: Variation | None = None) -> TabletopTask:
    """A task over ``scene`` with its parts built; ``model`` may be a ``TableModel`` built
    before for blocks of the same names, shapes and sizes (by default a new one). ``variation``:
    the blocks' friction and mass drawn anew at every reset (``tabletop.sim.variation``)."""
    settle = settle or SettleConfig()
    varied = BlockVariation(variation) if variation is not None and variation.active else None
    model = TableModel(scene.blocks) if model is None else model
    put = ScriptedPut(scene.blocks, model.arena, motion=motion, settle=settle, jitter=jitter)
    return TabletopTask(scene, model, put, TowerPlacer(scene.blocks, model.arena, settle, varied), rng=rng,
                        frame_callback=frame_callback, frame_every=frame_every)
