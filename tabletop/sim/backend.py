"""MuJoCo and dm-control, imported with an OpenGL backend that works or none at all.

dm_control initialises the backend named by ``MUJOCO_GL`` at import time and
raises when it cannot (e.g. EGL without a usable device). Physics needs no GL,
so on such a failure this module drops the half-imported dm_control modules,
sets ``MUJOCO_GL=disable`` and imports again: the simulator runs, only
rendering is unavailable (``GL_BACKEND`` says which backend is live, ``None``
when there is none). Every module of ``tabletop.sim`` imports MuJoCo from here.
"""

from __future__ import annotations

import os
import sys

try:
    from dm_control import composer, mjcf
except Exception:  # noqa: BLE001  (an unusable GL backend raises ImportError, RuntimeError, OSError...)
    for _name in [n for n in sys.modules if n == "dm_control" or n.startswith("dm_control.")]:
        del sys.modules[_name]
    os.environ["MUJOCO_GL"] = "disable"
    from dm_control import composer, mjcf

import mujoco
from dm_control import _render
from dm_control.composer.observation import observable

GL_BACKEND: str | None = _render.BACKEND if _render.BACKEND not in (None, "off") else None

__all__ = ["GL_BACKEND", "composer", "mjcf", "mujoco", "observable"]
