"""The ``tabletop`` command (and ``python -m tabletop``).

``tabletop plan`` goes straight to :mod:`tabletop.cli.plan`, which needs only the
standard library and the knowledge base, so a plan costs interpreter start-up, clingo
and the solve, not the CLI framework. Every other command goes to the typer app in
:mod:`tabletop.cli.commands`.
"""

from __future__ import annotations

import contextlib
import os
import sys


def main() -> None:
    argv = sys.argv[1:]
    if argv[:1] == ["plan"]:
        from tabletop.cli.plan import run

        try:
            code = run(argv[1:])
        except SystemExit as exc:  # bad input and --help leave through sys.exit
            code = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
        except BrokenPipeError:
            code = _READER_LEFT
        except OSError as exc:  # writing the answer failed, e.g. a full disk
            code = _say_error(exc)
        _leave(code)
    from tabletop.cli.commands import main as typer_main

    typer_main()


_READER_LEFT = 1


def _leave(code: int) -> None:
    """Flush, then end the process without the interpreter's teardown (freeing clingo's
    programs, clearing some hundred modules; measured: docs/performance.md). Nothing in this
    command registers exit hooks or keeps files open beyond the two flushed here."""
    try:
        for stream in (sys.stdout, sys.stderr):
            if stream is not None:  # closed at start (`>&-`)
                stream.flush()
    except BrokenPipeError:  # the reader left (`| head`): nothing more to say to it
        code = _READER_LEFT
    except OSError as exc:
        code = _say_error(exc)
    os._exit(code)


def _say_error(exc: OSError) -> int:
    with contextlib.suppress(OSError):  # straight to the descriptor: sys.stderr may be the broken one
        os.write(2, f"error: {exc}\n".encode())
    return 1


if __name__ == "__main__":
    main()
