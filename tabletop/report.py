"""Moved to ``tabletop.bench.report`` (summary.md and plots); this path is kept for one release."""

from tabletop.shims import moved

moved(globals(), __name__, "tabletop.bench.report")
