"""Moved to ``tabletop.sim.physics_loop`` (``Executor`` is now ``PhysicsLoop``); kept for one release."""

import importlib
import warnings

_new = importlib.import_module("tabletop.sim.physics_loop")
globals().update({k: v for k, v in vars(_new).items() if not k.startswith("__")})
Executor = _new.PhysicsLoop
warnings.warn("tabletop.sim.executor moved to tabletop.sim.physics_loop (Executor is PhysicsLoop)", DeprecationWarning, stacklevel=2)
