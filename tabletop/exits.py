"""Moved to ``tabletop.cli.exits`` (exit codes); this path is kept for one release."""

import importlib
import warnings

# every name of the new module, the private ones too (``import *`` would keep only its __all__)
globals().update({k: v for k, v in vars(importlib.import_module("tabletop.cli.exits")).items() if not k.startswith("__")})
warnings.warn("tabletop.exits moved to tabletop.cli.exits", DeprecationWarning, stacklevel=2)
