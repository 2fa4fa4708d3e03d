"""Moved: one run's composition root is ``tabletop.closed_loop``; ``tabletop.run(...)`` is the function
of ``tabletop.api``. This module is kept for one release: its names are ``tabletop.closed_loop``'s, and
the module itself is callable, so ``tabletop.run(scenario, **options)`` works whether or not
``tabletop.run`` was imported as a module first (Python sets a submodule as its package's attribute).
"""

import sys
import types
import warnings

from tabletop.closed_loop import *
from tabletop.closed_loop import RunOptions, RunResult, check_run, recording_id, run_scene, run_to_dir  # noqa: F401


class _CallableModule(types.ModuleType):
    def __call__(self, *args, **kwargs):
        from tabletop.api import run

        return run(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
warnings.warn("tabletop.run moved to tabletop.closed_loop (tabletop.run(...) is tabletop.api.run)",
              DeprecationWarning, stacklevel=2)
