"""Moved to ``tabletop.bench.results`` (results.jsonl and results.parquet); this path is kept for one release."""

import importlib
import warnings

# every name of the new module, the private ones too (``import *`` would keep only its __all__)
globals().update({k: v for k, v in vars(importlib.import_module("tabletop.bench.results")).items() if not k.startswith("__")})
warnings.warn("tabletop.results moved to tabletop.bench.results", DeprecationWarning, stacklevel=2)
