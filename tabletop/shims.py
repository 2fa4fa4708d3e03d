"""The one-release shims of the restructuring: the old module paths and the old package names.

Standard library only, so that ``tabletop.cli`` (on the way of ``tabletop plan``) stays cheap.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable, Iterable
from typing import Any


def moved(namespace: dict[str, Any], old: str, new: str) -> None:
    """Fill an old module's ``namespace`` with every name of ``new`` (private ones too: ``import *`` would
    keep only its ``__all__``) and warn that it moved."""
    namespace.update({k: v for k, v in vars(importlib.import_module(new)).items() if not k.startswith("__")})
    warnings.warn(f"{old} moved to {new}", DeprecationWarning, stacklevel=3)


def forward(package: str, target: str, submodules: Iterable[str]) -> Callable[[str], Any]:
    """A package's ``__getattr__`` that answers with the names of its module ``target`` (as the module
    the package replaced had them), loaded on first use; its own ``submodules`` are imported as such
    (``from package import submodule`` asks ``__getattr__`` first)."""
    own = frozenset(submodules)

    def __getattr__(name: str) -> Any:
        if name in own:
            return importlib.import_module(f"{package}.{name}")
        module = importlib.import_module(target)
        if not name.startswith("__") and hasattr(module, name):
            return getattr(module, name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__
