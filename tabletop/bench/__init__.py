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

from tabletop.shims import forward

# the names of the module ``tabletop/bench.py`` of earlier releases, from ``tabletop.bench.runner``
__getattr__ = forward(__name__, "tabletop.bench.runner", ("runner", "executors", "suite", "results", "report"))
