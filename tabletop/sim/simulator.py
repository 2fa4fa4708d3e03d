"""The facade the learner, the CLI and the probe use: one scene in MuJoCo, put by put.

``Simulator`` compiles the composer task's model once and drives the task's
hooks directly (no dm_env time steps): ``reset`` lays out any valid state,
``execute`` runs one ``put`` in physics and returns a ``PutOutcome``
(``tabletop.sim.outcome`` documents the reward).

Physics in brief (details in ``tabletop.sim.task`` and ``tabletop.sim.put``): MuJoCo 2 ms steps,
implicit-fast integration, sleeping of bodies at rest (MuJoCo's island sleep:
the cost of a put grows with what moves, not with what stands on the table); a
put is a scripted trajectory of a mocap gripper that holds the block through a
weld, lowers it until it touches the target and lets go, then a settle phase.
On release the gripper gives the block a small spin (``put.RELEASE_SPIN``),
so unstable equilibria (a block on a ridge or on a ball) resolve as in the world.

Placement jitter: with ``jitter = j > 0`` metres, every put's release point is
moved by a random offset drawn uniformly from a disc of radius ``j``. Jitter
and release spin come from the simulator's own ``np.random.Generator``, seeded
by ``seed``: the same scene, seed and calls give identical poses.

Friction and mass variation (``[physics] friction_variation`` / ``mass_variation``, relative
spreads, default 0): every reset (the first layout included) multiplies each block's sliding
friction and mass by factors drawn uniformly from ``[1 - v, 1 + v]`` from the same generator
(``tabletop.sim.variation``); ``factors`` shows the last draw. At 0 nothing is drawn.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Sequence

import numpy as np

from kb.types import Action, Block, State, check_put, put_error
from tabletop.scenario import Scene
from tabletop.sim.backend import GL_BACKEND, mjcf
from tabletop.sim.model import TableModel, model_signature
from tabletop.sim.motion import MotionConfig
from tabletop.sim.outcome import PutOutcome
from tabletop.sim.perception import ModelIndex
from tabletop.sim.physics_loop import SettleConfig
from tabletop.sim.task import TabletopTask, make_task
from tabletop.sim.variation import Factors, Variation

__all__ = ["PutOutcome", "Simulator"]

DEFAULT_SETTLE_CAP_S = SettleConfig().cap_s
DEFAULT_FRAME_EVERY = 10
# Compiled models kept for reuse, keyed by the blocks' names, shapes and sizes:
# building the MJCF through PyMJCF costs far more than a put, and the learner's
# scene variations and the probe's cells differ only in colour. A new simulator
# gets its own copy of the compiled model and data, repainted in its colours.
COMPILED_CACHE_SIZE = 64
_COMPILED: OrderedDict[tuple, tuple[TableModel, object, ModelIndex]] = OrderedDict()


class Simulator:
    """One scene on the physical table.

    ``settle_cap_s`` caps the settle phase after each put (simulated seconds);
    ``early_settle`` ends it as soon as every block is at rest.
    ``frame_callback(sim_time, poses)`` is called every ``frame_every`` physics
    steps during a put with the block poses plus ``"gripper"`` (None: no overhead).
    ``physics_trials`` counts the puts executed in MuJoCo since construction.
    ``friction_variation`` / ``mass_variation`` (relative spreads, drawn per reset): None takes
    them from the scene's ``[physics]`` table (default 0); the scene's jitter is passed explicitly.
    """

    def __init__(self, scene: Scene, *, seed: int = 0, jitter: float = 0.0,
                 settle_cap_s: float = DEFAULT_SETTLE_CAP_S, early_settle: bool = True,
                 frame_callback: Callable[[float, dict[str, list[float]]], None] | None = None,
                 frame_every: int = DEFAULT_FRAME_EVERY, motion: MotionConfig | None = None,
                 friction_variation: float | None = None, mass_variation: float | None = None) -> None:
        if settle_cap_s <= 0:
            raise ValueError(f"settle_cap_s must be positive, got {settle_cap_s}")
        if frame_every < 1:
            raise ValueError(f"frame_every must be >= 1, got {frame_every}")
        self.scene = scene
        self.seed = int(seed)
        self.jitter = float(jitter)
        self._rng = np.random.default_rng(self.seed)
        if friction_variation is None or mass_variation is None:
            from tabletop.sim.params import physics_params

            table = physics_params(scene.params.get("physics"), scene.source)
            friction_variation = table.friction_variation if friction_variation is None else friction_variation
            mass_variation = table.mass_variation if mass_variation is None else mass_variation
        self.variation = Variation(float(friction_variation), float(mass_variation))
        settle = SettleConfig(cap_s=float(settle_cap_s), early=bool(early_settle))
        key = model_signature(scene.blocks)
        cached = _COMPILED.get(key)
        self._task = make_task(scene, rng=self._rng, jitter=self.jitter, settle=settle,
                               motion=motion or MotionConfig(), frame_callback=frame_callback,
                               frame_every=frame_every, model=None if cached is None else cached[0],
                               variation=self.variation)
        if cached is None:
            self._physics = mjcf.Physics.from_mjcf_model(self._task.root_entity.mjcf_model)
            self._task.after_compile(self._physics, None)
            assert self._task.index is not None
            _COMPILED[key] = (self._task.model, self._physics.copy(share_model=False), self._task.index)
            while len(_COMPILED) > COMPILED_CACHE_SIZE:
                _COMPILED.popitem(last=False)
        else:
            _COMPILED.move_to_end(key)
            self._physics = cached[1].copy(share_model=False)
            self._task.bind_copy(self._physics, cached[2])
        self.physics_trials = 0
        self._renderer_failed = GL_BACKEND is None
        self._task.lay_out(self._physics, scene.initial)

    # -- episodes ----------------------------------------------------------------------------
    def reset(self, state: State | None = None, *, seed: int | None = None,
              home: Sequence[str] | None = None, parked: Sequence[str] = (), layout_jitter: float = 0.0) -> State:
        """Lay the blocks out in ``state`` (default: the scene's initial state) and settle.

        Towers stand on their bottom block's home slot, each block exactly on the
        one below, or with ``layout_jitter`` (metres, default 0) off the centre of the
        one below at random within that radius, as puts with that placement jitter
        could have built them; physics then settles them, so an unstable layout (a
        block on a triangle) resolves as it would in the world. Returns the state
        read back. ``seed`` re-seeds the placement jitter. ``home`` orders the blocks for the
        home slots (default: scene order); ``parked`` blocks (alone on the table in
        ``state``) stand on the floor far away instead, out of the experiment.
        Raises ``ValueError`` for a state that does not place every block in
        towers on the table.
        """
        if seed is not None:
            self.seed = int(seed)
            self._rng = np.random.default_rng(self.seed)
            self._task.rng = self._rng
        return self._task.lay_out(self._physics, state or self.scene.initial, home=home, parked=parked,
                                  jitter=layout_jitter)

    def execute(self, action: Action) -> PutOutcome:
        """Execute ``put(B, L)`` in physics.

        Raises ``ValueError`` before any physics when the put is impossible
        (unknown block or location, onto itself, the block carries another, the
        target already carries another). A MuJoCo instability ends it as a failed
        action with ``fault`` set; the simulator stays usable.
        """
        return self._execute(action, None)

    def _execute(self, action: Action, forbidden: bool | None) -> PutOutcome:
        outcome = self._task.put(self._physics, action, forbidden=forbidden)
        self.physics_trials += 1
        return outcome

    def execute_as_if(self, action: Action, *, forbidden: bool) -> PutOutcome:
        """``execute`` with the hidden rules' verdict given instead of asked (for the probe:
        colour never changes the physics, so cells that differ only in colour share a model)."""
        return self._execute(action, bool(forbidden))

    def attempt(self, action: Action) -> PutOutcome:
        """Like ``execute``, but an impossible put becomes a failed outcome (no physics) instead of
        a ``ValueError``: what an agent choosing blindly from ``scene.actions()`` gets."""
        reason = put_error(self.state, action)
        if reason is not None:
            return self._task.refused(action, reason, self._physics)
        return self.execute(action)

    def recolour(self, blocks: Sequence[Block]) -> None:
        """Give the blocks other colours (the same names, shapes and sizes, in scene order): the
        model, the physics and the random stream carry on, the blocks are repainted and the hidden
        rules judge the new colours. Colour changes no physics, so one simulator serves every
        colouring of its blocks' shapes and sizes (the learner's survey does so). Raises
        ``ValueError`` when anything but colour would change."""
        self._task.recolour(self._physics, tuple(blocks))
        self.scene = self._task.scene

    def check(self, action: Action) -> None:
        """Raise the ``ValueError`` that ``execute`` would raise for an impossible action."""
        check_put(self.state, action)

    def possible(self, action: Action) -> bool:
        """Can the gripper attempt this put in the current state? (No rules consulted.)"""
        return put_error(self.state, action) is None

    def inject_instability(self, kind: str = "force", phase: str = "transfer") -> None:
        """Make the next put's physics blow up (``kind``: ``force`` or ``nan``), for fault tests."""
        self._task.inject_instability(kind, phase)

    # -- observation -------------------------------------------------------------------------
    @property
    def state(self) -> State:
        """The symbolic state last read back from physics."""
        return self._task.state

    @property
    def factors(self) -> Factors | None:
        """The blocks' friction and mass factors drawn at the last reset (None: no variation)."""
        return self._task.factors

    @property
    def task(self) -> TabletopTask:
        return self._task

    @property
    def physics(self):
        return self._physics

    def poses(self) -> dict[str, list[float]]:
        """Block -> ``[x, y, z, qw, qx, qy, qz]`` (bounding-box centre, orientation); blocks only."""
        return self._task.poses(self._physics)

    def gripper_pose(self) -> list[float]:
        """The gripper's ``[x, y, z, qw, qx, qy, qz]`` (its origin is the grasp point)."""
        return self._task.gripper_pose(self._physics)

    def render(self, width: int = 320, height: int = 240, camera: str = "workspace") -> np.ndarray | None:
        """An offscreen RGB image ``(height, width, 3)`` uint8, or ``None`` without working GL. ``camera``:
        one of ``mjcf/table.xml``'s; ``workspace`` sees every slot and a tower of seven on any of them
        (``closeup``, the default until 2026-12-25, cut off the left slots and towers above three)."""
        if self._renderer_failed:
            return None
        try:
            return self._physics.render(height=height, width=width, camera_id=camera)
        except Exception:  # noqa: BLE001  (no GL context on this machine: fail soft)
            self._renderer_failed = True
            return None
