"""The local executor hands a worker the runs whose scoring probe it has already cached; a sweep starts with its largest scenes."""

from __future__ import annotations

from collections import deque
from types import SimpleNamespace

from tabletop.bench.executors import _take, probe_key


def task(scenario: str, seed: int, name: str):
    spec = SimpleNamespace(scenario_path=scenario, seed=seed, name=name)
    return SimpleNamespace(spec=spec, settings=SimpleNamespace(probe_trials=2))


def test_a_worker_takes_the_first_run_whose_probe_it_has():
    a0, b0, a1 = task("a.toml", 0, "a0"), task("b.toml", 0, "b0"), task("a.toml", 1, "a1")
    pending = deque([a0, b0, a1])
    assert _take(pending, {probe_key(a1)}) is a1 and list(pending) == [a0, b0]
    assert _take(pending, {("c.toml", 0, 2)}) is a0 and list(pending) == [b0]  # none cached: the first
    assert _take(pending, set()) is b0 and not pending


def test_a_worker_without_a_cached_probe_avoids_the_probes_another_worker_holds():
    a0, a0b, b0, a1 = task("a.toml", 0, "a0"), task("a.toml", 0, "a0b"), task("b.toml", 0, "b0"), task("a.toml", 1, "a1")
    pending = deque([a0, a0b, b0, a1])
    other = {probe_key(a0)}  # the other worker probes a.toml seed 0 now
    assert _take(pending, set(), other) is b0 and list(pending) == [a0, a0b, a1]
    assert _take(pending, {probe_key(b0)}, other | {probe_key(a1)}) is a0  # every probe held elsewhere: the first
    assert _take(pending, {probe_key(b0)}, other) is a1


def test_a_sweep_starts_with_the_largest_scenes_in_the_suite_order_among_equals():
    from tabletop.bench.runner import largest_first

    specs = [SimpleNamespace(scenario_path=p, name=n) for p, n in
             (("three.toml", "a"), ("six.toml", "b"), ("three.toml", "c"), ("ten.toml", "d"), ("six.toml", "e"))]
    sizes = {"three.toml": 3, "six.toml": 6, "ten.toml": 10}
    assert [s.name for s in largest_first(specs, sizes)] == ["d", "b", "e", "a", "c"]


def test_a_worker_is_counted_as_holding_only_the_probes_its_caches_keep():
    from tabletop.bench.executors import PROBES_KEPT, _note_probe

    held: dict = {}
    for seed in range(PROBES_KEPT + 3):
        _note_probe(held, ("a.toml", seed, 2))
        _note_probe(held, ("a.toml", 0, 2))  # used again: the most recent, never forgotten
    assert len(held) == PROBES_KEPT and ("a.toml", 0, 2) in held
    assert ("a.toml", 1, 2) not in held and ("a.toml", PROBES_KEPT + 2, 2) in held
