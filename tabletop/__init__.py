"""The tabletop benchmark: scenarios, the closed loop, the CLI, and the physics (``tabletop.sim``).

``import tabletop`` stays cheap (``tabletop plan`` starts with it): it imports no
MuJoCo and no Gymnasium. It does register the Gymnasium ids ``tabletop/<scenario>-v0``
of every bundled scenario (CONTRACT section 7), lazily: at once when Gymnasium is
already imported, else as soon as it is (``tabletop.gym_registration``). The OpenGL
backend for MuJoCo is chosen by ``tabletop.sim`` when that is imported.
"""

from tabletop.gym_registration import install as _install_gym_ids

_install_gym_ids()
