"""The results of a sweep: one record per run, the append-only ``results.jsonl`` and ``results.parquet``.

``results.jsonl`` is the sweep's source of truth. Only the driver process writes
it, one complete line per finished run, flushed and fsynced before the next run
is counted, so a crash or a ``kill -9`` at any moment loses at most the line
being written. A torn last line (no trailing newline, or not valid JSON) is
ignored when reading and cut off before appending again, so ``--resume`` redoes
exactly the runs that have no complete line.
"""

from __future__ import annotations

import json
import os
import signal
import threading
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any, TypeVar

from kb.files import atomic_path
from tabletop.bench.suite import RunSpec
from tabletop.summary import SUMMARY_COLUMNS, SUMMARY_FIELDS

T = TypeVar("T")
R = TypeVar("R")

__all__ = ["FAILED", "OK", "PARQUET_COLUMNS", "SUMMARY_FIELDS", "ResultsLog", "failed_record", "logged_map",
           "ok_record", "parquet_schema", "select", "write_parquet"]

OK, FAILED = "ok", "failed"
_HELD = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}  # tabletop.cli.exits.SIGNALS: what ends a sweep


def ok_record(spec: RunSpec, summary: dict[str, Any], run_dir: str) -> dict[str, Any]:
    """The results line of a finished run: its summary plus what the sweep knows about it."""
    return {**_head(spec, OK, None), **summary, "run_dir": run_dir}


def failed_record(spec: RunSpec, error: str, run_dir: str, wall_time_s: float | None = None, *,
                  what_ran: dict[str, Any] | None = None) -> dict[str, Any]:
    """The results line of a run that raised or whose worker died: null outcomes, the error.

    ``what_ran`` (``RunSettings.what_ran()``) gives the physics mode and the trainer as an
    ok run's summary would; without it the condition's own values stand."""
    summary: dict[str, Any] = dict.fromkeys(SUMMARY_FIELDS)
    summary.update(scenario=spec.scenario, seed=spec.seed, physics=spec.condition.physics,
                   trainer=spec.condition.trainer, combiner=spec.condition.combiner, wall_time_s=wall_time_s)
    summary.update(what_ran or {})
    return {**_head(spec, FAILED, error), **summary, "run_dir": run_dir}


def _head(spec: RunSpec, status: str, error: str | None) -> dict[str, Any]:
    return {"run_id": spec.run_id, "suite": spec.suite, "condition": spec.condition.as_dict(),
            "status": status, "error": error}


class ResultsLog:
    """``results.jsonl``: append one fsynced line per run; read back every complete line."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.skipped = 0  # complete lines the last read found no run record in

    def read(self) -> list[dict[str, Any]]:
        """Every complete, valid record in file order; a torn or garbled line is skipped (counted in
        ``skipped``)."""
        self.skipped = 0
        if not self.path.exists():
            return []
        records: list[dict[str, Any]] = []
        data = self.path.read_bytes()
        for line in data.split(b"\n")[:-1]:  # the piece after the last newline is empty or torn
            try:
                record = json.loads(line)
            except (json.JSONDecodeError, UnicodeDecodeError):
                record = None
            if isinstance(record, dict) and isinstance(record.get("run_id"), str):
                records.append(record)
            elif line.strip():
                self.skipped += 1
        return records

    def repair(self) -> int:
        """Cut a torn last line (a crash mid-write) so the next append starts on a fresh line.

        Returns the number of bytes removed.
        """
        if not self.path.exists():
            return 0
        data = self.path.read_bytes()
        if not data or data.endswith(b"\n"):
            return 0
        keep = data.rfind(b"\n") + 1
        with self.path.open("r+b") as fh:
            fh.truncate(keep)
            fh.flush()
            os.fsync(fh.fileno())
        return len(data) - keep

    def append(self, record: dict[str, Any]) -> None:
        """One line, written, flushed and fsynced with Ctrl-C (and SIGTERM, SIGHUP, which end a command as
        Ctrl-C does) held back until it is on disk."""
        line = json.dumps(record, separators=(",", ":"), default=str) + "\n"
        held = threading.current_thread() is threading.main_thread()
        if held:
            signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
        try:
            with self.path.open("a", encoding="utf-8") as fh:
                fh.write(line)
                fh.flush()
                os.fsync(fh.fileno())
        finally:
            if held:
                signal.pthread_sigmask(signal.SIG_UNBLOCK, _HELD)


def select(records: Iterable[dict[str, Any]], specs: Sequence[RunSpec]) -> list[dict[str, Any]]:
    """The records of these runs in plan order; the first line of a run wins, others' runs are left out."""
    first: dict[str, dict[str, Any]] = {}
    for record in records:
        first.setdefault(record["run_id"], record)
    return [first[s.run_id] for s in specs if s.run_id in first]


