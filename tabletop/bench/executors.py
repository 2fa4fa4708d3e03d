"""Where the runs of a sweep execute: a local pool of spawned processes, or Ray tasks.

Both executors call :func:`execute_run` once per run, in a process of their own, and
hand every finished run's record to the driver's ``on_record`` callback in the
driver's main thread (the only writer of ``results.jsonl``).

* :class:`LocalExecutor` keeps ``jobs`` slots, each a one-worker
  ``ProcessPoolExecutor`` with the ``spawn`` start method (no fork of a process
  that holds MuJoCo, clingo or Rerun state). A worker is reused for many runs; when
  one dies (``os._exit``, a segfault in native code, the OOM killer) only its slot's
  pool breaks, so the run it held is known exactly: it is recorded as failed and the
  slot gets a fresh worker, while the other slots go on.
* :class:`RayExecutor` submits one Ray task per run with ``num_cpus=1`` and no
  retries, to a running cluster (``--address``) or a local Ray instance of ``jobs``
  CPUs, so a sweep that outgrows one machine runs unchanged.

A run with a time limit (``--run-timeout``, a suite's ``run_timeout_s``) is stopped in
its worker, so both executors behave alike:

* at the limit, ``SIGALRM`` raises :class:`RunTimeout` in the run (MuJoCo steps and
  clingo solves return to Python often), which becomes a ``failed`` record with the
  traceback in the run's ``error.txt``; should code that catches everything swallow it
  (an alarm landing in a ``__del__``), it fires again every ``REARM_S`` (1 s), and a run that
  returns after its limit without it is failed all the same;
* a run stuck in native code that never returns to Python is ended ``HANG_GRACE_S``
  later by ``faulthandler``'s watchdog thread (it needs no GIL): it writes every
  thread's stack to the run's ``hang.txt`` and exits the worker; the driver records
  that run as :data:`HUNG` and the slot gets a fresh worker.

Test hooks: an environment variable holding an ``fnmatch`` pattern of run ids makes
the matching runs' workers misbehave for real. ``TABLETOP_BENCH_CRASH``: the worker
kills its own process with ``os._exit(1)`` before the run starts.
``TABLETOP_BENCH_HANG``: the run sleeps forever (a hang in Python).
``TABLETOP_BENCH_HANG_NATIVE``: the run blocks ``SIGALRM`` first, as native code
that never returns to the interpreter would be deaf to it.
"""

from __future__ import annotations

import contextlib
import faulthandler
import fnmatch
import importlib.util
import multiprocessing
import os
import shutil
import signal
import sys
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Collection, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from kb.errors import InputError
from kb.files import remove_stale_temps
from tabletop.bench.results import failed_record, ok_record
from tabletop.bench.suite import RunSpec

if TYPE_CHECKING:
    from tabletop.settings import RunSettings

CRASH_ENV = "TABLETOP_BENCH_CRASH"
HANG_ENV = "TABLETOP_BENCH_HANG"
HANG_NATIVE_ENV = "TABLETOP_BENCH_HANG_NATIVE"
TEST_HOOKS = (CRASH_ENV, HANG_ENV, HANG_NATIVE_ENV)
EXECUTORS: tuple[str, ...] = ("local", "ray")
WORKER_DIED = "worker process died during the run (killed, crashed in native code, or exited)"
WORKER_DIED_AT_START = ("worker process died before the run began (killed, or it failed as it started; with the "
                        "local executor, a Python script that calls tabletop.bench.runner.bench needs "
                        "`if __name__ == \"__main__\":`, since each worker imports it; docs/bench.md)")
HUNG = "the run hung past its time limit and did not return to Python; its worker was ended (stacks in hang.txt)"
HANG_GRACE_S = 10.0
REARM_S = 1.0  # after the limit, the alarm fires again this often until the run is stopped: long enough
# for the run's own cleanup as its RunTimeout unwinds it (a recording's close: milliseconds)
HANG_FILE = "hang.txt"
PARENT_POLL_S = 1.0  # how often a worker checks that its driver is alive
_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


