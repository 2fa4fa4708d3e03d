"""Which code made a result: the package's version, a digest of its source files and, in a git
checkout, its commit.

A sweep's ``bench.json`` records the code of every sweep that added runs to it, so a ``--resume`` with
other code is told that one table will mix the results of both (a change of the scoring or the
learner changes the figures of the runs it makes). Code is compared by the digest: two different
edits on one commit differ, and so do two installs of one version.
"""

from __future__ import annotations

import hashlib
import subprocess
from importlib import metadata
from pathlib import Path

PACKAGE = "tabletop-asp-rl"
_ROOT = Path(__file__).resolve().parent.parent
_SOURCES = ("kb", "feedback", "learner", "tabletop", "mjcf")  # what a run executes or reads
_SUFFIXES = {".py", ".lp", ".toml", ".xml"}


def code_version() -> dict[str, str | None]:
    """``{"version": the installed package's, "sources": sha256 of the source files (paths and
    contents), "commit": the checkout's HEAD, ``+dirty`` when tracked files differ from it (``+unknown``
    when git cannot tell), or None outside a git checkout}``."""
    try:
        version: str | None = metadata.version(PACKAGE)
    except metadata.PackageNotFoundError:
        version = None
    return {"version": version, "sources": sources_digest(), "commit": _commit()}


def same_code(a: object, b: dict[str, str | None]) -> bool:
    """Whether a recorded code (``a``, as ``bench.json`` holds it) is this one: by the sources' digest."""
    return isinstance(a, dict) and a.get("sources") == b["sources"]


def sources_digest(root: Path = _ROOT) -> str:
    """sha256 over the relative path and the bytes of every source file, in sorted order (a few ms)."""
    digest = hashlib.sha256()
    for top in _SOURCES:
        for path in sorted((root / top).rglob("*")):
            if path.suffix in _SUFFIXES and path.is_file() and "__pycache__" not in path.parts:
                digest.update(path.relative_to(root).as_posix().encode() + b"\0")
                digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


def _commit() -> str | None:
    def git(*args: str) -> str | None:
        try:
            done = subprocess.run(["git", "--no-optional-locks", "-C", str(_ROOT), *args], capture_output=True,
                                  text=True, timeout=5, check=False)
        except (OSError, subprocess.SubprocessError):  # no git, or it hung
            return None
        return done.stdout.strip() if done.returncode == 0 else None

    if git("rev-parse", "--show-toplevel") != str(_ROOT):  # an installed copy, or inside another repository
        return None
    head = git("rev-parse", "HEAD")
    if head is None:
        return None
    dirty = git("status", "--porcelain", "--untracked-files=no")
    return head + ("+unknown" if dirty is None else "+dirty" if dirty else "")
