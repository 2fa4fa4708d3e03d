"""The ``tabletop`` command (and ``python -m tabletop``).

``tabletop plan`` goes straight to :mod:`tabletop.plan_command`, which needs only the
standard library and the knowledge base, so a plan costs interpreter start-up, clingo
and the solve, not the CLI framework. Every other command goes to the typer app in
:mod:`tabletop.cli`.
"""

from __future__ import annotations

import sys


def main() -> None:
    argv = sys.argv[1:]
    if argv[:1] == ["plan"]:
        from tabletop.plan_command import run

        sys.exit(run(argv[1:]))
    from tabletop.cli import main as typer_main

    typer_main()


if __name__ == "__main__":
    main()
