"""The ``tabletop`` command line (CONTRACT section 3).

* ``commands``: the typer application ``app`` (every command but ``plan``) and ``main``;
* ``plan``: ``tabletop plan``, typer-free, so that its start-up stays small;
* ``exits``: the exit codes and the one ``error:`` line both speak.

``from tabletop.cli import app, main`` (the module ``tabletop/cli.py`` of earlier releases) still works;
the names load on first use, so ``tabletop plan`` never imports typer.
"""

from __future__ import annotations

from tabletop.shims import forward

# the names of the module ``tabletop/cli.py`` of earlier releases, from ``tabletop.cli.commands``
__getattr__ = forward(__name__, "tabletop.cli.commands", ("commands", "plan", "exits"))
