"""The benchmark runner (``tabletop bench``): suites, the sweep pool, results and the report.

* ``runner``: ``bench(BenchOptions)`` / ``run_bench``: a suite's runs, in parallel, resumable, reported;
* ``suite``: suite files (TOML) -> ``Suite`` -> one ``RunSpec`` per run;
* ``executors``: where the runs execute (a local pool of spawned processes, or Ray);
* ``results``: ``results.jsonl`` (the sweep's source of truth) and ``results.parquet``;
* ``report``: ``summary.md`` and ``plots/*.png``.

``from tabletop.bench import run_bench`` (the module ``tabletop/bench.py`` of earlier releases) still
works; the names load on first use, so importing a submodule stays cheap.
"""

from __future__ import annotations

from typing import Any

_RUNNER = ("BenchOptions", "BenchOutcome", "bench", "run_bench")


def __getattr__(name: str) -> Any:
    if name in _RUNNER:
        import importlib

        return getattr(importlib.import_module("tabletop.bench.runner"), name)
    raise AttributeError(f"module 'tabletop.bench' has no attribute {name!r}")
