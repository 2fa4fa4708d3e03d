"""Moved to ``learner.transitions`` (``Executor`` is now ``TransitionSource``); kept for one release."""

import warnings

from learner.transitions import *
from learner.transitions import TransitionSource as Executor  # noqa: F401

warnings.warn("learner.executor moved to learner.transitions (Executor is TransitionSource)", DeprecationWarning,
              stacklevel=2)
