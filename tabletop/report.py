"""Moved to ``tabletop.bench.report`` (summary.md and plots); this path is kept for one release."""

import importlib
import warnings

# every name of the new module, the private ones too (``import *`` would keep only its __all__)
globals().update({k: v for k, v in vars(importlib.import_module("tabletop.bench.report")).items() if not k.startswith("__")})
warnings.warn("tabletop.report moved to tabletop.bench.report", DeprecationWarning, stacklevel=2)