class RunTimeout(BaseException):
    """A run went on past its time limit.

    A ``BaseException``, as ``KeyboardInterrupt``: the learner's and the simulator's
    ``except Exception`` fault handlers must not take it for a physics fault and go on."""
_THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@dataclass(frozen=True)
class RunTask:
    """What a worker needs for one run: the spec, its settings as the driver resolved them, the sweep folder."""

    spec: RunSpec
    settings: RunSettings  # seed and telemetry mode included; the worker resolves nothing again
    out: str      # the sweep folder DIR; the run writes DIR/runs/<run-id>/
    timeout_s: float | None = None  # None: no time limit

    @property
    def run_dir(self) -> str:
        return f"runs/{self.spec.run_id}"

    def died_record(self) -> dict[str, Any]:
        """The record of a run whose worker died: hung past its limit (a stack dump exists) or crashed.
        What the dead writer left in the run's folder (its recording's ``.partial`` file) is removed, and
        ``error.txt`` says why the folder holds no results, as it does for a run that raised."""
        folder = Path(self.out) / self.run_dir
        dump = folder / HANG_FILE
        hung = dump.exists() and dump.stat().st_size > 0
        began = folder.is_dir()  # the worker makes it first thing
        reason = HUNG if hung else WORKER_DIED if began else WORKER_DIED_AT_START
        with contextlib.suppress(OSError):  # the record counts; the folder's tidying is a courtesy
            if began:
                remove_stale_temps(folder)
                if not hung:
                    dump.unlink(missing_ok=True)  # armed, never written: the worker died before its limit
            folder.mkdir(parents=True, exist_ok=True)  # the report points at its error.txt
            (folder / "error.txt").write_text(reason + "\n", encoding="utf-8")
        return failed_record(self.spec, reason, self.run_dir, what_ran=self.settings.what_ran())

    def forget(self) -> None:
        """Remove the folder of a run that was stopped before it was recorded (Ctrl-C): it holds nothing
        finished, only what its killed worker left, and ``--resume`` makes it afresh."""
        shutil.rmtree(Path(self.out) / self.run_dir, ignore_errors=True)


OnRecord = Callable[[dict[str, Any]], None]


class Executor(Protocol):
    def session(self) -> contextlib.AbstractContextManager[None]:
        """Where the runs will execute, made ready (a cluster connected): the sweep enters it before it
        writes anything, so an executor that cannot start leaves no folder behind."""

    def run(self, tasks: Sequence[RunTask], on_record: OnRecord) -> None:
        """Execute every task, calling ``on_record`` once per task; KeyboardInterrupt stops all workers."""


def execute_run(task: RunTask) -> dict[str, Any]:
    """One run in a worker: a fresh run folder, ``run_to_dir``, and its results record.

    Any exception becomes a ``failed`` record (with the traceback in the run's
    ``error.txt``), so one bad run never stops a sweep.
    """
    start = time.perf_counter()
    out = Path(task.out) / task.run_dir
    try:
        from tabletop.closed_loop import run_to_dir
        from tabletop.scenario import load_scene

        if out.exists():
            shutil.rmtree(out)  # leftovers of an interrupted attempt
        out.mkdir(parents=True)
        if _hooked(CRASH_ENV, task):
            os._exit(1)  # the documented test hook: a real worker crash, its run's folder made
        with _time_limit(task.timeout_s, out / HANG_FILE):
            _test_hangs(task)
            summary = run_to_dir(task.spec.condition.with_kb(load_scene(task.spec.scenario_path)), out, task.settings,
                                 plugins=task.spec.condition.plugin_objects())
        return ok_record(task.spec, summary, task.run_dir)
    except (Exception, RunTimeout) as exc:  # noqa: BLE001 - every failure of a run is data for the sweep
        message = f"{type(exc).__name__}: {exc}".strip()
        try:
            out.mkdir(parents=True, exist_ok=True)
            (out / "error.txt").write_text(traceback.format_exc(), encoding="utf-8")
        except OSError:
            pass
        return failed_record(task.spec, message, task.run_dir, round(time.perf_counter() - start, 3),
                             what_ran=task.settings.what_ran())


