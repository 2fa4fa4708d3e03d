"""The survey's tabletops (learner.tabletops): one per shapes and sizes where an environment can
recolour its blocks, one per assignment otherwise, the least recently used dropped, every put counted.
Fake environments, no MuJoCo."""

from __future__ import annotations

import pytest

from kb.types import Block
from learner.tabletops import Tabletops, size_for


class Plain:
    def __init__(self, blocks):
        self.blocks = blocks
        self.physics_trials = 0


class Recolourable(Plain):
    def recolour(self, blocks):
        assert [(b.name, b.shape, b.size) for b in blocks] == [(b.name, b.shape, b.size) for b in self.blocks]
        self.blocks = blocks


def pair(colour: str, shape: str = "square") -> tuple[Block, ...]:
    return (Block("a", colour, shape, "small"), Block("b", "red", "square", "large"))


@pytest.mark.parametrize("kind, made", [(Recolourable, 2), (Plain, 3)])
def test_a_recolourable_tabletop_serves_every_colouring_of_its_shapes(kind, made):
    tables = Tabletops(kind)
    for blocks in (pair("red"), pair("blue"), pair("red", "cylinder"), pair("red")):
        env = tables(blocks)
        assert env.blocks == blocks  # always exactly the blocks asked for
        env.physics_trials += 1
    assert tables.made == made and tables.physics_trials == 4


def test_the_least_recently_used_is_dropped_and_its_puts_still_count():
    tables = Tabletops(Recolourable, size=2)
    first = tables(pair("red", "square"))
    first.physics_trials = 5
    tables(pair("red", "cylinder")).physics_trials = 1
    assert tables(pair("blue", "square")) is first  # used again: kept
    tables(pair("red", "triangle")).physics_trials = 2  # drops the cylinder's
    assert tables.made == 3 and tables.physics_trials == 8
    tables(pair("red", "cylinder"))
    assert tables.made == 4 and tables.physics_trials == 8


def test_sizes_follow_the_blocks_and_stay_sane():
    assert size_for(3) == 120 and size_for(10) == 36 and size_for(1000) == 16
    with pytest.raises(ValueError, match="size"):
        Tabletops(Plain, size=0)
