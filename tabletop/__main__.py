"""The ``tabletop`` command (and ``python -m tabletop``).

``tabletop plan`` goes straight to :mod:`tabletop.cli.plan`, which needs only the
standard library and the knowledge base, so a plan costs interpreter start-up, clingo
and the solve, not the CLI framework. Every other command goes to the typer app in
:mod:`tabletop.cli.commands`. Both leave through :mod:`tabletop.cli.exits`: one ``error:``
line for bad input or a failed write, 128 + N for a signal (SIGTERM is handled as Ctrl-C).
"""

from __future__ import annotations

import os
import sys

from tabletop.cli.exits import flush_streams, handle_signals, write_failed


def main() -> None:
    handle_signals()
    argv = sys.argv[1:]
    if argv[:1] == ["plan"]:
        from tabletop.cli.plan import run

        try:
            code = run(argv[1:])
        except SystemExit as exc:  # bad input and --help leave through sys.exit
            code = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
        except OSError as exc:  # writing the answer failed: a full disk, the reader left (`| head`)
            code = write_failed(exc)
        _leave(code)
    from tabletop.cli.commands import main as typer_main

    typer_main()


def _leave(code: int) -> None:
    """Flush, then end the process without the interpreter's teardown (freeing clingo's
    programs, clearing some hundred modules; measured: docs/performance.md). Nothing in this
    command registers exit hooks or keeps files open beyond the two flushed here."""
    failed = flush_streams()
    os._exit(code if failed is None else failed)


if __name__ == "__main__":
    main()
