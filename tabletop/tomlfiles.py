"""TOML files the user names: read them with one clear error, or find the bundled one by name.

Shared by scenario files (``tabletop/scenarios/``) and suite files (``tabletop/suites/``).
"""

from __future__ import annotations

import os
import stat
import sys
import tomllib
from typing import TYPE_CHECKING, Any

from kb.errors import InputError

if TYPE_CHECKING:
    from pathlib import Path

# Package data beside this module, as a plain path (as kb/program.py finds its encodings). os.path,
# not pathlib, on the way of `tabletop plan` (locate, read_toml): pathlib is slow to import (docs/performance.md).
_PACKAGE_DIR = os.path.dirname(__file__)


# Bounds on every TOML file the project reads (scenarios, suites, a suite's scenarios): docs/limits.md,
# "Input files and numbers". The largest bundled file is a few KB; a suite listing every scenario of a
# large study, or a scenario with 16 blocks and a hundred rules, stays well under 1 MiB.
MAX_TOML_BYTES = 1 << 20
# Tables and arrays inside each other: a scenario needs 3 levels ([[block]] -> table -> value), a suite's
# [grid.trainer_params] lists 3; 32 is far beyond any real file and far below Python's recursion limit.
MAX_TOML_DEPTH = 32

_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a named pipe"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def not_regular(mode: int) -> str | None:
    """What a file of this ``st_mode`` is when it is not a regular file (``"a folder"``), else None."""
    if stat.S_ISREG(mode):
        return None
    return next((kind for test, kind in _KINDS if test(mode)), "not a regular file")


def regular_file_error(path: str | os.PathLike[str]) -> str | None:
    """Why ``path`` cannot be read as an input file (missing, a folder, a device...), or None."""
    try:
        kind = not_regular(os.stat(path).st_mode)
    except FileNotFoundError:
        return "no such file"
    except OSError as exc:
        return f"cannot read: {exc.strerror or exc}"
    return f"is {kind}, not a regular file" if kind else None


def read_toml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The parsed file; ``InputError`` naming the file when it is missing, not a regular file, larger
    than ``MAX_TOML_BYTES``, not UTF-8, not TOML, or nested deeper than ``MAX_TOML_DEPTH``."""
    source = os.fspath(path)
    data = _read_bytes(source)
    body = data[3:] if data.startswith(b"\xef\xbb\xbf") else data  # a byte-order mark, as some editors write
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = body[:exc.start].count(b"\n") + 1
        column = exc.start - (body.rfind(b"\n", 0, exc.start) + 1) + 1
        raise InputError(source, f"line {line}", f"not UTF-8 text (byte 0x{body[exc.start]:02x} at column {column})"
                         ) from None
    try:
        parsed = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(source, "toml", str(exc)) from None
    except RecursionError:
        raise InputError(source, "toml", f"nested too deeply (at most {MAX_TOML_DEPTH} levels of tables "
                                         "and arrays)") from None
    except ValueError:  # tomllib's own faults are TOMLDecodeError: this is Python's int-from-text limit
        raise InputError(source, "toml", f"an integer of more than {sys.get_int_max_str_digits()} digits"
                         ) from None
    deep = _too_deep(parsed)
    if deep is not None:
        raise InputError(source, deep, f"nested deeper than {MAX_TOML_DEPTH} levels of tables and arrays")
    return parsed


def _read_bytes(source: str) -> bytes:
    """At most ``MAX_TOML_BYTES`` of a regular file; a FIFO, device or folder is refused unread."""
    try:  # O_NONBLOCK: opening a named pipe must not wait for a writer; fstat judges what was opened
        fd = os.open(source, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | os.O_CLOEXEC)
    except FileNotFoundError:
        raise InputError(source, "", "no such file") from None
    except OSError as exc:
        raise InputError(source, "", f"cannot read: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        kind = not_regular(info.st_mode)
        if kind is not None:
            raise InputError(source, "", f"is {kind}, not a regular file")
        if info.st_size > MAX_TOML_BYTES:
            raise InputError(source, "", f"{info.st_size} bytes, more than the limit of {_LIMIT_TEXT}")
        chunks: list[bytes] = []
        size = 0
        while size <= MAX_TOML_BYTES:  # the file may grow after fstat: never read more than the limit + 1
            chunk = os.read(fd, MAX_TOML_BYTES + 1 - size)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise InputError(source, "", f"cannot read: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    if size > MAX_TOML_BYTES:
        raise InputError(source, "", f"more than the limit of {_LIMIT_TEXT}")
    return b"".join(chunks)


_LIMIT_TEXT = f"{MAX_TOML_BYTES >> 20} MiB"


def _too_deep(data: dict[str, Any]) -> str | None:
    """The top-level key under which tables and arrays nest deeper than ``MAX_TOML_DEPTH``, or None
    (iterative: the data may be deeper than Python's recursion limit)."""
    stack: list[tuple[Any, int, str]] = [(value, 1, key) for key, value in data.items()
                                         if isinstance(value, (dict, list))]
    while stack:
        value, depth, top = stack.pop()
        if depth > MAX_TOML_DEPTH:
            return top
        children = value.values() if isinstance(value, dict) else value
        stack.extend((child, depth + 1, top) for child in children if isinstance(child, (dict, list)))
    return None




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
    shown = name_or_path or "''"  # an empty argument is named too, as check_out names an empty --out
    parts = (option, shown) if option else (shown, "")
    problem = "is empty: name a file or a" if not name_or_path else "no such file or"
    raise InputError(*parts, f"{problem} bundled {what} (bundled: {', '.join(sorted(shipped))})")


def resolve(name_or_path: str, folder: str, *, what: str, option: str | None = None) -> Path:
    """:func:`locate` as a ``Path``."""
    from pathlib import Path

    return Path(locate(name_or_path, folder, what=what, option=option))
