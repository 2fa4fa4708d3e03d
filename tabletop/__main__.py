"""The ``tabletop`` command (and ``python -m tabletop``).

``tabletop plan`` goes straight to :mod:`tabletop.plan_command`, which needs only the
standard library and the knowledge base, so a plan costs interpreter start-up, clingo
and the solve, not the CLI framework. Every other command goes to the typer app in
:mod:`tabletop.cli`.
"""

from __future__ import annotations

import os
import sys


def main() -> None:
    argv = sys.argv[1:]
    if argv[:1] == ["plan"]:
        from tabletop.plan_command import run

        try:
            code = run(argv[1:])  # errors leave inside, through sys.exit
            sys.stdout.flush()
            sys.stderr.flush()
        except BrokenPipeError:  # the reader left (`| head`): nothing more to say to it
            os._exit(1)
        # The answer is printed: leave without the interpreter's teardown (freeing clingo's
        # programs, clearing some hundred modules), about 8 ms of a 70 ms plan. Nothing in
        # this command registers exit hooks or keeps files open beyond the two flushed here.
        os._exit(code)
    from tabletop.cli import main as typer_main

    typer_main()


if __name__ == "__main__":
    main()