@contextmanager
def _time_limit(seconds: float | None, dump: Path) -> Iterator[None]:
    """Raise :class:`RunTimeout` after ``seconds``; end the process ``HANG_GRACE_S`` later if that did not stop it."""
    if seconds is None:
        yield
        return

    message = f"the run took longer than its time limit of {seconds:g} s"
    fired = []

    def expired(signum: int, frame: object) -> None:
        fired.append(True)
        # again soon, in case the exception is swallowed on its way out (an alarm that lands in a
        # __del__ or a library's catch-all would otherwise let the run go on past its limit)
        signal.setitimer(signal.ITIMER_REAL, REARM_S)
        raise RunTimeout(message)

    alarm = threading.current_thread() is threading.main_thread()  # signal handlers live in the main thread
    previous = signal.signal(signal.SIGALRM, expired) if alarm else None
    handle = dump.open("w", encoding="utf-8")
    try:
        faulthandler.dump_traceback_later(seconds + (HANG_GRACE_S if alarm else 0.0), exit=True, file=handle)
        if alarm:
            signal.setitimer(signal.ITIMER_REAL, seconds)
        yield
    finally:
        try:
            if alarm:  # from here on a late alarm is ignored (it fires at the limit, the run is done)
                signal.signal(signal.SIGALRM, signal.SIG_IGN)
        finally:  # also when that alarm came just before the line above: the cleanup still runs
            faulthandler.cancel_dump_traceback_later()
            if alarm:
                signal.setitimer(signal.ITIMER_REAL, 0)
                signal.signal(signal.SIGALRM, previous)
            handle.close()
            dump.unlink(missing_ok=True)  # still alive, so the watchdog did not write it
    if fired:  # the run went past its limit and what the alarm raised never reached here: still a timeout
        raise RunTimeout(message)


def _hooked(name: str, task: RunTask) -> bool:
    pattern = os.environ.get(name)
    return bool(pattern) and fnmatch.fnmatchcase(task.spec.run_id, pattern)


def _test_hangs(task: RunTask) -> None:
    """The documented hang hooks (see the module text)."""
    if _hooked(HANG_NATIVE_ENV, task):
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGALRM})
    if _hooked(HANG_ENV, task) or _hooked(HANG_NATIVE_ENV, task):
        time.sleep(24 * 3600)


def _init_worker(driver_pid: int) -> None:
    """A pool worker ignores Ctrl-C (the driver owns it and ends the workers itself) and dies with its driver.

    A driver killed outright (``kill -9``, the OOM killer) cannot end its workers, and an orphan would sit
    idle, or finish a run nobody records, holding its memory. On Linux the kernel sends the worker
    ``SIGKILL`` when the driver goes (``PR_SET_PDEATHSIG``: no GIL needed, so a run stuck in native code
    ends too); everywhere a daemon thread checks once a second that the driver is still the parent and
    exits the worker if not (this also covers a driver that died before the ``prctl``). The resource
    tracker then exits by itself: it ends when the last holder of its pipe, driver or worker, is gone.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent(signal.SIGKILL)
    threading.Thread(target=_watch_parent, args=(driver_pid,), name="watch-driver", daemon=True).start()


def _die_with_parent(sig: int) -> None:
    """Linux: ask the kernel for ``sig`` when the parent exits; elsewhere, or if that fails, nothing.

    The kernel means the parent *thread*: the one that called ``submit`` and spawned the worker, which
    for :class:`LocalExecutor` is the thread inside ``run``, alive as long as the pool is."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        zero = ctypes.c_ulong(0)
        libc.prctl(_PR_SET_PDEATHSIG, ctypes.c_ulong(sig), zero, zero, zero)  # -1 if refused
    except (OSError, AttributeError):  # no libc or no prctl: the thread still ends the worker
        pass


