"""Atomic file writes: a reader sees the old file or the whole new one, never half of it.

Used for rule files here and for every output file of the benchmark (summaries,
traces, tables, plots), so a crash or Ctrl-C never leaves a torn file behind.

A write that fails (a full disk, a read-only folder) removes its temporary file and raises
the ``OSError`` with ``filename`` set to the file being written, not to its temporary name,
so the one ``error:`` line names what could not be written. The temporary files are named
``.<stem>.<random>.partial<suffix>`` beside their target; one left by a process that was
killed outright (``kill -9``) is removed by the next command that writes into that folder
(:func:`output_folder`).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

TEMP_MARK = ".partial"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _named(exc: OSError, path: Path, *temps: str, always: bool = False) -> OSError:
    """``exc`` naming ``path``, the file being written, rather than a temporary name (or none)."""
    if always or exc.filename is None or exc.filename in temps:
        if exc.strerror is None:  # OSError("a message"): no errno to keep, only the text
            import errno

            return OSError(errno.EIO, str(exc) or type(exc).__name__, str(path))
        exc.filename = str(path)
        exc.filename2 = None
    return exc


def temp_pattern(path: str | Path) -> str:
    """The glob pattern of :func:`atomic_path`'s temporary names for ``path`` (in its folder)."""
    path = Path(path)
    return f".{path.stem}.*{TEMP_MARK}{path.suffix}"


@contextmanager
def atomic_path(path: str | Path, *, claim_unnamed: bool = True,
                first: Callable[[], object] | None = None) -> Iterator[Path]:
    """A temporary path beside ``path``; renamed onto it when the block ends without error (after
    ``first``, as :func:`atomic_paths` does).

    An ``OSError`` that names the temporary file is made to name ``path``; one that names no file
    (a ``write`` on a full disk) too, unless ``claim_unnamed`` is false (the block writes others)."""
    with atomic_paths(path, claim_unnamed=claim_unnamed, first=first) as (tmp,):
        yield tmp


@contextmanager
def atomic_paths(*paths: str | Path, claim_unnamed: bool = False, first: Callable[[], object] | None = None,
                 then: Callable[[], object] | None = None) -> Iterator[list[Path]]:
    """Temporary paths for several files that belong together: renamed onto ``paths`` in the order
    given when the block ends without error; on an error none of them is written (the files there
    before stay as they were). ``first``, another writer's commit (a recording's rename), runs just
    before the renames, ``then`` just after (a command noting that its outputs are in place). The
    renames, with ``first`` and ``then``, are one step that an interrupt cannot split
    (:func:`signals_deferred`): after a Ctrl-C every file is new, or every file is as it was.

    An ``OSError`` that names a temporary file is made to name its target; one that names no file
    (a ``write`` on a full disk) names the only target when ``claim_unnamed`` is true."""
    import tempfile  # here, not at the top: read-only commands such as `tabletop plan` start faster

    targets = [Path(p) for p in paths]
    tmps: list[Path] = []
    try:
        for path in targets:
            folder = path.parent if str(path.parent) else Path(".")
            try:
                fd, name = tempfile.mkstemp(dir=folder, prefix=f".{path.stem}.", suffix=f"{TEMP_MARK}{path.suffix}")
            except OSError as exc:
                raise _named(exc, path, always=True) from None
            os.close(fd)
            tmps.append(Path(name))
            os.chmod(tmps[-1], 0o666 & ~_umask())  # mkstemp makes 0600; outputs are ordinary files
        yield list(tmps)
        with signals_deferred():
            if first is not None:
                first()
            for tmp, path in zip(tmps, targets, strict=True):
                os.replace(tmp, path)
            if then is not None:
                then()
    except BaseException as exc:
        for tmp in tmps:
            tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError):
            own = [(tmp, path) for tmp, path in zip(tmps, targets, strict=False) if exc.filename == str(tmp)]
            if own:
                _named(exc, own[0][1], str(own[0][0]))
            elif exc.filename is None and claim_unnamed and len(targets) == 1:
                _named(exc, targets[0])
        raise


_DEFERRED_SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP", "SIGALRM")  # SIGALRM: a bench run's time limit


