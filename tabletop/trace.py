"""Moved to ``tabletop.execute`` (the execute command); this path is kept for one release."""

import warnings

from tabletop.execute import *

warnings.warn("tabletop.trace moved to tabletop.execute", DeprecationWarning, stacklevel=2)
