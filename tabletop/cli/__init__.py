"""The ``tabletop`` command line (CONTRACT section 3).

* ``commands``: the typer application ``app`` (every command but ``plan``) and ``main``;
* ``plan``: ``tabletop plan``, typer-free, so that its start-up stays small;
* ``exits``: the exit codes and the one ``error:`` line both speak.

``from tabletop.cli import app, main`` (the module ``tabletop/cli.py`` of earlier releases) still works;
the names load on first use, so ``tabletop plan`` never imports typer.
"""

from __future__ import annotations

from typing import Any


def __getattr__(name: str) -> Any:
    if name in ("app", "main"):
        import importlib

        return getattr(importlib.import_module("tabletop.cli.commands"), name)
    raise AttributeError(f"module 'tabletop.cli' has no attribute {name!r}")
