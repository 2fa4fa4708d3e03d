"""Moved to ``tabletop.cli.plan`` (the typer-free plan command); this path is kept for one release."""

import importlib
import warnings

# every name of the new module, the private ones too (``import *`` would keep only its __all__)
globals().update({k: v for k, v in vars(importlib.import_module("tabletop.cli.plan")).items() if not k.startswith("__")})
warnings.warn("tabletop.plan_command moved to tabletop.cli.plan", DeprecationWarning, stacklevel=2)
