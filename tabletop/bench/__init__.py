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

_SUBMODULES = ("runner", "executors", "suite", "results", "report")


def __getattr__(name: str) -> Any:
    """The names of the runner module (``bench``, ``run_bench``, ``BenchOptions``...), as the module
    ``tabletop/bench.py`` of earlier releases had them."""
    import importlib

    if name in _SUBMODULES:  # `from package import submodule` asks here first
        return importlib.import_module(f"{__name__}.{name}")
    runner = importlib.import_module("tabletop.bench.runner")
    if not name.startswith("__") and hasattr(runner, name):
        return getattr(runner, name)
    raise AttributeError(f"module 'tabletop.bench' has no attribute {name!r}")
