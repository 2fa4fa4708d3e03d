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
KEYS = ("jitter", "friction_variation", "mass_variation", "settle_cap_s", "early_settle")


@dataclass(frozen=True)
class PhysicsParams:
    jitter: float = 0.0
    settle_cap_s: float = DEFAULT_SETTLE_CAP_S
    early_settle: bool = True
    friction_variation: float = 0.0
    mass_variation: float = 0.0


def physics_params(params: dict[str, Any] | None, source: str = "<scenario>") -> PhysicsParams:
    """Validate a ``[physics]`` table; ``InputError`` naming ``physics.<key>`` on a bad entry."""
    raw = dict(params or {})
    unknown = sorted(set(raw) - set(KEYS))
    if unknown:
        raise InputError(source, f"physics.{unknown[0]}", f"unknown key (known: {', '.join(sorted(KEYS))})")

    def number(key: str, low: float, high: float, low_inclusive: bool) -> float | None:
        if key not in raw:
            return None
        value = raw[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(source, f"physics.{key}", f"must be a number, got {toml_value(value)}")
        ok = (value >= low if low_inclusive else value > low) and value <= high
        if not ok:
            bound = "[" if low_inclusive else "("
            raise InputError(source, f"physics.{key}", f"{value} is outside {bound}{low}, {high}]")
        return float(value)

    jitter = number("jitter", 0.0, MAX_JITTER, True)
    friction = number("friction_variation", 0.0, MAX_VARIATION, True)
    mass = number("mass_variation", 0.0, MAX_VARIATION, True)
    cap = number("settle_cap_s", 0.0, MAX_SETTLE_CAP_S, False)
    early = raw.get("early_settle", True)
    if not isinstance(early, bool):
        raise InputError(source, "physics.early_settle", f"must be true or false, got {toml_value(early)}")
    return PhysicsParams(jitter=0.0 if jitter is None else jitter,
                         settle_cap_s=DEFAULT_SETTLE_CAP_S if cap is None else cap, early_settle=early,
                         friction_variation=0.0 if friction is None else friction,
                         mass_variation=0.0 if mass is None else mass)
