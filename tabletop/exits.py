"""Moved to ``tabletop.cli.exits`` (exit codes); this path is kept for one release."""

import warnings

from tabletop.cli.exits import *

warnings.warn("tabletop.exits moved to tabletop.cli.exits", DeprecationWarning, stacklevel=2)
