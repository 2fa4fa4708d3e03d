"""Moved to ``tabletop.cli.exits`` (exit codes); this path is kept for one release."""

from tabletop.shims import moved

moved(globals(), __name__, "tabletop.cli.exits")
