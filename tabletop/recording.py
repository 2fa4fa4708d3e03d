"""A command's Rerun recording, from the first check to the file in place: one piece for ``run`` and ``execute``.

    recording = Recording(mode, out, recording_id)  # a viewer that cannot start: InputError, no folder yet
    with recording.writing(OUTPUTS) as rec:         # the folder: made, locked, cleared of stale temps
        telemetry = rec.open()                      # save: DIR/.run.rrd.partial, written as the run goes
        ...                                         # log to it
        rec.close()                                 # rerun's failed write -> that file's OSError
        with atomic_paths(*OUTPUTS, first=rec.commit) as tmps:  # .partial -> run.rrd (or an older
            ... write the other outputs ...         #   run.rrd removed), then them: one step no interrupt splits

Leaving the ``with`` by an exception (bad input, a fault, a failed write, Ctrl-C, SIGTERM) closes the
telemetry quietly and removes the ``.partial``: no half recording is ever left behind.
"""

from __future__ import annotations

import contextlib
import os
import uuid
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from kb.errors import InputError
from kb.files import output_folder, write_error

RRD_FILE = "run.rrd"
RRD_TEMP = ".run.rrd.partial"  # the recording while it is written (rerun writes it as the run goes)

_RECORDING_NAMESPACE = uuid.UUID("6f1c7a52-3b1e-4c55-9d0e-7a61b7f0e2d4")


def recording_id_for(scene: str, seed: int, condition: str = "") -> str:
    """A fixed recording id (a UUIDv5) for ``scene``, ``seed`` and ``condition`` (any text that tells
    the runs of one scene and seed apart), so a seed reproduces its recording."""
    return str(uuid.uuid5(_RECORDING_NAMESPACE, f"{scene}/{seed}" + (f"/{condition}" if condition else "")))


class Recording:
    """The telemetry of one command writing into ``out``; ``mode`` is one of ``tabletop.rerun_modes.RERUN_MODES``."""

    def __init__(self, mode: str, out: Path, recording_id: str, *, blame: str = "--rerun") -> None:
        self.mode = mode
        self.out = Path(out)
        self.recording_id = recording_id
        self.blame = blame
        self.telemetry: Any = None
        self._writes_partial = False  # only then is the .partial ours to remove (not a busy folder's writer's)
        if mode not in ("save", "off"):  # a viewer: started now, before any folder is made
            self.telemetry = self._start(None)

    @property
    def partial(self) -> Path:
        return self.out / RRD_TEMP

    def open(self) -> Any:
        """The ``tabletop.telemetry.Telemetry`` to log to (save mode: its file is made now, in ``out``);
        None when off (rerun, and the pyarrow it brings, about 90 MB, are then never imported)."""
        if self.telemetry is None and self.mode != "off":
            self._writes_partial = True
            self.telemetry = self._start(self.partial)
        return self.telemetry

    def close(self) -> None:
        """Finish the recording; rerun's error on a file it could not write becomes that file's OSError."""
        if self.telemetry is None:
            return
        try:
            self.telemetry.close()
        except RuntimeError as exc:
            raise write_error(exc, self.out / RRD_FILE) from None

    def commit(self) -> None:
        """Put the recording in place; without one, an older run's ``run.rrd`` is removed (it would mislead)."""
        if self.mode == "save" and self.partial.exists():
            os.replace(self.partial, self.out / RRD_FILE)
        elif self.mode != "save":
            (self.out / RRD_FILE).unlink(missing_ok=True)

    def _start(self, path: Path | None) -> Any:
        from tabletop.telemetry import Telemetry

        try:
            return Telemetry(self.mode, path, recording_id=self.recording_id)
        except ValueError as exc:
            raise InputError(self.blame, self.mode, str(exc)) from None
        except RuntimeError as exc:  # rerun could not open the file (a full disk, a read-only folder)
            raise write_error(exc, self.out / RRD_FILE) from None

    @contextmanager
    def writing(self, outputs: Iterable[str]) -> Iterator[Recording]:
        """``out`` as the command's output folder (``kb.files.output_folder``: made, locked, cleared of a
        killed writer's temporary files) with this recording in it. Leaving by an exception closes the
        telemetry quietly and removes the ``.partial`` before the folder is tidied (removed again when
        this call made it)."""
        try:
            with output_folder(self.out, (*outputs, RRD_FILE), fixed_temps=(RRD_TEMP,)):
                try:
                    yield self
                except BaseException:
                    self._close_quietly()
                    if self._writes_partial:
                        with contextlib.suppress(OSError):
                            self.partial.unlink(missing_ok=True)
                    raise
        except BaseException:
            self._close_quietly()  # a viewer's, when the folder could not be had (another writer holds it)
            raise

    def _close_quietly(self) -> None:
        if self.telemetry is not None:
            with contextlib.suppress(Exception):
                self.telemetry.close()
