"""MuJoCo instabilities: detection during a put, and injection for tests.

A put watches MuJoCo's warning counters (``mjWARN_BADQACC``, ``BADQVEL``,
``BADQPOS``, ``CONTACTFULL``, ...) and the state for NaNs after every chunk of
physics steps; on the first sign of trouble it stops with a ``PhysicsFault``
whose message names the warning. ``physics_loop.PhysicsLoop.guarded`` then restores
the state from before the put, and the task reports a failed action with that
reason in ``PutOutcome.fault``.

MuJoCo prints warnings to stdout by default; while a put runs, ``capture_warnings``
routes them into the fault message instead.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from tabletop.sim.backend import mujoco

WARNING_NAMES = tuple(mujoco.mjtWarning(i).name for i in range(int(mujoco.mjtWarning.mjNWARNING)))
# An injected instability: "force" applies an enormous force to the held block
# (MuJoCo reports mjWARN_BADQACC), "nan" writes NaN into its velocity (mjWARN_BADQVEL).
INSTABILITY_KINDS = ("force", "nan")


class PhysicsFault(RuntimeError):
    """The simulation became unstable during a put."""


@dataclass(frozen=True)
class Injection:
    """An instability to trigger during the next put, in the given phase."""

    kind: str = "force"
    phase: str = "transfer"

    def __post_init__(self) -> None:
        if self.kind not in INSTABILITY_KINDS:
            raise ValueError(f"unknown instability {self.kind!r} (known: {', '.join(INSTABILITY_KINDS)})")


def apply_injection(injection: Injection, data, body_id: int, dof_adr: int) -> None:
    """Make the physics unstable: the next step raises a MuJoCo warning."""
    if injection.kind == "force":
        data.xfrc_applied[body_id, :3] = 1e30
    else:
        data.qvel[dof_adr] = np.nan


_captured: list[str] = []


def _collect(message: str) -> None:
    _captured.append(message.strip())


@contextlib.contextmanager
def capture_warnings() -> Iterator[list[str]]:
    """Collect MuJoCo's warning texts (instead of printing them) while the block runs."""
    previous = mujoco.get_mju_user_warning()
    _captured.clear()
    mujoco.set_mju_user_warning(_collect)
    try:
        yield _captured
    finally:
        mujoco.set_mju_user_warning(previous)


def describe_fault(data, before: np.ndarray, messages: list[str]) -> str:
    """A one-line reason naming the warnings that fired since ``before`` (counters)."""
    now = data.warning.number
    names = [WARNING_NAMES[i] for i in np.flatnonzero(now > before)]
    text = "; ".join(dict.fromkeys(messages)) if messages else ""
    return ", ".join(names or ["non-finite state"]) + (f": {text}" if text else "")
