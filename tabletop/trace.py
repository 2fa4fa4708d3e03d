"""Moved to ``tabletop.execute`` (the execute command); this path is kept for one release."""

import importlib
import warnings

# every name of the new module, the private ones too (``import *`` would keep only its __all__)
globals().update({k: v for k, v in vars(importlib.import_module("tabletop.execute")).items() if not k.startswith("__")})
warnings.warn("tabletop.trace moved to tabletop.execute", DeprecationWarning, stacklevel=2)

from tabletop.sim.task import check_action  # noqa: F401 - imported here before the move
