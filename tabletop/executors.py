"""Moved to ``tabletop.bench.executors`` (the sweep pool); this path is kept for one release."""

import warnings

from tabletop.bench.executors import *

warnings.warn("tabletop.executors moved to tabletop.bench.executors", DeprecationWarning, stacklevel=2)
