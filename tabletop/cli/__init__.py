"""The ``tabletop`` command line (CONTRACT section 3).

* ``commands``: the typer application ``app`` (every command but ``plan``) and ``main``;
* ``plan``: ``tabletop plan``, typer-free, so that its start-up stays small;
* ``exits``: the exit codes and the one ``error:`` line both speak.

``from tabletop.cli import app, main`` (the module ``tabletop/cli.py`` of earlier releases) still works;
the names load on first use, so ``tabletop plan`` never imports typer.
"""

from __future__ import annotations

from typing import Any

_SUBMODULES = ("commands", "plan", "exits")


def __getattr__(name: str) -> Any:
    """The names of the typer app's module (``app``, ``main``, the commands), as the module
    ``tabletop/cli.py`` of earlier releases had them."""
    import importlib

    if name in _SUBMODULES:  # `from package import submodule` asks here first
        return importlib.import_module(f"{__name__}.{name}")
    commands = importlib.import_module("tabletop.cli.commands")
    if not name.startswith("__") and hasattr(commands, name):
        return getattr(commands, name)
    raise AttributeError(f"module 'tabletop.cli' has no attribute {name!r}")
