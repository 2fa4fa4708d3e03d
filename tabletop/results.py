"""Moved to ``tabletop.bench.results`` (results.jsonl and results.parquet); this path is kept for one release."""

import warnings

from tabletop.bench.results import *

warnings.warn("tabletop.results moved to tabletop.bench.results", DeprecationWarning, stacklevel=2)
