"""Moved to ``tabletop.sim.physics_loop`` (``Executor`` is now ``PhysicsLoop``); kept for one release."""

import warnings

from tabletop.sim.physics_loop import *
from tabletop.sim.physics_loop import PhysicsLoop as Executor  # noqa: F401

warnings.warn("tabletop.sim.executor moved to tabletop.sim.physics_loop (Executor is PhysicsLoop)",
              DeprecationWarning, stacklevel=2)
