"""How every ``tabletop`` command leaves: one ``error:`` line, or a signal's 128 + N.

Shared by the typer app (``tabletop.cli.commands``) and the typer-free ``plan`` command
(``tabletop.cli.plan``, through ``tabletop.__main__``), so all of them speak the same way.
Standard library only.

Exit codes (docs/commands.md): 0 done; 2 bad input (one ``error:`` line); 1 could not finish
(an internal failure, a solve timeout, or a write that failed: one ``error:`` line);
130 Ctrl-C (SIGINT), 143 SIGTERM, 129 SIGHUP: the command cleaned up as for Ctrl-C first.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
from typing import NoReturn

WRITE_FAILED = 1  # a write failed (full disk, read-only folder, stdout closed or full)
READER_LEFT = 1   # stdout's reader went away (`| head`): no message, as every Unix tool
SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)  # each ends a command as Ctrl-C does
RETRY_S = 0.05    # how soon an interrupt that could not be raised (inside an import) is raised again
_received: int | None = None  # the first of SIGNALS that arrived
_retry = False    # the next call of the handler is our own retry, not a second signal
_written: str | None = None  # what the command has written whole, when an interrupt comes after that


def fail(message: str, code: int) -> NoReturn:
    """One ``error:`` line on stderr (newlines folded), then exit."""
    print("error: " + " ".join(message.split()), file=sys.stderr)
    sys.exit(code)


def handle_signals() -> None:
    """SIGTERM and SIGHUP end a command as Ctrl-C (SIGINT) does: ``KeyboardInterrupt`` is raised in the
    main thread, so every cleanup that Ctrl-C runs (a recording's ``.partial`` file removed, a sweep's
    workers ended and its lock removed) runs too; :func:`interrupted` then exits 128 + the signal.

    * A signal the parent set to be ignored (``nohup``, ``&`` in a script) stays ignored.
    * An interrupt is never lost: one that lands inside an import (where a C extension would turn it
      into an ``ImportError`` that optional-import code swallows) is raised again right after it, and
      one swallowed by a destructor or a C callback (Python's "Exception ignored") is raised again too.
    * A second SIGTERM or SIGHUP while the first is cleaned up ends the process at once (the next run
      into the folder removes what that leaves); a second Ctrl-C interrupts the cleanup, as in Python.
    * Python code runs between MuJoCo steps and clingo calls, so the interrupt lands within one.
    """
    for signum in SIGNALS:
        with contextlib.suppress(ValueError, OSError):  # not the main thread, or no such signal here
            if signal.getsignal(signum) in (signal.SIG_DFL, signal.default_int_handler):
                signal.signal(signum, _as_ctrl_c)
    if not isinstance(sys.unraisablehook, _QuietAfterInterrupt):
        sys.unraisablehook = _QuietAfterInterrupt(sys.unraisablehook)


def signalled() -> int | None:
    """The signal that is ending this command, if one is."""
    return _received


def _as_ctrl_c(signum: int, frame: object) -> None:
    global _received, _retry
    retry, _retry = _retry, False
    if _received is not None and not retry and signum != signal.SIGINT:
        signal.signal(signum, signal.SIG_DFL)  # a second one: end now, as the default action would
        os.kill(os.getpid(), signum)
        return
    if _received is None:
        _received = signum
    if _in_import(frame):
        _raise_soon(_received)
        return
    raise KeyboardInterrupt


def _in_import(frame) -> bool:
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib"):
            return True
        frame = frame.f_back
    return False


def _raise_soon(signum: int) -> None:
    """Have the handler called again in the main thread shortly (``_thread.interrupt_main``)."""
    import _thread
    import threading

    def again() -> None:
        global _retry
        _retry = True
        _thread.interrupt_main(signum)

    timer = threading.Timer(RETRY_S, again)
    timer.daemon = True
    timer.start()


class _QuietAfterInterrupt:
    """``sys.unraisablehook`` that, once an interrupt arrived, raises again one a destructor or a C
    callback swallowed, and keeps the teardown's destructor noise (objects the interrupt left half
    made) off stderr; before any interrupt it is Python's own hook."""

    def __init__(self, previous) -> None:
        self.previous = previous

    def __call__(self, unraisable) -> None:
        if _received is None:
            self.previous(unraisable)
        elif isinstance(unraisable.exc_value, KeyboardInterrupt):
            _raise_soon(_received)


def written(what: object) -> None:
    """The command's outputs are in place (``what``: its folder or file): an interrupt from now on
    says so, as ``aborted after writing DIR``, still with 128 + the signal (a shell loop stops)."""
    global _written
    _written = str(what)


def interrupted() -> NoReturn:
    """Ctrl-C or a handled signal: say so and leave at once (exit 130, or 128 + the signal). Finished
    results are already on disk (fsynced); skipping the interpreter's exit hooks avoids
    concurrent.futures' atexit hook writing to the wake-up pipe of a process pool that the interrupt
    already tore down (a stray traceback)."""
    signum = _received if _received is not None else signal.SIGINT
    with contextlib.suppress(OSError, ValueError):  # stderr gone too (a closed terminal)
        after = "" if _written is None else f" after writing {_written}"
        print(f"aborted{after}" if signum == signal.SIGINT else f"aborted ({signal.Signals(signum).name}){after}",
              file=sys.stderr)
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError, AttributeError):
            stream.flush()
    os._exit(128 + signum)


def write_failed(exc: OSError) -> int:
    """A write that failed: one ``error:`` line naming what could not be written (the file, or
    stdout), straight to the descriptor (``sys.stderr`` may be the broken one); returns the exit code.
    Output files are written whole or not at all (``kb.files``), so nothing half-written is left."""
    if isinstance(exc, BrokenPipeError):
        return READER_LEFT
    if exc.filename is not None:  # a file: named first, as the bad-input lines name theirs
        line = f"{exc.filename}: {exc.strerror or exc}"
    else:  # stdout (or a write that names nothing): Python's own words, `[Errno 28] No space left on device`
        line = str(exc) or type(exc).__name__
    with contextlib.suppress(OSError):
        os.write(2, ("error: " + " ".join(line.split()) + "\n").encode(errors="replace"))
    if exc.filename is None:
        _quiet_stdout()
    return WRITE_FAILED


def flush_streams() -> int | None:
    """Flush stdout and stderr before exit; the exit code of a flush that failed, else None."""
    try:
        for stream in (sys.stdout, sys.stderr):
            if stream is not None:  # closed at start (`>&-`)
                stream.flush()
    except OSError as exc:
        return write_failed(exc)
    return None


def _quiet_stdout() -> None:
    """After stdout failed, point its descriptor at /dev/null: what it still buffers then goes nowhere,
    instead of failing again at exit with Python's "Exception ignored" message."""
    with contextlib.suppress(OSError):
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)
        os.close(null)
