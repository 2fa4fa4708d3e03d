"""``python -m tabletop.cli``: the typer app (``python -m tabletop`` also routes ``plan``)."""

from tabletop.cli.commands import main

main()