def _watch_parent(driver_pid: int) -> None:
    """End this worker at once when ``driver_pid`` is no longer its parent (the driver died)."""
    while os.getppid() == driver_pid:
        time.sleep(PARENT_POLL_S)
    os._exit(1)


class LocalExecutor:
    """``jobs`` spawned worker processes on this machine, one run at a time each."""

    def __init__(self, jobs: int) -> None:
        if jobs < 1:
            raise InputError("--jobs", str(jobs), "must be at least 1")
        self.jobs = jobs

    def session(self) -> contextlib.AbstractContextManager[None]:
        return contextlib.nullcontext()  # workers start with the first runs

    def run(self, tasks: Sequence[RunTask], on_record: OnRecord) -> None:
        pending = deque(tasks)
        slots: list[ProcessPoolExecutor | None] = [None] * min(self.jobs, max(1, len(pending)))
        running: dict[Future[dict[str, Any]], tuple[int, RunTask]] = {}
        for name in _THREAD_ENV:  # inherited by the spawned workers, set before they import numpy
            os.environ.setdefault(name, "1")
        probed: list[dict[tuple, None]] = [{} for _ in slots]  # the scoring probes each slot's worker holds, oldest first
        try:
            while pending or running:
                for slot, pool in enumerate(slots):
                    if not pending:
                        break
                    if any(s == slot for s, _ in running.values()):
                        continue
                    task = _take(pending, probed[slot].keys(), set().union(*(p for i, p in enumerate(probed) if i != slot)))
                    _note_probe(probed[slot], probe_key(task))
                    if pool is None:
                        pool = slots[slot] = _new_pool()
                    try:
                        future = pool.submit(execute_run, task)
                    except BrokenProcessPool:  # its worker died between two runs: start a fresh one
                        pool.shutdown(wait=True)
                        pool = slots[slot] = _new_pool()
                        probed[slot] = {probe_key(task): None}  # a fresh worker has cached nothing yet
                        future = pool.submit(execute_run, task)
                    running[future] = (slot, task)
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                for future in done:
                    slot, task = running.pop(future)
                    try:
                        record = future.result()
                    except BrokenProcessPool:
                        record = task.died_record()
                        broken = slots[slot]
                        slots[slot] = None
                        probed[slot] = {}
                        if broken is not None:
                            broken.shutdown(wait=True)
                    except Exception as exc:  # noqa: BLE001 - e.g. a result that cannot be unpickled
                        record = failed_record(task.spec, f"{type(exc).__name__}: {exc}", task.run_dir,
                                               what_ran=task.settings.what_ran())
                    on_record(record)
        except BaseException:
            _stop(slots)
            raise
        for pool in slots:
            if pool is not None:
                pool.shutdown(wait=True)


def probe_key(task: RunTask) -> tuple:
    """What a run's scoring probe is cached by in its worker (``tabletop.closed_loop.probe_truth``)."""
    return task.spec.scenario_path, task.spec.seed, task.settings.probe_trials


PROBES_KEPT = 16
"""Scene-seed probes a worker is counted as holding: ``tabletop.closed_loop`` caches the last 32 probes
it used, and a run with a trainer uses two (the scoring probe and the trainer's probe of physics alone)."""


def _note_probe(held: dict[tuple, None], key: tuple) -> None:
    """Note that a worker uses the probe ``key`` now: the most recent last, the oldest forgotten past
    ``PROBES_KEPT`` (as the worker's least-recently-used caches forget it)."""
    held.pop(key, None)
    held[key] = None
    while len(held) > PROBES_KEPT:
        del held[next(iter(held))]


