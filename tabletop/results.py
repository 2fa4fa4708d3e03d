"""Moved to ``tabletop.bench.results`` (results.jsonl and results.parquet); this path is kept for one release."""

from tabletop.shims import moved

moved(globals(), __name__, "tabletop.bench.results")
