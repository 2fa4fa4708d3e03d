"""The scenario's optional ``[physics]`` table: simulator settings a scenario may pin.

Keys (all optional):

* ``jitter`` (float, metres, 0 <= j <= 0.05; default 0): placement jitter of every
  put (see ``tabletop.sim.simulator``);
* ``settle_cap_s`` (float, seconds, 0 < c <= 10; default 2.0): the settle phase's cap;
* ``early_settle`` (bool; default true): end the settle phase once every block rests.

Pure Python (no MuJoCo), so the scenario checks can run without loading physics.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from kb.errors import InputError, toml_value

DEFAULT_SETTLE_CAP_S = 2.0
MAX_JITTER = 0.05
MAX_SETTLE_CAP_S = 10.0


@dataclass(frozen=True)
class PhysicsParams:
    jitter: float = 0.0
    settle_cap_s: float = DEFAULT_SETTLE_CAP_S
    early_settle: bool = True


def physics_params(params: dict[str, Any] | None, source: str = "<scenario>") -> PhysicsParams:
    """Validate a ``[physics]`` table; ``InputError`` naming ``physics.<key>`` on a bad entry."""
    raw = dict(params or {})
    known = {"jitter", "settle_cap_s", "early_settle"}
    unknown = sorted(set(raw) - known)
    if unknown:
        raise InputError(source, f"physics.{unknown[0]}", f"unknown key (known: {', '.join(sorted(known))})")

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
    cap = number("settle_cap_s", 0.0, MAX_SETTLE_CAP_S, False)
    early = raw.get("early_settle", True)
    if not isinstance(early, bool):
        raise InputError(source, "physics.early_settle", f"must be true or false, got {toml_value(early)}")
    return PhysicsParams(jitter=0.0 if jitter is None else jitter,
                         settle_cap_s=DEFAULT_SETTLE_CAP_S if cap is None else cap, early_settle=early)
