"""The short Python surface of CONTRACT section 7: ``tabletop.run`` and ``tabletop.load``.

    import tabletop
    scene = tabletop.load("seed-triangle")                 # a bundled name or a scenario file
    result = tabletop.run(scene, seed=1, trainer="noisy", combiner="policy-shaping")
    result.summary["rule_f1"], result.learned_rules

``run`` takes the ``RunOptions`` fields as keywords (``tabletop.settings``); without ``out`` it runs
in-process and writes nothing (no recording either), with ``out`` it writes the files of
``tabletop run`` into that folder. Pieces of your own are scored as the bundled ones are
(``tabletop.plugins``), and rules known from the start go in as ``kb=``:

    result = tabletop.run("seed-triangle", kb="rules.lp", combiner=MyCombiner(),
                          trainer=lambda blocks: MyTrainer(blocks))

For more control, ``tabletop.closed_loop.run_scene`` takes a ``RunOptions`` or resolved
``RunSettings``, ``plugins=`` and a telemetry of your own.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from pathlib import Path

    from tabletop.closed_loop import RunResult
    from tabletop.scenario import Scene


def load(scenario: str | os.PathLike[str] | Scene) -> Scene:
    """The scene of a bundled scenario name or a scenario file (``InputError`` when it is bad)."""
    from tabletop.scenario import Scene, load_scene, resolve_scene_path

    if isinstance(scenario, Scene):
        return scenario
    return load_scene(resolve_scene_path(os.fspath(scenario)))


def run(scenario: str | os.PathLike[str] | Scene, *, out: str | os.PathLike[str] | None = None,
        kb: Any = None, **options: Any) -> RunResult:
    """Run the closed loop on a scenario; ``result.summary`` is the ``summary.json`` content.

    ``options``: any ``RunOptions`` field (``seed``, ``trainer``, ``combiner``, ``physics``, ``learn``,
    ``learner``, ``rule_source``, ``rule_language``, ``physics_budget``, ``success_rates``,
    ``probe_trials``, ``learning_params``, ``trainer_params``, ``combiner_params``, ``rerun``); the three
    ``*_params`` are tables, dicts of name to value (anything else is an ``InputError`` naming the
    keyword: ``tabletop.run.learning_params: [1]: must be a table ...``). ``rerun``
    defaults to ``save`` with ``out`` and ``off`` without. ``trainer``, ``combiner`` and ``learner`` may
    also be objects of your own (``tabletop.plugins``: a function of the blocks returning a trainer, a
    ``feedback.Combiner``, a learning function), scored as the named ones are. ``kb``: rules known from
    the start besides the scenario's (a rule file, rule text, a ``Rule`` or a list of them, as
    ``gymnasium.make``'s ``kb=``); physics may revise them as it does the scenario's. ``out`` is
    judged as ``tabletop run --out`` is, before the run: an empty one, an existing file or a folder
    that cannot be made or written raises ``InputError`` naming ``tabletop.run.out``.
    """
    from tabletop.closed_loop import run_scene, write_run
    from tabletop.kb_mask import read_kb
    from tabletop.plugins import split
    from tabletop.settings import RunOptions, resolve

    scene = load(scenario).with_known_rules(*read_kb(kb))
    options, plugins = split(dict(options))
    options.setdefault("rerun", "save" if out is not None else "off")
    options.setdefault("source", "tabletop.run")  # errors name the keyword (tabletop.run.seed), not a flag
    try:
        choices = RunOptions(**options)
    except TypeError as exc:  # an unknown keyword: say which ones there are
        from dataclasses import fields

        known = ", ".join(f.name for f in fields(RunOptions) if f.name != "source")
        raise TypeError(f"{exc}; tabletop.run takes: out, kb, {known}") from None
    folder = None if out is None else _out(out)  # as --out: before the run (out="" wrote into the current folder)
    settings = resolve(scene, choices, combiner=plugins.combiner, trainer=plugins.trainer)
    if settings.unheard is not None:  # as the command line warns: a named trainer nobody hears
        import warnings

        warnings.warn(f"{settings.unheard} takes no part: the combiner ignores feedback (choose one that "
                      f"uses it, e.g. combiner='policy-shaping')", UserWarning, stacklevel=2)
    if folder is None:
        return run_scene(scene, settings, plugins=plugins)
    return write_run(scene, folder, settings, plugins=plugins)


def _out(out: str | os.PathLike[str]) -> Path:
    """``out`` judged as ``tabletop run --out`` judges its folder (``tabletop.out_folder.check_out``:
    not empty, names the file system takes, a folder or one that can be made, writable), the error
    naming ``tabletop.run.out``."""
    from tabletop.out_folder import check_out

    path = os.fspath(out) if isinstance(out, (str, os.PathLike)) else None
    if not isinstance(path, str):
        raise TypeError(f"tabletop.run.out: a folder's path (a str or os.PathLike), not {type(out).__name__}")
    return check_out(path, source="tabletop.run.out", here="out='.'")
