"""TOML files the user names: read them with one clear error, or find the bundled one by name.

Shared by scenario files (``tabletop/scenarios/``) and suite files (``tabletop/suites/``).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from kb.errors import InputError

# Package data beside this module, as a plain path (as kb/program.py finds its encodings).
_PACKAGE_DIR = Path(__file__).parent


def read_toml(path: Path) -> dict[str, Any]:
    """The parsed file; ``InputError`` naming the file when it is missing, unreadable or not TOML."""
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(source, "", "no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(source, "", f"cannot read: {exc}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(source, "toml", str(exc)) from None


def bundled(folder: str) -> dict[str, Path]:
    """Name -> path of every ``.toml`` shipped in ``tabletop/<folder>``."""
    root = _PACKAGE_DIR / folder
    return {p.stem: p for p in sorted(root.glob("*.toml"))}


def resolve(name_or_path: str, folder: str, *, what: str, option: str | None = None) -> Path:
    """A path as given, or the bundled file of that name (``what`` names the kind in errors)."""
    path = Path(name_or_path)
    if path.is_file() or path.suffix == ".toml" or "/" in name_or_path:
        return path
    shipped = bundled(folder)
    if name_or_path in shipped:
        return shipped[name_or_path]
    parts = (option, name_or_path) if option else (name_or_path, "")
    raise InputError(*parts, f"no such file or bundled {what} (bundled: {', '.join(sorted(shipped))})")
