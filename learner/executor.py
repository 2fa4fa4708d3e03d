"""Moved to ``learner.transitions`` (``Executor`` is now ``TransitionSource``); kept for one release."""

import importlib
import warnings

_new = importlib.import_module("learner.transitions")
globals().update({k: v for k, v in vars(_new).items() if not k.startswith("__")})
Executor = _new.TransitionSource
warnings.warn("learner.executor moved to learner.transitions (Executor is TransitionSource)", DeprecationWarning, stacklevel=2)
