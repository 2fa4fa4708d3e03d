"""Where a command writes: an output folder, judged before anything runs or is written.

One check for every way of naming the folder: ``--out DIR`` of ``tabletop run``, ``demo``,
``execute``, ``probe`` and ``bench`` (``tabletop.cli.commands``) and ``tabletop.run(..., out=DIR)``
(``tabletop.api``), so both refuse the same folders in the same words, each naming itself
(``--out: ...``, ``tabletop.run.out: ...``). Making and locking the folder is ``kb.files.output_folder``'s.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from kb.errors import InputError

NAME_MAX = 255    # bytes of one file name, where the file system does not say (pathconf)
PATH_MAX = 4096   # bytes of a whole path, likewise
OUT_RESERVE = 160  # of PATH_MAX, kept for what a command writes under --out (bench: runs/<run id>/...)
_VIRTUAL_FS = ("proc", "sysfs", "cgroup", "cgroup2", "debugfs", "tracefs", "securityfs", "configfs",
               "pstore", "bpf", "efivarfs", "fusectl", "binfmt_misc", "autofs", "mqueue", "hugetlbfs")


def check_out(text: str, source: str = "--out", here: str = "--out .") -> Path:
    """An output folder: refused (``InputError`` naming ``source``; exit 2 on the command line) when it
    is empty, a name in it is longer than the file system takes, it exists and is not a folder, or
    nothing can be written in it or made where it would go (checked, not made: nothing is written
    before the rest of the input is judged). ``here`` is how the caller names the current folder, for
    the empty one's hint. Docs: limits.md."""
    if text == "":
        raise InputError(source, "''", f"is empty: name a folder ({here} for the current one)")
    path = Path(text)
    full = path.absolute()
    length, longest = len(os.fsencode(str(full))), _pathconf(Path(full.anchor), "PC_PATH_MAX", PATH_MAX)
    if length > longest - OUT_RESERVE:
        raise InputError(source, _short(str(path)), f"is {length} bytes long as an absolute path; at most "
                                                    f"{longest - OUT_RESERVE} (of the system's {longest}, "
                                                    f"{OUT_RESERVE} are kept for the files written in it)")
    where = Path(full.anchor)  # the deepest folder of the path that exists
    parts = full.parts[1:]
    for i, part in enumerate(parts):
        limit = _pathconf(where, "PC_NAME_MAX", NAME_MAX)
        _check_name(path, part, limit, source)
        step = where / part
        try:
            mode = os.stat(step).st_mode
        except FileNotFoundError:
            if os.path.islink(step):  # a dangling link: mkdir would find the name taken
                raise InputError(source, str(path), f"cannot be created: {step} is a symbolic link to "
                                                    f"{os.readlink(step)}, which does not exist") from None
            for name in parts[i + 1:]:  # made by the command: each must fit too
                _check_name(path, name, limit, source)
            break
        except OSError as exc:  # e.g. a folder on the way that this user may not enter
            raise InputError(source, str(path), f"cannot be reached: {step}: {exc.strerror or exc}") from None
        if not stat.S_ISDIR(mode):
            if step == full:
                raise InputError(source, str(path), "exists and is not a folder")
            raise InputError(source, str(path), f"cannot be created: {step} is not a folder")
        where = step
    problem = "is not writable" if where == full else "cannot be created"
    try:  # a real attempt, gone at once: os.access says yes to root, and /proc refuses even root
        os.rmdir(tempfile.mkdtemp(prefix=".tabletop-out-", dir=where))
    except OSError as exc:
        fs = _file_system(where)
        if fs in _VIRTUAL_FS:
            reason = (f"{where}: the kernel's virtual {fs} file system, which holds no files or folders "
                      f"of ours (choose a folder on a disk)")
        else:
            reason = f"{where}: {exc.strerror or exc}"
        raise InputError(source, str(path), f"{problem}: {reason}") from None
    return path


def _check_name(path: Path, name: str, limit: int, source: str) -> None:
    size = len(os.fsencode(name))
    if size > limit:
        raise InputError(source, _short(str(path)), f"a name in it is {size} bytes long ({_short(name, 24)}); "
                                                    f"names on this file system are at most {limit} bytes")


def _short(text: str, keep: int = 60) -> str:
    """``text`` for an error line: long ones shortened in the middle."""
    return text if len(text) <= keep else f"{text[:keep // 2]}...{text[-keep // 4:]} ({len(text)} characters)"


def _pathconf(where: Path, name: str, default: int) -> int:
    try:
        value = os.pathconf(where, name)
    except (OSError, ValueError):
        return default
    return value if value > 0 else default


def _file_system(where: Path) -> str | None:
    """The type of the file system that holds ``where`` (Linux: /proc/self/mounts), or None."""
    try:
        real = os.path.realpath(where)
        with open("/proc/self/mounts", encoding="utf-8", errors="replace") as mounts:
            entries = [line.split() for line in mounts]
    except OSError:
        return None
    best, kind = "", None
    for fields in entries:
        if len(fields) < 3:
            continue
        point = fields[1].replace("\\040", " ")
        inside = real == point or real.startswith(point.rstrip("/") + "/")
        if inside and len(point) >= len(best):
            best, kind = point, fields[2]
    return kind