def _take(pending: deque[RunTask], probed: Collection[tuple], elsewhere: Collection[tuple] = frozenset()) -> RunTask:
    """The next task for a worker: the first pending one whose probe it has cached (a probe costs
    seconds per scene and seed, and the conditions of a sweep share it), else the first whose probe no
    other worker has made or is making (``elsewhere``), else the first pending."""
    for wanted in (lambda key: key in probed, lambda key: key not in elsewhere):
        for i, task in enumerate(pending):
            if wanted(probe_key(task)):
                del pending[i]
                return task
    return pending.popleft()


def _new_pool() -> ProcessPoolExecutor:
    return ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_init_worker, initargs=(os.getpid(),))


def _stop(slots: Sequence[ProcessPoolExecutor | None]) -> None:
    """Ctrl-C or an error in the driver: cancel what is queued and end the workers now."""
    for pool in slots:
        if pool is not None:
            pool.shutdown(wait=False, cancel_futures=True)
    children = multiprocessing.active_children()
    for child in children:
        child.terminate()
    for child in children:
        child.join(timeout=5)
        if child.is_alive():
            child.kill()
            child.join(timeout=5)


class RayExecutor:
    """One Ray task per run (``num_cpus=1``, no retries) on a cluster or a local Ray instance."""

    def __init__(self, jobs: int, address: str | None) -> None:
        if importlib.util.find_spec("ray") is None:  # checked before the sweep writes anything
            raise InputError("--executor", "ray", "needs the optional extra: pip install 'tabletop-asp-rl[ray]'")
        self.jobs = jobs
        self.address = address

    @contextmanager
    def session(self) -> Iterator[None]:
        """Connected to the cluster (or a local Ray instance started) for the sweep, shut down after it
        if it was started here."""
        import ray

        if ray.is_initialized():
            yield
            return
        env = {name: os.environ[name] for name in TEST_HOOKS if name in os.environ}
        options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                                   "configure_logging": False}
        if env:
            options["runtime_env"] = {"env_vars": env}
        # ray.init installs its own SIGTERM handler (sys.exit(15)); keep ours, which ends the sweep
        # as Ctrl-C does (workers cancelled, the resume hint, exit 143)
        term = signal.getsignal(signal.SIGTERM)
        if self.address:
            ray.init(address=self.address, **options)
        else:
            ray.init(num_cpus=self.jobs, **options)
        if threading.current_thread() is threading.main_thread() and term is not None:
            signal.signal(signal.SIGTERM, term)
        try:
            yield
        finally:
            ray.shutdown()

    def run(self, tasks: Sequence[RunTask], on_record: OnRecord) -> None:
        with self.session():  # already entered by a sweep: then this one does nothing
            self._run(tasks, on_record)

    def _run(self, tasks: Sequence[RunTask], on_record: OnRecord) -> None:
        import ray
        from ray.exceptions import RayError, RayTaskError

        remote = ray.remote(num_cpus=1, max_retries=0)(execute_run)
        refs: dict[Any, RunTask] = {}
        try:
            refs = {remote.remote(task): task for task in tasks}
            while refs:
                ready, _ = ray.wait(list(refs), num_returns=1, timeout=None)
                for ref in ready:
                    task = refs.pop(ref)
                    try:
                        record = ray.get(ref)
                    except RayTaskError as exc:
                        record = failed_record(task.spec, f"{type(exc.cause).__name__}: {exc.cause}",
                                               task.run_dir, what_ran=task.settings.what_ran())
                    except RayError:
                        record = task.died_record()
                    on_record(record)
        except BaseException:
            for ref in refs:
                ray.cancel(ref, force=True)
            raise


def make_executor(kind: str, jobs: int, address: str | None) -> Executor:
    if kind not in EXECUTORS:
        raise InputError("--executor", kind, f"must be one of {', '.join(EXECUTORS)}")
    if address and kind != "ray":
        raise InputError("--address", address, "only with --executor ray")
    if jobs < 1:
        raise InputError("--jobs", str(jobs), "must be at least 1")
    return LocalExecutor(jobs) if kind == "local" else RayExecutor(jobs, address)
