"""The benchmark runner behind ``tabletop bench``: a suite's runs, in parallel, resumable, reported.

``run_bench(BenchOptions(...))``

1. loads and validates the suite (``tabletop.bench.suite``; a bad suite is an ``InputError``
   before anything is written);
2. reads ``DIR/results.jsonl`` (cutting a torn last line) and, with ``resume``, skips
   every run already recorded there, ok or failed; without ``resume`` a folder that
   already holds results is refused, so no sweep is ever mixed into another by accident;
3. runs the rest on the chosen executor (``tabletop.bench.executors``), appending one fsynced
   line per finished run and showing a rich progress bar (done, failed, time left);
4. writes ``results.parquet``, ``summary.md`` and ``plots/*.png`` from the records of
   this suite's runs (``tabletop.bench.results``, ``tabletop.bench.report``);
5. returns a report that says where all of it is.

Ctrl-C (and SIGTERM or SIGHUP, which the CLI turns into Ctrl-C) ends the workers, leaves
``results.jsonl`` complete up to the last finished run, removes ``.bench.lock``, prints how to
resume and re-raises ``KeyboardInterrupt`` (the CLI exits 130, 143 or 129).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Self

from kb.errors import InputError
from kb.files import atomic_write_json, atomic_write_text, remove_stale_temps
from tabletop.bench.executors import Executor, RunTask, make_executor
from tabletop.bench.report import run_files, summary_markdown, write_plots
from tabletop.bench.results import ResultsLog, select, write_parquet
from tabletop.bench.suite import MAX_SEEDS, RunSpec, Suite, load_suite, run_timeout
from tabletop.code_version import code_version, same_code
from tabletop.settings import RERUN_MODES, RunSettings

# Workers of one sweep (--jobs): each is a process (local) or a Ray task slot. A machine or a small
# cluster has far fewer cores than this; more would only start idle processes (docs/limits.md).
MAX_JOBS = 1_024


@dataclass(frozen=True)
class BenchOptions:
    suite: str = "quick"              # a bundled suite name or a suite TOML file
    seeds: int | None = None          # seeds 0..K-1 instead of the suite's seeds
    jobs: int = 1
    executor: str = "local"           # local | ray
    address: str | None = None        # Ray cluster address (ray only); None starts a local Ray instance
    out: Path = Path("runs/bench")
    resume: bool = False
    rerun: str = "save"               # telemetry of each run: off | save (DIR/runs/<id>/run.rrd) | spawn | connect
    progress: bool = True             # the rich progress bar on stderr
    run_timeout_s: float | None = None  # per-run time limit; None: the suite's run_timeout_s (default none)


@dataclass(frozen=True)
class BenchOutcome:
    """What a sweep did, for callers that want numbers rather than the report text."""

    suite: Suite
    planned: int
    skipped: int
    finished: int
    failed: int
    wall_time_s: float
    records: tuple[dict[str, Any], ...]
    plots: tuple[Path, ...]
    report: str


def run_bench(options: BenchOptions) -> str:
    """Run a suite; returns the report (where the table, plots and recordings are)."""
    return bench(options).report


def bench(options: BenchOptions) -> BenchOutcome:
    """``run_bench`` with the outcome as data."""
    if options.rerun not in RERUN_MODES:
        raise InputError("--rerun", options.rerun, f"must be one of {', '.join(RERUN_MODES)}")
    for flag, value, high in (("--seeds", options.seeds, MAX_SEEDS), ("--jobs", options.jobs, MAX_JOBS)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= high):
            raise InputError(flag, str(value), f"must be a whole number in [1, {high}]")
    if options.run_timeout_s is not None:
        run_timeout(options.run_timeout_s, str(options.run_timeout_s),
                    lambda where, message: InputError("--run-timeout", where, message))
    executor = make_executor(options.executor, options.jobs, options.address)
    suite = load_suite(options.suite)
    if options.seeds is not None:
        suite = suite.with_seed_count(options.seeds)
    specs = suite.runs()
    settings, sizes = _resolve_runs(specs, options.rerun)

    out = Path(options.out)
    log = ResultsLog(out / "results.jsonl")
    check_in_the_way(out)
    if log.path.exists() and not options.resume and log.read():
        raise InputError("--out", str(out), "results.jsonl already holds runs; pass --resume to finish or extend "
                                            "that sweep, or choose another folder")
    recorded = {r["run_id"] for r in log.read()} if log.path.is_file() else set()
    pending = any(s.run_id not in recorded for s in specs)  # none: the report is rebuilt, nothing runs
    # a cluster that cannot be reached fails the sweep before DIR is written
    with executor.session() if pending else contextlib.nullcontext():
        out.mkdir(parents=True, exist_ok=True)
        with folder_lock(out):
            return _sweep(suite, specs, settings, sizes, executor, log, out, options)


def _sweep(suite: Suite, specs: list[RunSpec], settings: dict[str, RunSettings], sizes: dict[str, int],
           executor: Executor, log: ResultsLog, out: Path, options: BenchOptions) -> BenchOutcome:
    log.repair()
    done = {r["run_id"] for r in log.read()}
    if log.skipped:  # kept as they are; the sweep reads past them, as every reader of the file does
        print(f"warning: {log.path}: {log.skipped} line(s) hold no run record and are skipped", file=sys.stderr)
    todo = largest_first([s for s in specs if s.run_id not in done], sizes)
    codes = _codes(out / "bench.json", code_version(), recorded=bool(done), running=bool(todo))
    _write_manifest(out / "bench.json", suite, specs, options, codes)

    start = time.perf_counter()
    counts = {"finished": 0, "failed": 0}
    with _Progress(options.progress, suite.name, total=len(specs), completed=len(specs) - len(todo)) as progress:
        def on_record(record: dict[str, Any]) -> None:
            log.append(record)
            counts["finished"] += 1
            counts["failed"] += record["status"] != "ok"
            progress.advance(failed=record["status"] != "ok")

        limit = _run_timeout(suite, options)
        tasks = [RunTask(spec, settings[spec.run_id], str(out.resolve()), limit) for spec in todo]
        try:
            if tasks:
                executor.run(tasks, on_record)
        except KeyboardInterrupt:
            progress.stop()
            logged = log.read()
            finished = {r["run_id"] for r in logged}
            for task in tasks:  # the workers are ended: what the runs they held left goes, --resume redoes them
                if task.spec.run_id not in finished:
                    task.forget()
            recorded = len(select(logged, specs))
            print(f"interrupted: {recorded} of {len(specs)} runs recorded in {log.path}; "
                  f"the same command with --resume finishes the sweep", file=sys.stderr)
            raise
    wall = time.perf_counter() - start

    records = select(log.read(), specs)
    write_parquet(records, out / "results.parquet")
    summary = summary_markdown(records, suite=suite.name, planned=len(specs), out=out, rerun=options.rerun)
    atomic_write_text(out / "summary.md", summary)
    plots = write_plots(records, out / "plots")
    report = _report(suite, out, specs, records, len(specs) - len(todo), counts, wall, plots, options.rerun)
    return BenchOutcome(suite=suite, planned=len(specs), skipped=len(specs) - len(todo),
                        finished=counts["finished"], failed=counts["failed"], wall_time_s=wall,
                        records=tuple(records), plots=tuple(plots), report=report)


def largest_first(specs: list[RunSpec], sizes: dict[str, int]) -> list[RunSpec]:
    """The runs of the largest scenes (most blocks, ``sizes`` by scenario path) first, the suite's order
    among equals: a run's cost grows with its blocks, so the sweep ends on short runs and no worker
    idles while another finishes a long one (longest-processing-time order)."""
    return sorted(specs, key=lambda s: -sizes[s.scenario_path])


def _resolve_runs(specs: list[RunSpec], rerun: str) -> tuple[dict[str, RunSettings], dict[str, int]]:
    """Every run's settings by run id, each scenario x condition resolved once (the scenario's own
    tables merged with the condition's) before any folder is written: a bad merge fails the sweep now;
    and the blocks of each scenario, by path."""
    from tabletop.scenario import load_scene
    from tabletop.settings import resolve, with_learner

    scenes: dict[str, Any] = {}
    resolved: dict[tuple[str, str], RunSettings] = {}
    out: dict[str, RunSettings] = {}
    unheard: dict[str, str] = {}  # condition name -> who named the trainer that takes no part
    for spec in specs:
        key = (spec.scenario_path, spec.condition.name)
        if key not in resolved:
            if spec.scenario_path not in scenes:
                scenes[spec.scenario_path] = load_scene(spec.scenario_path)
            own = spec.condition.plugin_objects()  # a plug-in combiner and trainer are resolved as tabletop.run's
            scene = spec.condition.with_kb(scenes[spec.scenario_path])
            resolved[key] = resolve(scene, spec.options(rerun), combiner=own.combiner, trainer=own.trainer)
            if own.learner is not None:
                resolved[key] = with_learner(resolved[key], own.learner)
            if resolved[key].unheard is not None:
                condition = spec.condition
                unheard.setdefault(condition.name, f"trainer {condition.trainer}" if condition.trainer
                                   else resolved[key].unheard.removeprefix(f"{spec.options(rerun).source}."))
        out[spec.run_id] = resolved[key].with_run(seed=spec.seed)
    combiners = {s.condition.name: s.condition.combiner for s in specs}
    for name, who in unheard.items():  # a grid of combiners x trainers crosses env-only with trainers
        print(f"warning: condition {name}: {who} takes no part: combiner {combiners[name]} ignores feedback, "
              f"so its runs repeat those without a trainer", file=sys.stderr)
    return out, {path: len(scene.blocks) for path, scene in scenes.items()}


def _run_timeout(suite: Suite, options: BenchOptions) -> float | None:
    return options.run_timeout_s if options.run_timeout_s is not None else suite.run_timeout_s


LOCK_FILE = ".bench.lock"
SWEEP_FILES = ("results.jsonl", "results.parquet", "summary.md", "bench.json", LOCK_FILE)
"""What a sweep writes in DIR, besides the folders ``SWEEP_FOLDERS``."""
SWEEP_FOLDERS = ("plots", "runs")


def check_in_the_way(out: Path) -> None:
    """Refuse DIR before any run when a name the sweep writes holds something else: a folder or a
    symbolic link where it writes a file (``results.jsonl`` and the lock are written in place, and a
    link would send the writes to whatever it names), a file where it makes a folder. Found at the
    end, they failed the sweep after all its runs, and a file ``runs`` failed every run."""
    for name in SWEEP_FILES:
        path = out / name
        if path.is_symlink() or (os.path.lexists(path) and not path.is_file()):
            what = "a symbolic link" if path.is_symlink() else "not a file (a folder?)"
            raise InputError("--out", str(path), f"is in the way: {what}, and the sweep writes a file there")
    for name in SWEEP_FOLDERS:
        path = out / name
        if os.path.lexists(path) and not path.is_dir():
            raise InputError("--out", str(path), "is in the way: not a folder, and the sweep makes one there")


@contextmanager
def folder_lock(out: Path) -> Iterator[None]:
    """Hold ``DIR/.bench.lock`` for the whole sweep: a second sweep into the same folder would duplicate runs.

    The lock is ``flock`` on the file, which the kernel drops when the process ends, however it
    ends: a lock file that ``kill -9`` leaves behind is an unlocked file, harmless, and the next
    sweep (``--resume``) takes it over. The sweep removes the file when it ends (done, failed,
    Ctrl-C, SIGTERM), unlinking it while still holding the lock; a sweep that opened the old file
    meanwhile finds, once it holds the lock, that the path no longer names its file, and tries
    again on the new one. Under the lock, the temporary files a killed sweep left in DIR and
    DIR/plots are removed (no other writer can be there).
    """
    path = out / LOCK_FILE
    while True:
        try:  # "a+": opening never truncates a holder's file; never through a link planted there
            handle = os.fdopen(os.open(path, os.O_RDWR | os.O_CREAT | os.O_APPEND | os.O_NOFOLLOW, 0o644),
                               "a+", encoding="utf-8")
        except OSError as exc:
            if exc.errno != errno.ELOOP:
                raise
            raise InputError("--out", str(path), "is in the way: a symbolic link, and the sweep writes its lock "
                                                 "file there") from None
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            raise InputError("--out", str(out), "another tabletop bench is writing to this folder") from None
        except BaseException:
            handle.close()
            raise
        try:
            same = os.stat(path).st_ino == os.fstat(handle.fileno()).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        handle.close()  # removed by the sweep that held it just before: lock the new file
    try:
        handle.truncate(0)
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        remove_stale_temps(out)
        remove_stale_temps(out / "plots")
        yield
    finally:
        try:
            path.unlink(missing_ok=True)
        finally:
            handle.close()


def _codes(path: Path, code: dict[str, str | None], *, recorded: bool, running: bool) -> list[dict]:
    """The code of every sweep that added runs to this folder, oldest first (``bench.json``'s ``code``),
    this one's added when it runs something; a warning when runs recorded so far came from other code:
    the table will mix the results of both."""
    try:
        before = json.loads(path.read_text(encoding="utf-8")).get("code") if recorded else []
    except (OSError, ValueError, AttributeError):
        before = None
    codes = before if isinstance(before, list) else [before] if isinstance(before, dict) else []
    if recorded and running and not any(same_code(c, code) for c in codes):
        made = ("; ".join(f"version {c.get('version')}, commit {c.get('commit')}" for c in codes if isinstance(c, dict))
                or "code that recorded no version")
        print(f"warning: {path}: the runs recorded so far were made by {made}; this is version {code['version']}, "
              f"commit {code['commit']}: the table will mix the results of both", file=sys.stderr)
    if running and not (codes and same_code(codes[-1], code)):
        codes.append(code)
    return codes  # empty only for runs recorded by code that kept no record of itself


def _write_manifest(path: Path, suite: Suite, specs: list[RunSpec], options: BenchOptions,
                    codes: list[dict]) -> None:
    """``bench.json``: what this folder's sweep is (suite, seeds, run ids, the code of each sweep that
    added runs), for people and scripts."""
    payload = {"code": codes, "suite": suite.name, "source": suite.source, "seeds": list(suite.seeds),
               "scenarios": [name for name, _ in suite.scenarios],
               "conditions": [c.as_dict() for c in suite.conditions],
               "executor": options.executor, "jobs": options.jobs, "rerun": options.rerun,
               "run_timeout_s": _run_timeout(suite, options),
               "runs": [s.run_id for s in specs]}
    atomic_write_json(path, payload)


def _report(suite: Suite, out: Path, specs: list[RunSpec], records: list[dict[str, Any]], skipped: int,
            counts: dict[str, int], wall: float, plots: list[Path], rerun: str) -> str:
    ok = sum(r["status"] == "ok" for r in records)
    failed = len(records) - ok
    lines = [(f"bench {suite.name}: {len(specs)} runs ({len(suite.scenarios)} scenarios x "
              f"{len(suite.conditions)} conditions x {len(suite.seeds)} seeds): {ok} ok, {failed} failed; "
              f"ran {counts['finished']} in {wall:.1f} s, {skipped} were already recorded")]
    lines.append(f"table:      {out / 'summary.md'}")
    lines.append(f"results:    {out / 'results.jsonl'}, {out / 'results.parquet'}")
    lines.append(f"plots:      {out / 'plots'}/ ({', '.join(p.name for p in plots) or 'none'})")
    lines.append(f"recordings: {out / 'runs'}/<run id>/ ({run_files(rerun)})")
    if failed:
        lines.append(f"failed runs ({failed}): the table's last section; a run that raised has its traceback in "
                     f"{out / 'runs'}/<run id>/error.txt")
    return "\n".join(lines)


class _Progress:
    """The rich progress bar of a sweep (stderr): runs done of all, failed, elapsed and time left."""

    def __init__(self, enabled: bool, title: str, total: int, completed: int) -> None:
        self.enabled = enabled
        self.failed = 0
        self._bar: Any = None
        self._task: Any = None
        if enabled:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )
            self._bar = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                                 TextColumn("runs  failed {task.fields[failed]}"), TimeElapsedColumn(),
                                 TextColumn("left"), TimeRemainingColumn(),
                                 console=Console(stderr=True), speed_estimate_period=3600.0)
            self._task = self._bar.add_task(title, total=total, completed=completed, failed=0)

    def __enter__(self) -> Self:
        if self._bar is not None:
            self._bar.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def advance(self, failed: bool) -> None:
        self.failed += failed
        if self._bar is not None:
            self._bar.update(self._task, advance=1, failed=self.failed)

    def stop(self) -> None:
        if self._bar is not None:
            self._bar.stop()