PARQUET_COLUMNS: tuple[tuple[str, str], ...] = (
    ("run_id", "str"), ("suite", "str"), ("condition_name", "str"), ("condition", "json"),
    ("status", "str"), ("error", "str"),
    *SUMMARY_COLUMNS,  # the run's summary (tabletop.summary.RunSummary): a failed run has it as null
    ("run_dir", "str"),
)
"""Every column of ``results.parquet`` and its kind, in order; the one list the schema is built from.

``condition_name`` is derived from ``condition``; every other name is a key of a results line.
Kinds: ``str``, ``int`` (int64), ``float`` (double), ``bool``, ``strs`` (list<string>), ``floats``
(list<double>) and ``json`` (the value as JSON text: objects, lists of lists, irregular rows).
Every column is nullable: a failed run has null outcomes."""

JSON_COLUMNS: tuple[str, ...] = tuple(name for name, kind in PARQUET_COLUMNS if kind == "json")


def parquet_schema():
    """The fixed ``pyarrow`` schema of ``results.parquet``: the same for every sweep, whatever its runs hold."""
    import pyarrow as pa

    types = {"str": pa.string(), "int": pa.int64(), "float": pa.float64(), "bool": pa.bool_(),
             "strs": pa.list_(pa.string()), "floats": pa.list_(pa.float64()), "json": pa.string()}
    return pa.schema([pa.field(name, types[kind]) for name, kind in PARQUET_COLUMNS])


def write_parquet(records: Sequence[dict[str, Any]], path: Path) -> None:
    """``results.parquet``: one row per run, with the schema of ``parquet_schema()`` whatever the runs hold.

    A key missing from a record (a failed run's extra fields) is null. A key that ``PARQUET_COLUMNS``
    does not list is kept as a JSON-text column after the listed ones, so nothing is lost, but then the
    schema is no longer fixed: add the field to ``PARQUET_COLUMNS``.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema = parquet_schema()
    known = set(schema.names)
    extra = sorted({key for record in records for key in record} - known)
    schema = pa.schema([*schema, *(pa.field(key, pa.string()) for key in extra)])
    kinds = {**dict(PARQUET_COLUMNS), **dict.fromkeys(extra, "json")}
    arrays, fields = [], []
    for field in schema:
        if field.name == "condition_name":
            values = [_condition_name(record.get("condition")) for record in records]
        else:
            values = [record.get(field.name) for record in records]
        if kinds[field.name] == "json":
            values = [None if v is None else json.dumps(v, sort_keys=True) for v in values]
        try:
            if kinds[field.name] == "int" and any(not _is_int(v) for v in values if v is not None):
                raise TypeError("a value is not an integer")  # pyarrow would cut 2.5 to 2 silently
            arrays.append(pa.array(values, type=field.type))
        except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError, OverflowError) as exc:
            # a value of another type (a plug-in's summary?): keep it as JSON text rather than lose the sweep's table
            warnings.warn(f"results.parquet: column {field.name!r} is not {field.type} ({exc}); written as JSON text",
                          stacklevel=2)
            field = pa.field(field.name, pa.string())
            arrays.append(pa.array([None if v is None else json.dumps(v, sort_keys=True, default=str)
                                    for v in values], type=pa.string()))
        fields.append(field)
    table = pa.Table.from_arrays(arrays, schema=pa.schema(fields))
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _condition_name(condition: Any) -> str | None:
    return condition.get("name") if isinstance(condition, dict) else None


def logged_map(fn: Callable[[T], R], tasks: Sequence[T], jobs: int, records: Path,
               line: Callable[[R], dict[str, Any]]) -> Iterator[R]:
    """``fn`` over ``tasks`` in ``jobs`` worker processes (in order), each result appended to ``records``
    as one JSON line (``line(result)``) as soon as it is back, so a benchmark stopped halfway keeps what
    finished; yields the results. The benchmark scripts' runner (the suite runner has ``ResultsLog``)."""
    records.parent.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(jobs) as pool, records.open("a") as log:
        for result in pool.map(fn, tasks):
            log.write(json.dumps(line(result)) + "\n")
            log.flush()
            yield result
