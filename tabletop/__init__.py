"""The tabletop benchmark: scenarios, the closed loop, the CLI, and the physics (``tabletop.sim``).

``import tabletop`` stays cheap (``tabletop plan`` starts with it): it imports no
MuJoCo and no Gymnasium. It does register the Gymnasium ids ``tabletop/<scenario>-v0``
of every bundled scenario (CONTRACT section 7), lazily: at once when Gymnasium is
already imported, else as soon as it is (``tabletop.gym_registration``). The OpenGL
backend for MuJoCo is chosen by ``tabletop.sim`` when that is imported.

``tabletop.run(scenario, **options)`` runs the closed loop in-process and ``tabletop.load(scenario)``
returns the scene (``tabletop.api``).
"""

from tabletop.gym_registration import install as _install_gym_ids

_install_gym_ids()


def __getattr__(name: str):
    """``tabletop.run(scenario, **options)`` and ``tabletop.load(scenario)`` (``tabletop.api``), loaded on
    first use so that ``import tabletop`` stays cheap."""
    if name in ("run", "load"):
        from tabletop import api

        return getattr(api, name)
    raise AttributeError(f"module 'tabletop' has no attribute {name!r}")
