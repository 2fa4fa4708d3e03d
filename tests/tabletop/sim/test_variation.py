"""Stochastic physics (issue 16): ``[physics] friction_variation`` / ``mass_variation``, drawn per reset.

Seeded (the same seed gives the same factors and poses), checked like the other ``[physics]`` keys
(one ``error:`` line naming the file and the key, exit 2), and at 0 nothing changes: no draw from
the generator, the model as compiled.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from kb.errors import InputError
from kb.types import Action, Block, Goal, State
from tabletop import cli
from tabletop.probe import probe
from tabletop.scenario import Scene, Space, bundled_scenarios, load_scene
from tabletop.sim.params import MAX_VARIATION, physics_params
from tabletop.sim.simulator import Simulator

SCENARIO = """name = "t"
[[block]]
name = "b1"
color = "red"
shape = "square"
[[block]]
name = "b2"
color = "blue"
shape = "cylinder"
size = "small"
[goal]
stack_all = true
"""


def pair_scene(physics: dict | None = None) -> Scene:
    """A large square x and a small cylinder y on the table (the uncertain put of noisy-towers)."""
    blocks = (Block("x", "red", "square", "large"), Block("y", "blue", "cylinder", "small"))
    return Scene(name="pair", blocks=blocks, initial=State.all_on_table(["x", "y"]),
                 goal=Goal("on", relations=(("x", "y"),)),
                 params={"physics": physics} if physics is not None else {})


# -- the [physics] table -------------------------------------------------------------------------
def test_defaults_are_zero():
    params = physics_params(None)
    assert params.friction_variation == 0.0 and params.mass_variation == 0.0
    params = physics_params({"friction_variation": 0.3, "mass_variation": 0})
    assert params.friction_variation == 0.3 and params.mass_variation == 0.0


@pytest.mark.parametrize("key", ["friction_variation", "mass_variation"])
@pytest.mark.parametrize("value", [-0.1, MAX_VARIATION + 0.01, 1, True, "0.2", float("nan")])
def test_bad_variation_is_refused_naming_the_key(key, value):
    with pytest.raises(InputError) as error:
        physics_params({key: value}, "s.toml")
    text = str(error.value)
    assert text.startswith(f"s.toml: physics.{key}") and "\n" not in text, text


@pytest.mark.parametrize("line", ["friction_variation = 1.5", "mass_variation = -0.2",
                                  'friction_variation = "lots"'])
def test_bad_variation_exits_2_with_one_line(line, tmp_path, monkeypatch, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(SCENARIO + f"[physics]\n{line}\n")
    out = tmp_path / "out"
    monkeypatch.setattr(sys, "argv", ["tabletop", "execute", str(path), "--actions", "put(b1,b2)",
                                      "--out", str(out)])
    with pytest.raises(SystemExit) as exit_info:
        cli.main()
    err = capsys.readouterr().err.strip().splitlines()
    key = line.split(" = ")[0]
    assert exit_info.value.code == 2
    assert len(err) == 1 and err[0].startswith(f"error: {path}: physics.{key}"), err
    assert not out.exists()


# -- the simulator --------------------------------------------------------------------------------
@pytest.mark.physics
def test_zero_variation_draws_nothing_and_keeps_the_model():
    """All blocks on the table: a reset draws no release spin, so without variation the generator
    is exactly where ``default_rng(seed)`` starts; friction, mass and priority are as compiled."""
    plain = Simulator(pair_scene(), seed=5)
    zeros = Simulator(pair_scene({"friction_variation": 0, "mass_variation": 0.0}), seed=5)
    fresh = np.random.default_rng(5).bit_generator.state
    for sim in (plain, zeros):
        assert sim.factors is None
        assert sim.task.rng.bit_generator.state == fresh
    geoms, bodies = plain.task.index.geom, plain.task.index.body
    compiled = Simulator(pair_scene(), seed=0, friction_variation=0.5, mass_variation=0.5)  # a varied copy...
    compiled.reset()
    for sim in (plain, zeros):  # ...leaves the others as compiled
        model = sim.physics.model.ptr
        assert np.all(model.geom_priority[geoms] == 0)
        assert np.array_equal(model.geom_friction[geoms], [[1.0, 0.005, 0.0001], [0.9, 0.005, 0.0005]])
        assert np.array_equal(model.body_mass[bodies], plain.physics.model.ptr.body_mass[bodies])
    a, b = plain.execute(Action("x", "y")), zeros.execute(Action("x", "y"))
    assert a.poses == b.poses and a.physics_steps == b.physics_steps


@pytest.mark.physics
def test_variation_is_seeded_and_drawn_per_reset():
    def run(seed: int):
        sim = Simulator(pair_scene(), seed=seed, jitter=0.01, friction_variation=0.5, mass_variation=0.5)
        draws, outcomes = [sim.factors], []
        for _ in range(2):
            outcomes.append(sim.execute(Action("x", "y")).poses)
            sim.reset()
            draws.append(sim.factors)
        return sim, draws, outcomes

    sim, draws, outcomes = run(3)
    _, again, outcomes_again = run(3)
    _, other, _ = run(4)
    assert draws == again and outcomes == outcomes_again  # same seed, same results
    assert draws[0] != draws[1] != draws[2]  # anew at every reset
    assert draws[0] != other[0]
    last = draws[-1]
    for factors in (last.friction, last.mass):
        assert all(0.5 <= f <= 1.5 for f in factors)
    model, index = sim.physics.model.ptr, sim.task.index
    base = Simulator(pair_scene(), seed=3).physics.model.ptr
    assert np.allclose(model.geom_friction[index.geom, 0], base.geom_friction[index.geom, 0] * last.friction)
    assert np.allclose(model.body_mass[index.body], base.body_mass[index.body] * last.mass)
    assert np.allclose(model.body_inertia[index.body],
                       base.body_inertia[index.body] * np.array(last.mass)[:, None])
    assert np.all(model.geom_priority[index.geom] == 1)


@pytest.mark.physics
def test_the_scene_table_is_the_default_and_arguments_win():
    scene = pair_scene({"friction_variation": 0.2, "mass_variation": 0.1})
    sim = Simulator(scene, seed=0)
    assert (sim.variation.friction, sim.variation.mass) == (0.2, 0.1)
    assert Simulator(scene, seed=0, friction_variation=0.0, mass_variation=0.0).factors is None


@pytest.mark.physics
def test_probe_trials_vary_with_the_scenario():
    """The cell probe takes the scenario's variation and jitter: the noisy put of noisy-towers
    (a large square onto a small cylinder, always a success without variation) fails sometimes."""
    scene = Scene(name="p", blocks=(Block("b1", "red", "square", "large"),), initial=State.all_on_table(["b1"]),
                  goal=Goal("stack_all"), space=Space(("red",), ("square", "cylinder"), ("small", "large")),
                  params={"physics": {"jitter": 0.01, "friction_variation": 0.5, "mass_variation": 0.5}})
    truth = probe(scene, trials=4, seed=0)
    rates = {(c["moved"]["shape"], c["moved"]["size"], c["target"]["shape"], c["target"]["size"]): c["success_rate"]
             for c in truth["cells"]}
    assert truth["jitter"] == 0.01
    assert 0.0 < rates["square", "large", "cylinder", "small"] < 1.0
    assert rates["cylinder", "small", "square", "large"] == 1.0


def test_noisy_towers_is_bundled_with_its_physics():
    scene = load_scene(bundled_scenarios()["noisy-towers"])
    params = physics_params(scene.params.get("physics"), scene.source)
    assert params.friction_variation > 0 and params.mass_variation > 0 and params.jitter > 0
    assert {"square", "cylinder", "triangle"} <= set(scene.space.shapes)
