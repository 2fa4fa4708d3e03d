"""TOML files the user names: read them with one clear error, or find the bundled one by name.

Shared by scenario files (``tabletop/scenarios/``) and suite files (``tabletop/suites/``).
"""

from __future__ import annotations

import os
import tomllib
from typing import TYPE_CHECKING, Any

from kb.errors import InputError

if TYPE_CHECKING:
    from pathlib import Path

# Package data beside this module, as a plain path (as kb/program.py finds its encodings). os.path,
# not pathlib, on the way of `tabletop plan` (locate, read_toml): pathlib is slow to import (docs/performance.md).
_PACKAGE_DIR = os.path.dirname(__file__)


def read_toml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The parsed file; ``InputError`` naming the file when it is missing, unreadable or not TOML."""
    source = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as file:
            text = file.read()
    except FileNotFoundError:
        raise InputError(source, "", "no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(source, "", f"cannot read: {exc}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(source, "toml", str(exc)) from None


def _bundled_files(folder: str) -> dict[str, str]:
    root = os.path.join(_PACKAGE_DIR, folder)
    names = sorted(n for n in os.listdir(root) if n.endswith(".toml"))
    return {n.removesuffix(".toml"): os.path.join(root, n) for n in names}


def bundled(folder: str) -> dict[str, Path]:
    """Name -> path of every ``.toml`` shipped in ``tabletop/<folder>``."""
    from pathlib import Path

    return {name: Path(file) for name, file in _bundled_files(folder).items()}


def locate(name_or_path: str, folder: str, *, what: str, option: str | None = None) -> str:
    """A path as given, or the bundled file of that name (``what`` names the kind in errors)."""
    if os.path.isfile(name_or_path) or os.path.splitext(name_or_path)[1] == ".toml" or "/" in name_or_path:
        return name_or_path  # as given (normpath would resolve link/.. wrongly)
    shipped = _bundled_files(folder)
    if name_or_path in shipped:
        return shipped[name_or_path]
    parts = (option, name_or_path) if option else (name_or_path, "")
    raise InputError(*parts, f"no such file or bundled {what} (bundled: {', '.join(sorted(shipped))})")


def resolve(name_or_path: str, folder: str, *, what: str, option: str | None = None) -> Path:
    """:func:`locate` as a ``Path``."""
    from pathlib import Path

    return Path(locate(name_or_path, folder, what=what, option=option))
