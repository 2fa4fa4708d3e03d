"""The Rerun telemetry modes a command's ``--rerun`` takes (``RERUN_MODES``).

A module of its own, importing nothing: the run's settings check the option against it, the
recording starts what it names and the telemetry refuses any other, and none of them has to import
another for it (the telemetry brings rerun, which the other two load only when a mode needs it).
"""

from __future__ import annotations

RERUN_MODES: tuple[str, ...] = ("off", "save", "spawn", "connect")
