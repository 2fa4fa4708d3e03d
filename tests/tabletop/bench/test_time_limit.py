"""The per-run time limit of the bench workers (``tabletop.bench.executors._time_limit``), in process."""

from __future__ import annotations

import signal
import time

import pytest

from tabletop.bench.executors import RunTimeout, _time_limit


def test_the_limit_raises_in_the_run_and_leaves_nothing_behind(tmp_path):
    before = signal.getsignal(signal.SIGALRM)
    with pytest.raises(RunTimeout, match="time limit of 0.05 s"), _time_limit(0.05, tmp_path / "hang.txt"):
        time.sleep(5)
    assert signal.getsignal(signal.SIGALRM) is before and not (tmp_path / "hang.txt").exists()


def test_an_alarm_swallowed_on_its_way_out_fires_again(tmp_path):
    """Code that catches everything (a ``__del__``, a library's catch-all) must not let a run go on."""
    swallowed = []
    with pytest.raises(RunTimeout, match="time limit of 0.05 s"), _time_limit(0.05, tmp_path / "hang.txt"):
        try:
            time.sleep(5)
        except BaseException:  # noqa: BLE001 - the swallowing code under test
            swallowed.append(time.perf_counter())
        time.sleep(5)
    assert len(swallowed) == 1


def test_the_run_s_own_cleanup_gets_its_time_as_the_timeout_unwinds_it(tmp_path):
    cleaned = []
    with pytest.raises(RunTimeout), _time_limit(0.05, tmp_path / "hang.txt"):
        try:
            time.sleep(5)
        finally:  # a recording's close, a folder's tidying: well under REARM_S
            for step in range(6):
                time.sleep(0.05)
                cleaned.append(step)
    assert cleaned == list(range(6))


def test_a_run_that_ends_after_its_limit_fails_even_when_the_alarm_was_swallowed(tmp_path):
    before = signal.getsignal(signal.SIGALRM)
    with pytest.raises(RunTimeout, match="time limit of 0.05 s"), _time_limit(0.05, tmp_path / "hang.txt"):
        try:
            time.sleep(5)
        except BaseException:  # noqa: BLE001, S110 - swallowed, and the run ends at once
            pass
    assert signal.getsignal(signal.SIGALRM) is before and signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    assert not (tmp_path / "hang.txt").exists()


# an alarm that lands inside signal.signal's own wrapper is reported by Python as "ignored": harmless here
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_an_alarm_at_the_very_end_of_a_run_cannot_skip_the_cleanup(tmp_path):
    """Limits of a few microseconds make the alarm land anywhere, the cleanup included."""
    before = signal.getsignal(signal.SIGALRM)
    for i in range(3000):
        dump = tmp_path / f"hang{i}.txt"
        try:
            with _time_limit(1e-6 * (i % 50 + 1), dump):
                pass
        except RunTimeout:
            pass
        assert signal.getsignal(signal.SIGALRM) is before, i
        assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0), i
        assert not dump.exists(), i
