"""A researcher's own pieces in a scored run: ``tabletop.run(scene, trainer=..., combiner=..., learner=...)``.

Where the command line names a preset, ``tabletop.run`` (and ``tabletop.closed_loop.run_scene``, as
``plugins=Plugins(...)``) also takes an object, and the run is otherwise what a named choice gives:
the same simulator, scoring probes and ``summary.json``, so a plug-in is scored as the bundled ones are.

* ``trainer``: a function of one scene variation's blocks (``tuple[kb.types.Block, ...]``; the loop
  asks once per variation) returning a trainer, an object with ``observe(transition) -> list[FeedbackEvent]``,
  ``end_episode() -> list[FeedbackEvent]``, ``signals_given`` and optionally ``advise(step, state,
  action) -> FeedbackEvent | None`` (docs/loop.md), or a whole ``learner.transitions.FeedbackHooks``.
  It is heard only with a combiner that uses feedback (``uses_feedback``), so ``env-only`` refuses it;
  ``trainer_params`` are refused with it and the scenario's ``[trainer]`` table does not apply to it.
* ``combiner``: a ``feedback.Combiner`` (a subclass's instance); each run takes a copy, since combiners
  keep state across episodes. The summary names it by the ``name`` its class defines, else by its class.
* ``learner``: a function called as ``learner.qlearning.learn_policy`` is (``ClosedLoop``'s ``learn``);
  the summary's ``learner`` reads ``custom``.

``bundled_trainer(scene, preset, seed=...)`` is a ``trainer`` function that makes the bundled trainer,
to wrap or extend (its judgments need the physics probe a run makes). In a sweep, a condition's
``plugins`` table names each piece as ``"module:attribute"`` (``load_plugins``, docs/bench.md).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from kb.errors import InputError
from kb.types import Block

if TYPE_CHECKING:
    from tabletop.scenario import Scene


@dataclass(frozen=True)
class Plugins:
    """Objects of one's own in place of the named trainer, combiner and learner (None: the named one)."""

    trainer: Callable[[tuple[Block, ...]], Any] | None = None
    combiner: Any = None
    learner: Callable[..., Any] | None = None

    def __post_init__(self) -> None:
        """Checked when made (``run_scene(plugins=...)``), not when first used after the probes."""
        from feedback import Combiner

        for key in ("trainer", "learner"):
            value = getattr(self, key)
            if value is not None and not callable(value):
                raise TypeError(f"Plugins.{key} must be a function, not {type(value).__name__}")
        if self.combiner is not None and not isinstance(self.combiner, Combiner):
            raise TypeError(f"Plugins.combiner must be a feedback.Combiner, not {type(self.combiner).__name__}")
        if self.trainer is not None:
            _check_trainer(self.trainer)
        if self.learner is not None:
            from learner.plugin_checks import check_learn

            check_learn(self.learner)  # before the probes, not at the first scene's learning

    def make_feedback(self) -> Callable[[tuple[Block, ...]], Any] | None:
        """``ClosedLoop``'s ``make_feedback`` from the trainer function (None without one)."""
        if self.trainer is None:
            return None
        from feedback import HumanModel, Transition
        from learner.transitions import FeedbackHooks

        trainer = self.trainer

        def make_feedback(blocks: tuple[Block, ...]) -> FeedbackHooks:
            made = trainer(blocks)
            if isinstance(made, FeedbackHooks):
                return made
            return FeedbackHooks(trainer=made, human=HumanModel(), transition_type=Transition)

        return make_feedback


def _check_trainer(trainer: Callable[..., Any]) -> None:
    """``TypeError`` naming a ``trainer=`` that cannot take the loop's call ``trainer(blocks)`` (its
    signature, so a ``TypeError`` inside a right trainer's own code is left as it is)."""
    from learner.plugin_checks import learner_name
    from learner.protocol import call_refused

    if (why := call_refused(trainer, ())) is not None:
        raise TypeError(f"trainer={learner_name(trainer)} cannot take the loop's call trainer(blocks), made once per "
                        f"scene variation (blocks: a tuple of kb.types.Block; a class whose constructor takes them "
                        f"will do): {why}")


NO_PLUGINS = Plugins()
PLUGIN_KEYS = ("trainer", "combiner", "learner")
"""What a suite condition's ``plugins`` table may name, each as ``"module:attribute"``."""


