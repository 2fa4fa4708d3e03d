"""Gymnasium ids ``tabletop/<scenario>-v0`` for the bundled scenarios, without importing Gymnasium.

``import tabletop`` calls :func:`install`. Importing Gymnasium (numpy and its
own packages) costs more than the whole start-up of ``tabletop plan`` (docs/performance.md),
so registration waits for Gymnasium: when it is already imported the ids are registered
at once; otherwise a one-shot import hook (a ``sys.meta_path`` finder for the top-level
``gymnasium`` package) registers them right after ``gymnasium`` itself has been imported,
then takes itself out of ``sys.meta_path`` and hands the module its own loader back. Either
way, ``import tabletop`` then ``gymnasium.make("tabletop/seed-triangle-v0")`` works, in
either import order, and ``import tabletop`` alone imports neither Gymnasium nor MuJoCo.

Each id's entry point is the string ``tabletop.sim.gym_env:TabletopGymEnv`` (MuJoCo is
imported by ``make``, not here) with ``kwargs={"scene": <name>, "max_puts": None}``; the
time limit is Gymnasium's: ``max_episode_steps=MAX_EPISODE_STEPS`` (the ``TimeLimit``
wrapper; ``make(id, max_episode_steps=N)`` changes it).
"""

import sys

ENTRY_POINT = "tabletop.sim.gym_env:TabletopGymEnv"
NAMESPACE = "tabletop"
VERSION = 0
MAX_EPISODE_STEPS = 50  # the default episode length, as TabletopGymEnv's own max_puts default


def env_id(scenario: str) -> str:
    """The Gymnasium id of a bundled scenario."""
    return f"{NAMESPACE}/{scenario}-v{VERSION}"


def register_all() -> list[str]:
    """Register every bundled scenario not yet registered; return all their ids (imports Gymnasium)."""
    from gymnasium.envs.registration import register, registry

    from tabletop.scenario import bundled_scenarios

    ids = []
    for name in bundled_scenarios():
        ident = env_id(name)
        if ident not in registry:
            register(id=ident, entry_point=ENTRY_POINT, kwargs={"scene": name, "max_puts": None},
                     max_episode_steps=MAX_EPISODE_STEPS)
        ids.append(ident)
    return ids


class _RegisterAfterImport:
    """A ``sys.meta_path`` finder that registers the ids once ``gymnasium`` has been imported."""

    def __init__(self) -> None:
        self._searching = False

    def find_spec(self, fullname, path=None, target=None):
        if fullname != "gymnasium" or self._searching:
            return None
        self._searching = True
        try:  # the finders after this one find the real package
            spec = None
            for finder in sys.meta_path:
                find = getattr(finder, "find_spec", None)
                if finder is not self and find is not None:
                    spec = find(fullname, path, target)
                    if spec is not None:
                        break
        finally:
            self._searching = False
        if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        spec.loader = _Loader(spec.loader, self)
        return spec


class _Loader:
    """Runs the real loader, then restores it on the module and registers the ids."""

    def __init__(self, loader, finder: _RegisterAfterImport) -> None:
        self._loader = loader
        self._finder = finder

    def __getattr__(self, name):  # get_resource_reader, is_package, ...: the real loader's
        return getattr(self._loader, name)

    def create_module(self, spec):
        return self._loader.create_module(spec)

    def exec_module(self, module) -> None:
        self._loader.exec_module(module)
        module.__loader__ = self._loader
        if module.__spec__ is not None:
            module.__spec__.loader = self._loader
        if self._finder in sys.meta_path:
            sys.meta_path.remove(self._finder)
        register_all()


def install() -> None:
    """Register now if Gymnasium is imported, else as soon as it is (called by ``import tabletop``)."""
    if "gymnasium" in sys.modules:
        register_all()
    elif not any(isinstance(finder, _RegisterAfterImport) for finder in sys.meta_path):
        sys.meta_path.insert(0, _RegisterAfterImport())
