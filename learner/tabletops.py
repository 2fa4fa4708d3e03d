"""The survey's tabletops: a bounded cache of environments, one per shapes and sizes (or per
assignment of attributes where an environment cannot recolour its blocks).

Building a tabletop (a MuJoCo model, its physics) costs far more than a put, and the survey
(``learner.survey``) visits hundreds of attribute cells. Colour changes no physics, so an
environment that can recolour its blocks (``recolour(blocks)``, see ``learner.protocol``) serves
every colouring of its blocks' shapes and sizes; any other environment serves one assignment.
At most ``size`` are kept, the least recently used dropped first; ``physics_trials`` counts the
puts of every one made, the dropped ones included.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable

from kb.types import Block, geometry
from learner.memory import signature
from learner.protocol import Environment

DEFAULT_SIZE = 64
# A kept tabletop holds about 0.6-0.7 MB a block (measured: 1.8 MB with 3 blocks, 6.6 MB with 10),
# so about 250 MB of them at most: 120 tabletops of a 3-block scene (every shape and size pair of
# a 4-shape, 3-size space that the triangle rule allows, 108), 36 of a 10-block one.
MEMORY_BLOCKS = 360


def size_for(blocks: int) -> int:
    """How many tabletops of ``blocks`` blocks to keep (at least 16)."""
    return max(16, MEMORY_BLOCKS // max(1, blocks))


class Tabletops:
    """Environments made by ``make_env``, kept for reuse (see the module docstring)."""

    def __init__(self, make_env: Callable[[tuple[Block, ...]], Environment], size: int = DEFAULT_SIZE) -> None:
        if size < 1:
            raise ValueError(f"size must be >= 1, got {size}")
        self._make = make_env
        self._size = size
        self._envs: OrderedDict[tuple, Environment] = OrderedDict()
        self._dropped_trials = 0
        self.made = 0

    def __call__(self, blocks: tuple[Block, ...]) -> Environment:
        """A tabletop for exactly ``blocks`` (their colours included)."""
        for key in (("geometry", geometry(blocks)), ("blocks", signature(blocks))):
            env = self._envs.get(key)
            if env is not None:
                self._envs.move_to_end(key)
                if key[0] == "geometry":
                    env.recolour(blocks)  # type: ignore[attr-defined]
                return env
        env = self._make(blocks)
        self.made += 1
        recolours = callable(getattr(env, "recolour", None))
        self._envs[("geometry", geometry(blocks)) if recolours else ("blocks", signature(blocks))] = env
        while len(self._envs) > self._size:
            _, dropped = self._envs.popitem(last=False)
            self._dropped_trials += dropped.physics_trials
        return env

    @property
    def physics_trials(self) -> int:
        return self._dropped_trials + sum(env.physics_trials for env in self._envs.values())
