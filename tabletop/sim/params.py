"""The scenario's optional ``[physics]`` table: simulator settings a scenario may pin.

Keys (all optional):

* ``jitter`` (float, metres, 0 <= j <= 0.05; default 0): placement jitter of every
  put (see ``tabletop.sim.simulator``);
* ``friction_variation`` (float, 0 <= v <= 0.9; default 0): relative spread of each block's
  sliding friction, drawn anew at every reset: the block's friction coefficient is multiplied
  by a factor drawn uniformly from ``[1 - v, 1 + v]`` (``tabletop.sim.variation``);
* ``mass_variation`` (float, 0 <= v <= 0.9; default 0): the same for each block's mass (and
  inertia: its density varies);
* ``settle_cap_s`` (float, seconds, 0 < c <= 10; default 2.0): the settle phase's cap;
* ``early_settle`` (bool; default true): end the settle phase once every block rests.

The variations are drawn from the simulator's seeded generator, so the same seed gives the
same results; at 0 nothing is drawn and the physics is exactly that of a table without them.

Pure Python (no MuJoCo), so the scenario checks can run without loading physics.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from kb.errors import InputError, toml_value

DEFAULT_SETTLE_CAP_S = 2.0
MAX_JITTER = 0.05
MAX_SETTLE_CAP_S = 10.0
# A relative spread below 1, so that every drawn friction and mass stays positive.
MAX_VARIATION = 0.9
# Placement jitter of every probe trial, cell and transition probe alike (metres): the gripper's
# release point lies uniformly within this radius of the intended one.
PROBE_JITTER = 0.004
KEYS = ("jitter", "friction_variation", "mass_variation", "settle_cap_s", "early_settle")


@dataclass(frozen=True)
class PhysicsParams:
    jitter: float = 0.0
    settle_cap_s: float = DEFAULT_SETTLE_CAP_S
    early_settle: bool = True
    friction_variation: float = 0.0
    mass_variation: float = 0.0


# Each number key's range: (low, high, whether low itself is allowed); high is always allowed.
_BOUNDS: dict[str, tuple[float, float, bool]] = {
    "jitter": (0.0, MAX_JITTER, True),
    "friction_variation": (0.0, MAX_VARIATION, True),
    "mass_variation": (0.0, MAX_VARIATION, True),
    "settle_cap_s": (0.0, MAX_SETTLE_CAP_S, False),
}


def check_value(key: str, value: Any, source: str, where: str) -> float | bool:
    """One ``[physics]`` value, checked (a number as ``float``; ``early_settle`` a ``bool``), else
    ``InputError(source, where, ...)``: the one place the bounds are applied, so a scenario's table
    and the Gymnasium environment's keywords (``tabletop.sim.gym_env``) refuse the same values."""
    if key == "early_settle":
        if not isinstance(value, bool):
            raise InputError(source, where, f"must be true or false, got {toml_value(value)}")
        return value
    low, high, low_inclusive = _BOUNDS[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(source, where, f"must be a number, got {toml_value(value)}")
    ok = (value >= low if low_inclusive else value > low) and value <= high  # False for nan
    if not ok:
        bound = "[" if low_inclusive else "("
        raise InputError(source, where, f"{toml_value(value)} is outside {bound}{low}, {high}]")
    return float(value)


def physics_params(params: dict[str, Any] | None, source: str = "<scenario>") -> PhysicsParams:
    """Validate a ``[physics]`` table; ``InputError`` naming ``physics.<key>`` on a bad entry."""
    raw = dict(params or {})
    unknown = sorted(set(raw) - set(KEYS))
    if unknown:
        raise InputError(source, f"physics.{unknown[0]}", f"unknown key (known: {', '.join(sorted(KEYS))})")
    checked = {key: check_value(key, raw[key], source, f"physics.{key}") for key in KEYS if key in raw}
    return PhysicsParams(**checked)
