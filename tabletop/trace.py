"""Moved to ``tabletop.execute`` (the execute command); this path is kept for one release."""

from tabletop.shims import moved

moved(globals(), __name__, "tabletop.execute")

from tabletop.sim.task import check_action  # noqa: F401 - imported here before the move
