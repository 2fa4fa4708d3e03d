"""The probe: the truly forbidden cells of a scenario's [space], found in physics."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tabletop.probe import probe, probe_to_dir
from tabletop.scenario import load_scene, resolve_scene_path

pytestmark = pytest.mark.physics

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def seed_truth() -> dict:
    return probe(load_scene(resolve_scene_path("seed-triangle")), trials=3, seed=0)


def test_probe_forbids_exactly_the_triangle_targets(seed_truth):
    cells = seed_truth["cells"]
    assert len(cells) == 36  # (2 colours x 3 shapes)^2 ordered pairs
    for cell in cells:
        assert cell["forbidden"] is (cell["target"]["shape"] == "triangle"), cell
        assert cell["trials"] == 3
        assert cell["success_rate"] == (0.0 if cell["forbidden"] else 1.0)
    assert seed_truth["physics_trials"] == 9 * 3  # colour shares physics: 3 shapes x 3 shapes


def test_probe_enforces_hidden_rules():
    truth = probe(load_scene(DATA / "hidden-blue.toml"), trials=2, seed=1)
    assert len(truth["cells"]) == 4
    for cell in truth["cells"]:
        assert cell["forbidden"] is (cell["target"]["color"] == "blue"), cell


def test_probe_to_dir_writes_the_contract_fields(tmp_path):
    scene = load_scene(DATA / "hidden-blue.toml")
    truth = probe_to_dir(scene, tmp_path / "out", trials=1)
    written = json.loads((tmp_path / "out" / "truth.json").read_text())
    assert written["cells"] == truth["cells"]
    cell = written["cells"][0]
    assert set(cell) == {"moved", "target", "forbidden", "success_rate", "trials"}
    assert set(cell["moved"]) == set(cell["target"]) == {"color", "shape", "size"}
    assert [p.name for p in (tmp_path / "out").iterdir()] == ["truth.json"]
    with pytest.raises(ValueError):
        probe(scene, trials=0)


def _noisy_pairs():
    from dataclasses import replace

    from tabletop.scenario import Space

    noisy = load_scene(resolve_scene_path("noisy-towers"))  # a large square slides off a small cylinder
    return replace(noisy, space=Space(("red",), ("square", "cylinder"), ("small", "large")))


def test_refine_tries_the_uncertain_cells_again_and_leaves_the_others_as_they_were():
    scene = _noisy_pairs()
    plain = probe(scene, trials=4, seed=3)
    refined = probe(scene, trials=4, seed=3, refine=12)
    uncertain = 0
    for before, after in zip(plain["cells"], refined["cells"]):
        assert (before["moved"], before["target"]) == (after["moved"], after["target"])
        if 0 < before["success_rate"] < 1:
            uncertain += 1
            assert after["trials"] in (12, 13)  # 13: a tie at 12 got its deciding trial
            assert round(after["success_rate"] * after["trials"]) == after["success_rate"] * after["trials"]
        else:  # the first pass is the unrefined probe's, trial for trial
            assert after == before
    assert uncertain and refined["physics_trials"] > plain["physics_trials"]
    assert probe(scene, trials=4, seed=3, refine=4)["cells"] == plain["cells"]  # no more than trials: as before
    with pytest.raises(ValueError):
        probe(scene, trials=2, refine=-1)


def test_a_tie_gets_the_trial_that_decides_it():
    scene = _noisy_pairs()
    truth = probe(scene, trials=2, seed=0)  # seed 0: the large square held once on the small cylinder in two
    tied = [c for c in truth["cells"] if c["trials"] == 3]
    assert tied and all(0 < c["success_rate"] < 1 and c["forbidden"] is (c["success_rate"] < 0.5) for c in tied)
    assert all(2 * round(c["success_rate"] * c["trials"]) != c["trials"] for c in truth["cells"])
    assert truth["physics_trials"] == 2 * 16 + len({(c["moved"]["shape"], c["moved"]["size"], c["target"]["shape"],
                                                     c["target"]["size"]) for c in tied})
