"""Moved to ``tabletop.bench.suite`` (suite files); this path is kept for one release."""

from tabletop.shims import moved

moved(globals(), __name__, "tabletop.bench.suite")
