"""Moved to ``tabletop.bench.report`` (summary.md and plots); this path is kept for one release."""

import warnings

from tabletop.bench.report import *

warnings.warn("tabletop.report moved to tabletop.bench.report", DeprecationWarning, stacklevel=2)
