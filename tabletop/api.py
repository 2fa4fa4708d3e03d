"""The short Python surface of CONTRACT section 7: ``tabletop.run`` and ``tabletop.load``.

    import tabletop
    scene = tabletop.load("seed-triangle")                 # a bundled name or a scenario file
    result = tabletop.run(scene, seed=1, trainer="noisy", combiner="policy-shaping")
    result.summary["rule_f1"], result.learned_rules

``run`` takes the ``RunOptions`` fields as keywords (``tabletop.settings``); without ``out`` it runs
in-process and writes nothing (no recording either), with ``out`` it writes the files of
``tabletop run`` into that folder. For more control, ``tabletop.closed_loop.run_scene`` takes a
``RunOptions`` or resolved ``RunSettings`` and a telemetry of your own.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from tabletop.closed_loop import RunResult
    from tabletop.scenario import Scene


def load(scenario: str | os.PathLike[str] | Scene) -> Scene:
    """The scene of a bundled scenario name or a scenario file (``InputError`` when it is bad)."""
    from tabletop.scenario import Scene, load_scene, resolve_scene_path

    if isinstance(scenario, Scene):
        return scenario
    return load_scene(resolve_scene_path(os.fspath(scenario)))


def run(scenario: str | os.PathLike[str] | Scene, *, out: str | os.PathLike[str] | None = None,
        **options: Any) -> RunResult:
    """Run the closed loop on a scenario; ``result.summary`` is the ``summary.json`` content.

    ``options``: any ``RunOptions`` field (``seed``, ``trainer``, ``combiner``, ``physics``, ``learn``,
    ``learner``, ``physics_budget``, ``probe_trials``, ``learning_params``, ``trainer_params``,
    ``combiner_params``, ``rerun``). ``rerun`` defaults to ``save`` with ``out`` and ``off`` without.
    """
    from tabletop.closed_loop import run_scene, write_run
    from tabletop.settings import RunOptions, resolve

    scene = load(scenario)
    options.setdefault("rerun", "save" if out is not None else "off")
    try:
        choices = RunOptions(**options)
    except TypeError as exc:  # an unknown keyword: say which ones there are
        from dataclasses import fields

        known = ", ".join(f.name for f in fields(RunOptions) if f.name != "source")
        raise TypeError(f"{exc}; tabletop.run takes: {known}") from None
    settings = resolve(scene, choices)
    if out is None:
        return run_scene(scene, settings)
    from pathlib import Path

    return write_run(scene, Path(out), settings)
