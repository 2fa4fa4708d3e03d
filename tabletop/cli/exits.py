"""How every ``tabletop`` command leaves on a problem: one ``error:`` line, or Ctrl-C's 130.

Shared by the typer app (``tabletop.cli.commands``) and the typer-free ``plan`` command
(``tabletop.cli.plan``), so both speak the same way. Standard library only.
"""

from __future__ import annotations

import os
import sys
from typing import NoReturn


def fail(message: str, code: int) -> NoReturn:
    """One ``error:`` line on stderr (newlines folded), then exit."""
    print("error: " + " ".join(message.split()), file=sys.stderr)
    sys.exit(code)


def interrupted() -> NoReturn:
    """Ctrl-C: say so and leave at once (exit 130). Finished results are already on disk (fsynced);
    skipping the interpreter's exit hooks avoids concurrent.futures' atexit hook writing to the
    wake-up pipe of a process pool that the interrupt already tore down (a stray traceback)."""
    print("aborted", file=sys.stderr)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(130)
