"""``make bench``'s first step: a folder that holds a finished (or stopped) sweep is kept as ``DIR.prev``.

``tabletop bench`` refuses a folder whose ``results.jsonl`` holds runs unless ``--resume`` is given, so
a second ``make bench`` would stop there. ``python -m tabletop.bench.aside DIR`` renames ``DIR`` to
``DIR.prev`` (an older ``DIR.prev`` removed) while holding the sweep's lock (``runner.folder_lock``): a
sweep still writing into ``DIR`` is refused (exit 2), never moved from under its workers.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

from kb.errors import InputError
from tabletop.bench.runner import LOCK_FILE, folder_lock


def move_aside(out: str | Path) -> Path | None:
    """``out`` renamed to ``out.prev`` when it holds ``results.jsonl``; the new name, or None (nothing to keep)."""
    out = Path(os.path.normpath(out))  # "runs/quick/" is runs/quick: mv into itself failed
    if not (out / "results.jsonl").exists():
        return None
    prev = out.with_name(out.name + ".prev")
    with folder_lock(out):  # InputError("--out", ...) while another sweep holds it
        if prev.exists() or prev.is_symlink():
            shutil.rmtree(prev) if prev.is_dir() and not prev.is_symlink() else prev.unlink()
        (out / LOCK_FILE).unlink(missing_ok=True)  # the lock stays held on the open file; no stale file moves
        out.rename(prev)
    return prev


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: python -m tabletop.bench.aside DIR", file=sys.stderr)
        return 2
    try:
        prev = move_aside(argv[0])
    except InputError as exc:
        print(f"error: {exc.line()}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: {exc.filename or argv[0]}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    if prev is not None:
        print(f"make bench: moved the previous {os.path.normpath(argv[0])} to {prev}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
