"""Which code made a result: the package's version and, in a git checkout, its commit.

A sweep's ``bench.json`` records it, so a ``--resume`` with other code is told that one table will mix
the results of both (a change of the scoring or the learner changes the figures of the runs it makes).
"""

from __future__ import annotations

import subprocess
from importlib import metadata
from pathlib import Path

PACKAGE = "tabletop-asp-rl"
_ROOT = Path(__file__).resolve().parent.parent


def code_version() -> dict[str, str | None]:
    """``{"version": the installed package's, "commit": the checkout's HEAD (``+dirty`` when tracked
    files differ from it), or None outside a git checkout}``."""
    try:
        version: str | None = metadata.version(PACKAGE)
    except metadata.PackageNotFoundError:
        version = None
    return {"version": version, "commit": _commit()}


def _commit() -> str | None:
    def git(*args: str) -> str | None:
        try:
            done = subprocess.run(["git", "-C", str(_ROOT), *args], capture_output=True, text=True, timeout=10,
                                  check=False)
        except (OSError, subprocess.SubprocessError):  # no git, or it hung
            return None
        return done.stdout.strip() if done.returncode == 0 else None

    if git("rev-parse", "--show-toplevel") != str(_ROOT):  # an installed copy, or inside another repository
        return None
    head = git("rev-parse", "HEAD")
    if head is None:
        return None
    dirty = git("status", "--porcelain", "--untracked-files=no")
    return head + ("+dirty" if dirty else "")
