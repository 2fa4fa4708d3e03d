"""The transition probe and scoring over transitions (CONTRACT 6b) and outcome accuracy (6c)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from kb.types import TABLE, Action, Rule, State
from tabletop.probe import probe_to_dir
from tabletop.scenario import load_scene, resolve_scene_path
from tabletop.transition_probe import all_states, probe_transitions, sample_states, score_transitions
from tabletop.truth import score_rules

DATA = Path(__file__).parent / "data"
TRIANGLE = Rule("-occurs(put(X,Y),I) :- block(X), block_shape(Y,triangle), step(I).")
OFF_TRIANGLE = Rule("holds(on(X,table),I+1) :- occurs(put(X,Y),I), block_shape(Y,triangle), step(I).",
                    origin="learned")
NEVER = Rule("holds(on(X,table),I+1) :- occurs(put(X,Y),I), block_shape(Y,ball), step(I).", origin="learned")


def _state(atoms: list[str]) -> State:
    return State(tuple(tuple(a[3:-1].split(",")) for a in atoms))


def test_every_state_up_to_five_blocks_and_a_sample_beyond():
    assert [len(list(all_states([f"b{i}" for i in range(n)]))) for n in range(1, 6)] == [1, 3, 13, 73, 501]
    assert len(set(all_states(["a", "b", "c", "d"]))) == 73
    names = [f"b{i}" for i in range(10)]
    states = sample_states(names, 50, np.random.default_rng(3))
    assert len(states) == len(set(states)) == 50
    assert all(sorted(s.blocks) == sorted(names) and len(s.towers()) >= 2 for s in states)
    assert sample_states(names, 50, np.random.default_rng(3)) == states  # seeded


@pytest.mark.physics
def test_a_scene_of_up_to_five_blocks_has_every_state_of_every_block_set_probed():
    """CONTRACT 6b. The caps once skipped 49 of stability's 77 states: its sizes need a model per
    block set, and only three were built."""
    from tabletop.transition_probe import MAX_MODELS, truth_block_sets

    truth = probe_transitions(load_scene(resolve_scene_path("stability")), trials=1, seed=0)
    expected = sum(len([s for s in all_states([b.name for b in blocks]) if len(s.towers()) > 1])
                   for blocks in truth_block_sets(truth))
    assert truth["states_skipped"] == 0 and truth["states"] + truth["states_dropped"] == expected
    assert truth["models"] > MAX_MODELS
    assert len({(r["blocks"], tuple(r["state"])) for r in truth["rows"]}) == truth["states"]


@pytest.mark.physics
class TestTwoHigh:
    """Towers at most two high, a hidden rule that reads the state: invisible to the cells."""

    @pytest.fixture(scope="class")
    def scene(self):
        return load_scene(DATA / "two-high.toml")

    @pytest.fixture(scope="class")
    def truth(self, scene) -> dict:
        return probe_transitions(scene, trials=2, seed=0)

    def test_a_put_onto_a_block_on_a_block_is_forbidden(self, truth):
        rows = truth["rows"]
        assert len(rows) > 50 and truth["states_dropped"] == 0
        seen = {True: 0, False: 0}
        for row in rows:
            state, action = _state(row["state"]), Action.parse(row["action"])
            on_a_block = state.location(action.target) != TABLE
            assert row["forbidden"] is on_a_block, row
            assert row["success_rate"] == (0.0 if on_a_block else 1.0)
            # a forbidden put leaves the block on the table, an allowed one where it was put
            expected = dict(state.as_dict(), **{action.block: TABLE if on_a_block else action.target})
            assert _state(row["outcome"]) == State.from_mapping(expected), row
            seen[on_a_block] += 1
        assert seen[True] > 10 and seen[False] > 10
        # colour does not change the physics: two keys (onto one cube, onto two), two trials each
        assert truth["keys"] == 2 and truth["physics_trials"] == 4

    def test_the_hidden_rule_scores_one_and_no_rules_recall_zero(self, scene, truth):
        hidden = list(scene.hidden_rules)
        assert score_transitions(hidden, truth) == {"transition_precision": 1.0, "transition_recall": 1.0,
                                                    "transition_f1": 1.0, "outcome_accuracy": None}
        empty = score_transitions([], truth)
        assert empty["transition_recall"] == 0.0 and empty["transition_f1"] == 0.0
        assert empty["transition_precision"] == 1.0  # nothing predicted
        # the cells, all on the table, cannot tell the two apart
        from tabletop.probe import probe
        cells = probe(scene, trials=1, seed=0)
        assert score_rules(hidden, scene, cells) == score_rules([], scene, cells) == (1.0, 1.0, 1.0)

    def test_a_rule_too_broad_loses_precision(self, truth):
        onto_any = Rule("-occurs(put(X,Y),I) :- block(X), block(Y), step(I).")
        score = score_transitions([onto_any], truth)
        assert score["transition_recall"] == 1.0 and score["transition_precision"] < 1.0

    def test_seeded_and_capped(self, scene, truth):
        assert probe_transitions(scene, trials=2, seed=0)["rows"] == truth["rows"]
        capped = probe_transitions(scene, trials=1, seed=0, max_transitions=10, variations=0)
        assert 0 < len(capped["rows"]) <= 10 and capped["physics_trials"] == capped["keys"]
        one_key = probe_transitions(scene, trials=1, seed=0, max_keys=1)
        assert one_key["keys"] == 1 and one_key["rows"] and one_key["states_skipped"] > 0


@pytest.mark.physics
class TestSeedTriangle:
    @pytest.fixture(scope="class")
    def truth(self) -> dict:
        return probe_transitions(load_scene(resolve_scene_path("seed-triangle")), trials=2, seed=0)

    def test_the_triangle_rule_scores_one(self, truth):
        assert truth["states_dropped"] > 0  # states with a block on the triangle do not stand
        for row in truth["rows"]:
            state = _state(row["state"])
            shapes = {b["name"]: b["shape"] for b in truth["block_sets"][row["blocks"]]}
            assert all(shapes[below] != "triangle" for _, below in state.on if below != TABLE), row
            assert row["forbidden"] is (shapes[Action.parse(row["action"]).target] == "triangle"), row
        assert score_transitions([TRIANGLE], truth)["transition_f1"] == 1.0
        assert score_transitions([], truth)["transition_recall"] == 0.0

    def test_outcome_accuracy_of_a_causal_law(self, truth):
        rows = truth["rows"]
        forbidden = sum(r["forbidden"] for r in rows)
        # no causal law learned: no outcome accuracy
        assert score_transitions([TRIANGLE], truth)["outcome_accuracy"] is None
        # the law "a block put on a triangle falls to the table" predicts every outcome
        assert score_transitions([TRIANGLE, OFF_TRIANGLE], truth)["outcome_accuracy"] == 1.0
        # a law that never applies predicts the intended effect: right exactly where the put works
        never = score_transitions([NEVER], truth)["outcome_accuracy"]
        assert never == round(1 - forbidden / len(rows), 4) < 1.0
        # a known law counts for the prediction, accuracy is reported only for learned ones
        assert score_transitions([OFF_TRIANGLE], truth, learned=[])["outcome_accuracy"] is None


@pytest.mark.physics
def test_truth_json_holds_the_transitions(tmp_path):
    truth = probe_to_dir(load_scene(DATA / "two-high.toml"), tmp_path / "out", trials=1)
    written = json.loads((tmp_path / "out" / "truth.json").read_text())
    assert written["transitions"]["rows"] == truth["transitions"]["rows"]
    row = written["transitions"]["rows"][0]
    assert set(row) == {"blocks", "state", "action", "forbidden", "success_rate", "trials", "outcome"}


def test_refine_tries_the_uncertain_puts_again_and_leaves_the_others_as_they_were():
    scene = load_scene(resolve_scene_path("noisy-towers"))  # a large square slides off a small cylinder
    plain = probe_transitions(scene, trials=2, seed=0, variations=1, max_keys=12)
    refined = probe_transitions(scene, trials=2, seed=0, variations=1, max_keys=12, refine=8)
    assert len(plain["rows"]) == len(refined["rows"])
    uncertain = {(r["blocks"], tuple(r["state"]), r["action"]) for r in plain["rows"] if 0 < r["success_rate"] < 1}
    assert uncertain
    for before, after in zip(plain["rows"], refined["rows"]):
        assert (before["state"], before["action"]) == (after["state"], after["action"])
        if (before["blocks"], tuple(before["state"]), before["action"]) in uncertain:
            assert after["trials"] in (8, 9)  # 9: a tie at 8 got its deciding trial
            assert round(after["success_rate"] * after["trials"]) == after["success_rate"] * after["trials"]
        else:
            assert after == before
    assert refined["physics_trials"] > plain["physics_trials"]
    assert all(2 * round(r["success_rate"] * r["trials"]) != r["trials"] for r in plain["rows"])  # ties decided
    with pytest.raises(ValueError):
        probe_transitions(scene, trials=2, refine=-1)


def test_the_transition_probe_draws_its_variations_from_its_seed():
    scene = load_scene(resolve_scene_path("seed-triangle"))
    a = probe_transitions(scene, trials=1, seed=0, max_keys=1)
    b = probe_transitions(scene, trials=1, seed=1, max_keys=1)
    assert a["block_sets"][0] == b["block_sets"][0]  # the scene's own blocks come first
    assert a["block_sets"] != b["block_sets"]  # the attribute variations are seeded
