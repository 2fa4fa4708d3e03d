"""The symbolic reading of crowded supports (pure: no MuJoCo needed)."""

from __future__ import annotations

from tabletop.sim.perception import _one_per_support


def test_two_blocks_on_one_support_are_resolved_up_the_tower():
    # b3 rests on b1; b4 fell, leaning on b1 and b3: it is on b3 (the free block it touches)
    mapping = {"b1": "table", "b2": "table", "b3": "b1", "b4": "b1"}
    heights = {"b1": 0.025, "b2": 0.025, "b3": 0.075, "b4": 0.09}
    out = _one_per_support(dict(mapping), {"b3": ["b1"], "b4": ["b1", "b3"]}, heights)
    assert out == {"b1": "table", "b2": "table", "b3": "b1", "b4": "b3"}


def test_without_another_free_support_the_block_is_on_the_tower_top():
    mapping = {"b1": "table", "b3": "b1", "b5": "b3", "b4": "b1"}
    heights = {"b1": 0.025, "b3": 0.075, "b5": 0.125, "b4": 0.14}
    stand_ins: set[str] = set()
    out = _one_per_support(dict(mapping), {"b4": ["b1"]}, heights, stand_ins)
    assert out["b4"] == "b5" and out["b3"] == "b1"
    assert len({loc for loc in out.values() if loc != "table"}) == 3
    assert stand_ins == {"b4"}  # it rests on b1, not on b5: a stand-in


def test_a_block_on_a_free_block_it_touches_is_no_stand_in():
    mapping = {"b1": "table", "b2": "table", "b3": "b1", "b4": "b1"}
    heights = {"b1": 0.025, "b2": 0.025, "b3": 0.075, "b4": 0.09}
    stand_ins: set[str] = set()
    _one_per_support(dict(mapping), {"b3": ["b1"], "b4": ["b1", "b3"]}, heights, stand_ins)
    assert stand_ins == set()
