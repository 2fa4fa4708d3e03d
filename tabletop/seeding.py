"""Integer seeds for simulators, one stream each, spawned from a run's seed sequence (``next_seed``)."""

from __future__ import annotations

import numpy as np


def next_seed(seeds: np.random.SeedSequence) -> int:
    """The integer seed of a new child of ``seeds``: each call spawns one, so the seeds follow the
    order of the calls and stay the same for the same sequence."""
    return int(seeds.spawn(1)[0].generate_state(1)[0])