def import_named(spec: str) -> Any:
    """The object a ``"package.module:attribute"`` text names (``attribute`` may be dotted:
    ``"mymod:Outer.Inner"``), imported as ``pickle`` would; ``ValueError`` saying what is wrong."""
    import importlib

    module_name, sep, attribute = spec.partition(":")
    if not sep or not module_name or not attribute:
        raise ValueError(f"{spec!r}: expected \"package.module:attribute\"")
    try:
        found: Any = importlib.import_module(module_name)
    except Exception as exc:  # noqa: BLE001 - a module that does not import, however it fails: one line
        detail = str(exc).splitlines()[0] if str(exc) else ""
        raise ValueError(f"{spec!r}: cannot import {module_name}: {type(exc).__name__}"
                         + (f": {detail}" if detail else "")) from None
    for part in attribute.split("."):
        if not hasattr(found, part):
            raise ValueError(f"{spec!r}: {module_name} has no {attribute}")
        found = getattr(found, part)
    return found


def load_plugins(specs: Iterable[tuple[str, str]]) -> Plugins:
    """``Plugins`` from ``(key, "module:attribute")`` pairs (a suite condition's ``plugins`` table): the
    trainer and the learner as the functions named, the combiner as the ``feedback.Combiner`` named, or
    an instance of the ``Combiner`` subclass named (made with no arguments). ``ValueError`` or
    ``TypeError`` naming what is wrong; the bench runner imports them in the sweep and in each worker."""
    from feedback import Combiner

    found: dict[str, Any] = {}
    for key, spec in specs:
        if key not in PLUGIN_KEYS:
            raise ValueError(f"{key}: not a plug-in (known: {', '.join(PLUGIN_KEYS)})")
        value = import_named(spec)
        if key == "combiner" and isinstance(value, type) and issubclass(value, Combiner):
            value = value()
        found[key] = value
    return Plugins(**found)
OWN_COMBINER = "combiner object"
"""What ``RunSettings.origins["combiner"]`` says of a combiner of one's own."""
OWN_TRAINER = "trainer function"
"""What ``RunSettings.origins["trainer"]`` says of a trainer of one's own."""


def bundled_trainer(scene: Scene, preset: str = "non-expert", *, seed: int = 0, probe_trials: int = 2,
                    **params: Any) -> Callable[[tuple[Block, ...]], Any]:
    """A ``trainer=`` function (above) that makes the bundled trainer of ``preset`` with ``params`` for a
    scene variation's blocks, to wrap or extend: the trainer a run of ``seed`` with that preset would have,
    stream for stream (wrapped as it is, a run reproduces the bundled one). Its parameters are checked as
    ``--trainer-param``'s; the scenario's own ``[trainer]`` (and ``[combiner]``) tables do not apply."""
    from dataclasses import replace

    from tabletop.closed_loop import seed_streams, trainers
    from tabletop.settings import RunOptions, resolve

    scene = replace(scene, params={k: v for k, v in scene.params.items() if k not in ("trainer", "combiner")})
    # resolved with a combiner that hears a trainer (any would do; its own parameters play no part), so
    # that the trainer's settings are made as a run's are: preset, parameters, the hidden rules it knows
    settings = resolve(scene, RunOptions(seed=seed, trainer=preset, trainer_params=params,
                                         combiner="policy-shaping", probe_trials=probe_trials))
    return trainers(scene, settings, None, seed_streams(seed)[1])  # the stream a run of that seed gives its trainers


def split(options: dict[str, Any]) -> tuple[dict[str, Any], Plugins]:
    """``tabletop.run``'s keywords without the objects among ``trainer``, ``combiner`` and ``learner``,
    and those objects (a name, or None, stays an option). ``TypeError`` for a value that is neither."""
    from feedback import Combiner

    found: dict[str, Any] = {}
    for key, kind in (("trainer", "a preset name or a function of the blocks returning a trainer"),
                      ("combiner", "a combiner name or a feedback.Combiner"),
                      ("learner", "relational, tabular or a learning function (as learner.qlearning.learn_policy)")):
        value = options.get(key)
        if value is None or isinstance(value, str):
            continue
        usable = isinstance(value, Combiner) if key == "combiner" else callable(value)
        if not usable:
            raise TypeError(f"tabletop.run: {key} must be {kind}, not {type(value).__name__}")
        found[key] = options.pop(key)
    return options, Plugins(**found)


def check(plugins: Plugins, combiner: Any) -> None:
    """A trainer of one's own with a combiner that ignores feedback would never be heard: refused."""
    if plugins.trainer is not None and not combiner.uses_feedback:
        raise InputError("trainer", "", f"a trainer of your own is heard only by a combiner that uses feedback, "
                         f"and {combiner_name(combiner)} does not")


def combiner_name(combiner: Any) -> str:
    """What the summary calls a combiner object: the ``name`` its class itself defines (a text), else the
    class's name, so a subclass of a bundled combiner is not taken for that combiner
    (``class MyShaping(PolicyShaping)`` is ``MyShaping``, not ``policy-shaping``)."""
    from feedback import Combiner

    own = vars(type(combiner)).get("name")
    return own if isinstance(own, str) and own and own != Combiner.name else type(combiner).__name__
