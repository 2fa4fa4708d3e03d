"""The ground truth for rule scoring (CONTRACT section 6): which puts physics really forbids.

For every ordered pair of attribute combinations of the scenario's ``[space]``
(moved x, target y; the same combination twice included), x and y stand on the
table and ``put(x,y)`` is executed in MuJoCo ``trials`` times, enforcing the
scenario's hidden rules as the simulator always does. Each trial starts from a
fresh layout with its own placement jitter (``PROBE_JITTER`` metres, or the
scenario's ``[physics] jitter`` when that is larger) and release spin and, under the
scenario's ``friction_variation`` / ``mass_variation``, its own friction and mass of
the blocks; all seeded from ``seed``.

* ``success_rate``: the fraction of trials that left x on y;
* ``forbidden``: a majority of the trials failed (``success_rate < 0.5``); a cell whose
  trials tie (as many held as failed) gets one trial more, which decides it (``trials`` odd).

Speed:

* colour never changes the physics (it is cosmetic in MuJoCo and only matters
  through hidden rules), so cells that share the shapes and sizes of x and y and
  the hidden rules' verdict share one set of trials; the verdicts of all cells
  come from one clingo solve (``kb.cells.forbidden_pairs``);
* one model per *moved* geometry holds x and one target block of every geometry
  of the space: for each pair the other targets are parked on the floor far from
  the table (asleep, outside the experiment), so a put sees exactly x, y and the
  table. The model is compiled once and reset between trials.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from kb.files import atomic_write_json, output_folder
from kb.types import Action, Block, Goal, State
from tabletop.scenario import Scene
from tabletop.sim.params import PROBE_JITTER, physics_params

TRUTH_FILE = "truth.json"


@dataclass(frozen=True)
class _Physics:
    """What decides a probe cell's physics: the two geometries and the hidden-rule verdict."""

    moved: tuple[str, str]    # shape, size
    target: tuple[str, str]
    forbidden_by_rules: bool


def _hidden_verdicts(scene: Scene, combos: list[dict[str, str]]) -> set[tuple[int, int]]:
    """The (moved, target) index pairs whose put the hidden rules forbid (x, y on the table)."""
    if not scene.hidden_rules:
        return set()
    from kb.cells import forbidden_pairs
    return forbidden_pairs(scene.hidden_rules, combos)


def _bench_scene(scene: Scene, moved: tuple[str, str], targets: list[tuple[str, str]]) -> Scene:
    """x with the moved geometry and one target ``y<k>`` per geometry, all on the table."""
    blocks = (Block("x", "red", *moved), *(Block(f"y{k}", "blue", *g) for k, g in enumerate(targets)))
    names = [b.name for b in blocks]
    return Scene(name=f"{scene.name}-probe", blocks=blocks, initial=State.all_on_table(names),
                 goal=Goal("on", relations=(("x", "y0"),)), space=scene.space, source=scene.source)


def probe(scene: Scene, *, trials: int = 3, seed: int = 0, refine: int = 0) -> dict:
    """The truth table ``{"cells": [...]}`` of CONTRACT section 4 (plus run figures).

    With ``refine`` above ``trials``, a cell whose put neither always nor never succeeded in its
    ``trials`` gets more, ``refine`` in all (its ``trials`` field says so): the uncertain cells,
    the only ones calibration (CONTRACT 6d) reads, are then measured finely at the cost of a few
    cells' trials, not of every cell's. A cell whose trials tie then gets one trial more."""
    from tabletop.sim.simulator import Simulator

    if trials < 1:
        raise ValueError(f"trials must be >= 1, got {trials}")
    if refine < 0:
        raise ValueError(f"refine must be >= 0, got {refine}")
    started = time.perf_counter()
    settings = physics_params(scene.params.get("physics"), scene.source)  # the run's physics
    jitter = max(PROBE_JITTER, settings.jitter)  # at least the probe's own
    combos = scene.space.combinations()
    verdicts = _hidden_verdicts(scene, combos)
    geometries = sorted({(c["shape"], c["size"]) for c in combos})
    needed: dict[_Physics, None] = {}
    cell_physics = []
    for a, moved in enumerate(combos):
        for b, target in enumerate(combos):
            physics = _Physics((moved["shape"], moved["size"]), (target["shape"], target["size"]),
                               (a, b) in verdicts)
            needed.setdefault(physics)
            cell_physics.append((moved, target, physics))

    results: dict[_Physics, tuple[int, int]] = {}  # successes, trials
    for moved in geometries:
        wanted = [p for p in needed if p.moved == moved]
        if not wanted:
            continue
        sim = Simulator(_bench_scene(scene, moved, geometries), seed=seed, jitter=jitter,
                        settle_cap_s=settings.settle_cap_s, early_settle=settings.early_settle,
                        friction_variation=settings.friction_variation, mass_variation=settings.mass_variation)
        for physics in wanted:
            results[physics] = (_successes(sim, geometries, physics, trials), trials)
        for physics in wanted:  # then the uncertain ones again, in the same order and stream
            successes, n = results[physics]
            if refine > n and 0 < successes < n:
                results[physics] = (successes + _successes(sim, geometries, physics, refine - n), refine)
        for physics in wanted:  # last, a tie gets the trial that decides it
            successes, n = results[physics]
            if 2 * successes == n:
                results[physics] = (successes + _successes(sim, geometries, physics, 1), n + 1)

    cells = []
    for moved, target, physics in cell_physics:
        successes, n = results[physics]
        rate = successes / n
        cells.append({"moved": dict(moved), "target": dict(target), "forbidden": rate < 0.5,
                      "success_rate": rate, "trials": n})
    return {"cells": cells, "seed": seed, "jitter": jitter,
            "physics_trials": sum(n for _, n in results.values()),
            "wall_time_s": round(time.perf_counter() - started, 3)}


def _successes(sim, geometries: list[tuple[str, str]], physics: _Physics, n: int) -> int:
    """How many of ``n`` trials of the physics' put leave x on its target (the other targets parked)."""
    y = f"y{geometries.index(physics.target)}"
    parked = [name for name in sim.scene.block_names if name not in ("x", y)]
    successes = 0
    for _ in range(n):
        sim.reset(home=["x", y], parked=parked)
        outcome = sim.execute_as_if(Action("x", y), forbidden=physics.forbidden_by_rules)
        successes += outcome.state_after.location("x") == y
    return successes


def probe_to_dir(scene: Scene, out: Path, *, trials: int = 3, seed: int = 0, transitions: bool = True) -> dict:
    """``probe`` and write ``out/truth.json`` atomically (temporary file, then rename): a failed write
    leaves no file, and the folder is removed again when this call made it (``kb.files.output_folder``).
    With ``transitions``, the file also holds the transition truth of CONTRACT 6b under
    ``"transitions"`` (``tabletop.transition_probe.probe_transitions``, same trials and seed)."""
    with output_folder(Path(out), (TRUTH_FILE,)) as folder:  # first: a busy folder is refused before the physics
        truth = probe(scene, trials=trials, seed=seed)
        if transitions:
            from tabletop.transition_probe import probe_transitions

            truth["transitions"] = probe_transitions(scene, trials=trials, seed=seed)
        atomic_write_json(folder / TRUTH_FILE, truth)
    return truth
