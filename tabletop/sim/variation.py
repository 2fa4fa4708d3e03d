"""Per-trial variation of the blocks' physics: sliding friction and mass, drawn at every reset.

``[physics] friction_variation = v`` multiplies each block's sliding friction coefficient by a
factor drawn uniformly from ``[1 - v, 1 + v]``, anew at every reset (the simulator's first
layout included); ``mass_variation`` does the same for each block's mass and rotational
inertia (its density varies, its shape does not). The factors come from the simulator's own
seeded generator, in scene order, friction first: the same seed gives the same factors.

How the varied friction acts: MuJoCo takes, for a contact between two geoms of equal
priority, the larger of their friction coefficients. With ``friction_variation > 0`` the
blocks' geoms get a priority above the table's, so a block standing on the table slides with
its own friction (not at least the table's 0.9); between two blocks the larger of the two
holds. The torsional and rolling coefficients stay as they are.

At 0 (the default) nothing is drawn and the model is not touched: the generator's stream, and
so every jitter and release spin, is exactly that of a simulator without this module.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tabletop.sim.backend import mujoco
from tabletop.sim.perception import ModelIndex

# The priority the blocks' geoms get under friction variation (the arena's geoms have 0).
BLOCK_PRIORITY = 1


@dataclass(frozen=True)
class Variation:
    """Relative spreads (0 <= v < 1) of the blocks' sliding friction and mass."""

    friction: float = 0.0
    mass: float = 0.0

    def __post_init__(self) -> None:
        for name, value in (("friction", self.friction), ("mass", self.mass)):
            if not 0.0 <= value < 1.0:
                raise ValueError(f"{name} variation must lie in [0, 1), got {value}")

    @property
    def active(self) -> bool:
        return self.friction > 0 or self.mass > 0


@dataclass(frozen=True)
class Factors:
    """The factors drawn at one reset, per block in scene order (1.0 where nothing varies)."""

    friction: tuple[float, ...]
    mass: tuple[float, ...]


class BlockVariation:
    """Draws and applies the factors to one compiled model (its base values kept on first use)."""

    def __init__(self, variation: Variation) -> None:
        self.variation = variation
        self._base: tuple[int, np.ndarray, np.ndarray, np.ndarray] | None = None
        self.factors: Factors | None = None

    def apply(self, model, data, index: ModelIndex, rng: np.random.Generator) -> Factors | None:
        """Draw this reset's factors and write them into ``model`` (MuJoCo's ``MjModel``); ``data``
        is scratch for ``mj_setConst`` (the caller resets it after). None when nothing varies."""
        v = self.variation
        if not v.active:
            return None
        n = len(index.names)
        if self._base is None or self._base[0] != id(model):
            self._base = (id(model), model.geom_friction[index.geom, 0].copy(),
                          model.body_mass[index.body].copy(), model.body_inertia[index.body].copy())
        _, friction, mass, inertia = self._base
        f = 1.0 + v.friction * rng.uniform(-1.0, 1.0, n) if v.friction > 0 else np.ones(n)
        m = 1.0 + v.mass * rng.uniform(-1.0, 1.0, n) if v.mass > 0 else np.ones(n)
        if v.friction > 0:
            model.geom_friction[index.geom, 0] = friction * f
            model.geom_priority[index.geom] = BLOCK_PRIORITY
        if v.mass > 0:
            model.body_mass[index.body] = mass * m
            model.body_inertia[index.body] = inertia * m[:, None]
            mujoco.mj_setConst(model, data)  # derived constants (subtree masses, inverse weights)
        self.factors = Factors(tuple(float(x) for x in f), tuple(float(x) for x in m))
        return self.factors
