"""Moved to ``tabletop.cli.plan`` (the typer-free plan command); this path is kept for one release."""

import warnings

from tabletop.cli.plan import *

warnings.warn("tabletop.plan_command moved to tabletop.cli.plan", DeprecationWarning, stacklevel=2)
