"""Moved to ``tabletop.bench.suite`` (suite files); this path is kept for one release."""

import warnings

from tabletop.bench.suite import *

warnings.warn("tabletop.suite moved to tabletop.bench.suite", DeprecationWarning, stacklevel=2)