@contextmanager
def signals_deferred() -> Iterator[None]:
    """Ctrl-C, SIGTERM, SIGHUP and SIGALRM wait until the block ends, then arrive as they would have
    (the first of them, raised again): for a few renames that must all happen or none. In the main
    thread only, where Python runs signal handlers; a signal that is ignored stays ignored.

    A signal that lands while the handlers are put back may end that loop early; a holding handler
    left behind then hands every later signal on to the handler it stood in for."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    arrived: list[int] = []
    previous: dict[int, Any] = {}
    holding = [True]

    def later(signum: int, _frame: object) -> None:
        if holding[0]:
            arrived.append(signum)
            return
        signal.signal(signum, previous[signum])  # left behind: hand this signal on from now
        signal.raise_signal(signum)

    try:
        for name in _DEFERRED_SIGNALS:
            signum = getattr(signal, name, None)
            if signum is None or signal.getsignal(signum) in (signal.SIG_IGN, None):
                continue  # no such signal here, ignored, or not Python's to handle
            previous[signum] = signal.signal(signum, later)
        yield
    finally:
        holding[0] = False
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if arrived:
            signal.raise_signal(arrived[0])


def write_synced(path: str | Path, data: str | bytes) -> None:
    """Write ``data`` (text as UTF-8) to ``path`` and fsync it: a full disk shows here, not later, as an
    ``OSError`` that names ``path``."""
    try:
        with open(path, "wb") as handle:
            handle.write(data.encode("utf-8") if isinstance(data, str) else data)
            handle.flush()
            os.fsync(handle.fileno())
    except OSError as exc:
        raise _named(exc, Path(path)) from None


def atomic_write_text(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        write_synced(tmp, text)


def atomic_write_json(path: str | Path, payload: Any) -> None:
    atomic_write_text(path, json.dumps(payload, indent=2) + "\n")


def write_error(exc: Exception, path: str | Path) -> OSError:
    """A library's error on writing ``path`` as the ``OSError`` that names it, so it is said as every failed
    write is (rerun raises ``RuntimeError`` with the OS error as ``(os error N)`` in its text)."""
    import errno
    import re

    if isinstance(exc, OSError):
        return _named(exc, Path(path))
    found = re.search(r"os error (\d+)", str(exc))
    if found:
        number = int(found.group(1))
        return OSError(number, os.strerror(number), str(path))
    first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
    return OSError(errno.EIO, f"could not be written ({first})", str(path))


def remove_stale_temps(folder: str | Path, outputs: Iterable[str] | None = None,
                       fixed: Iterable[str] = ()) -> list[Path]:
    """Remove the temporary files a killed writer left in ``folder``: those of :func:`atomic_path` for
    the file names ``outputs`` (every ``.*.partial*`` file when ``outputs`` is None, for a folder the
    caller owns alone), and the ``fixed`` names. Only safe while no other process writes there
    (:func:`output_folder` holds the folder's lock). Returns what was removed."""
    folder = Path(folder)
    patterns = [f".*{TEMP_MARK}*"] if outputs is None else [temp_pattern(name) for name in outputs]
    found = {p for pattern in patterns for p in folder.glob(pattern)} | {folder / name for name in fixed}
    removed = []
    for stale in sorted(found):
        try:
            if stale.is_file() and not stale.is_symlink():
                stale.unlink()
                removed.append(stale)
        except OSError:  # gone meanwhile, or not ours to remove: it is ignored, as before
            pass
    return removed


@contextmanager
def output_folder(folder: str | Path, outputs: Iterable[str], fixed_temps: Iterable[str] = ()) -> Iterator[Path]:
    """An output folder for one writer: made if missing, locked (``flock`` on the folder itself, so no
    lock file is left behind, and the kernel drops it however the process ends), cleared of the
    temporary files that a killed writer of ``outputs`` left, and, when the block fails (bad input,
    a failed write, Ctrl-C), removed again if this call made it and it is still empty.

    A second writer into the same folder meanwhile is refused: ``InputError("--out", ...)``; so is a folder
    where one of ``outputs`` is something other than a file (a folder of that name), before any work."""
    import fcntl

    from kb.errors import InputError

    folder = Path(folder)
    made = [p for p in (folder, *folder.parents) if not p.exists()]  # the folders mkdir will make
    folder.mkdir(parents=True, exist_ok=True)
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise InputError("--out", str(folder), "another tabletop command is writing to this folder") from None
            except OSError:  # a file system without flock: go on unlocked, as before
                pass
            outputs, fixed_temps = tuple(outputs), tuple(fixed_temps)
            remove_stale_temps(folder, outputs, fixed_temps)
            for name in (*outputs, *fixed_temps):  # found now, not after the work, with half the files renamed
                if os.path.lexists(folder / name) and not (folder / name).is_file():
                    raise InputError("--out", str(folder / name), "is in the way: not a file (a folder?), and "
                                     "the command writes a file there")
            for name in fixed_temps:  # written in place (an output is renamed over, which replaces a link)
                if (folder / name).is_symlink():
                    raise InputError("--out", str(folder / name), "is in the way: a symbolic link, where the "
                                     "command writes a temporary file (the writes would go where it points)")
            yield folder
        finally:
            os.close(fd)
    except BaseException:
        for empty in made:  # innermost first; stops at the first folder that holds something
            try:
                empty.rmdir()
            except OSError:
                break
        raise
