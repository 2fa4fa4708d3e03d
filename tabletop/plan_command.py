"""Moved to ``tabletop.cli.plan`` (the typer-free plan command); this path is kept for one release."""

from tabletop.shims import moved

moved(globals(), __name__, "tabletop.cli.plan")
