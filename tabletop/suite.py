"""Moved to ``tabletop.bench.suite`` (suite files); this path is kept for one release."""

import importlib
import warnings

# every name of the new module, the private ones too (``import *`` would keep only its __all__)
globals().update({k: v for k, v in vars(importlib.import_module("tabletop.bench.suite")).items() if not k.startswith("__")})
warnings.warn("tabletop.suite moved to tabletop.bench.suite", DeprecationWarning, stacklevel=2)
