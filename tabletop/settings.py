"""A run's settings, resolved once: the scenario's tables, then a suite condition or the command line.

Three layers decide what a run does:

1. the defaults (``LearningConfig``, the ``non-expert`` trainer preset, each combiner's own);
2. the scenario file's ``[learning]``, ``[physics]``, ``[trainer]`` and ``[combiner]`` tables;
3. the user's choices, a :class:`RunOptions`: command-line flags (``tabletop run``), a suite's
   condition (``tabletop bench``) or the Python API.

:func:`resolve` merges them into one frozen :class:`RunSettings` and remembers where every value
came from (``RunSettings.origin("learning.episodes")``), so an error blames the file or flag that
gave the bad value. The CLI resolves once per command; the bench driver resolves once per
scenario x condition and hands the result to its workers, which resolve nothing. The mode lists
live here (learning's are ``learner.config``'s, re-exported).
"""

from __future__ import annotations

import copy
import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from typing import TYPE_CHECKING, Any

from kb.errors import InputError, toml_value
from learner.config import (
    EXPLORATIONS,
    LEARN_MODES,
    LEARNERS,
    PHYSICS_MODES,
    RULE_LANGUAGES,
    RULE_SOURCES,
    SUCCESS_RATE_MODES,
    LearningConfig,
    learning_config,
)
from learner.config import RANGES as LEARNING_RANGES
from tabletop.rerun_modes import RERUN_MODES

if TYPE_CHECKING:
    from tabletop.scenario import Scene

NO_TRAINER = "none"  # the spelling of "no trainer" on the command line, in suites and in [trainer] preset
DEFAULT = "default"  # the origin of a value nobody set

# The range of every number of a run's options, (low, high), both included: the one place they are stated
# (the [learning] numbers, physics_budget among them, are learner.config.RANGES'; docs/limits.md, "Input
# files and numbers", says why each bound). A seed is at most 32 bits, the range NumPy's legacy RandomState
# takes, and fits results.parquet's int64; 1,000 probe trials per cell is 500 times the default of 2.
# ``max_puts`` is the Gymnasium environment's put cap per episode (``tabletop.sim.gym_env``), at most
# what [learning] max_steps allows a learning episode.
RANGES: dict[str, tuple[int, int]] = {
    "seed": (0, 2**32 - 1),
    "probe_trials": (1, 1_000),
    "physics_budget": LEARNING_RANGES["physics_budget"],
    "max_puts": (1, LEARNING_RANGES["max_steps"][1]),
}
MAX_SEED = RANGES["seed"][1]
MAX_PROBE_TRIALS = RANGES["probe_trials"][1]

Params = tuple[tuple[str, Any], ...]
PARAM_FIELDS = ("learning_params", "trainer_params", "combiner_params")

__all__ = ["EXPLORATIONS", "LEARNERS", "LEARN_MODES", "PHYSICS_MODES", "RERUN_MODES", "RULE_SOURCES", "Choices",
           "RunOptions", "RunSettings", "frozen_params", "plain_params", "resolve"]


def frozen_params(table: Mapping[str, Any] | Params, where: str = "parameters") -> Params:
    """A parameter table as sorted ``(name, value)`` pairs, lists as tuples: hashable, order-free.

    ``table`` is a mapping of names (``str``) to values, or such pairs already (``None``: no
    parameters); anything else (a list of numbers, a text) is an ``InputError`` naming ``where``,
    rather than an unpacking error from deep inside (``tabletop.run(learning_params=[1])``)."""
    if table is None:
        items = []
    elif isinstance(table, Mapping):
        items = list(table.items())
    elif isinstance(table, (tuple, list)) and all(isinstance(p, (tuple, list)) and len(p) == 2 for p in table):
        items = [tuple(p) for p in table]
    else:
        raise InputError(where, toml_value(table), f"must be a table of NAME = VALUE (a dict), "
                                                   f"not {type(table).__name__}")
    for name, _ in items:
        if not isinstance(name, str):
            raise InputError(where, toml_value(name), "a parameter's name must be a str (a dict of NAME = VALUE)")
    return tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in items))


def plain_params(pairs: Params) -> dict[str, Any]:
    """The table back (tuples as lists, as TOML and the command line give them)."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in pairs}


@dataclass(frozen=True, kw_only=True)
class Choices:
    """What a user chose for a run, before the scenario's tables apply; ``None``: not chosen.

    Parameter tables may be given as dicts; they are kept as :func:`frozen_params` pairs.
    """

    trainer: str | None = None         # a feedback preset, or None for no trainer (unless the scenario names one)
    combiner: str = "env-only"
    physics: str | None = None         # cached | every-step; None: the scenario's [learning], else cached
    learn: str | None = None           # always | after-failure; None: the scenario's [learning], else always
    learner: str | None = None         # relational | tabular; None: the scenario's [learning], else relational
    rule_source: str | None = None     # gated | physics | utility; None: the scenario's [learning], else gated
    rule_language: str | None = None   # state | attributes; None: the scenario's [learning], else state
    physics_budget: int | None = None  # MuJoCo puts learning may spend (0: no limit); None: [learning]'s
    success_rates: str | None = None   # auto | on | off; None: the scenario's [learning], else auto
    probe_trials: int = 2              # physics trials per cell when scoring against the probe
    learning_params: Params = ()
    trainer_params: Params = ()
    combiner_params: Params = ()

    def __post_init__(self) -> None:
        for name in PARAM_FIELDS:  # checked here, as they are frozen: errors name the keyword (blame)
            object.__setattr__(self, name, frozen_params(getattr(self, name), blame(self, name)))

    def choices(self) -> Choices:
        """Only the choices (a ``RunOptions`` or a suite ``Condition`` without its extras)."""
        return Choices(**{f.name: getattr(self, f.name) for f in fields(Choices)})


@dataclass(frozen=True, kw_only=True)
class RunOptions(Choices):
    """The choices of one run, its seed and its telemetry mode.

    ``source`` says where the choices came from, for blame: ``None`` is the command line (a bad
    value is blamed on its flag, ``--physics``); a suite gives ``"FILE: condition NAME"``.
    """

    seed: int = 0
    rerun: str = "save"  # off | save | spawn | connect
    source: str | None = None


_FLAGS = {"trainer": "--trainer", "combiner": "--combiner", "physics": "--physics", "learn": "--learn",
          "learner": "--learner", "rule_source": "--rule-source", "rule_language": "--rule-language", "physics_budget": "--physics-budget", "probe_trials": "probe_trials",
          "success_rates": "--success-rates",
          "rerun": "--rerun", "seed": "--seed", "learning_params": "learning options",
          "trainer_params": "--trainer-param", "combiner_params": "--combiner-param"}


def blame(options: Choices, name: str) -> str:
    """What an error about choice ``name`` names: its flag, or the suite condition's field (a
    ``Choices`` without a ``source``, a suite's ``Condition``, is blamed as the command line)."""
    source = getattr(options, "source", None)
    return _FLAGS[name] if source is None else f"{source}.{name}"


@dataclass(frozen=True)
class RunSettings:
    """Everything that decides what one run does, resolved and checked (see the module text)."""

    scenario: str
    options: RunOptions
    config: LearningConfig
    physics: Mapping[str, Any]        # the simulator's keyword arguments (jitter, settle_cap_s, early_settle)
    combiner_spec: Any                # a feedback.Combiner as resolved; a run takes a copy (``combiner()``):
                                      # combiners keep state across episodes (Adaptive's agreement counts)
    trainer: str | None               # the preset of the trainer that takes part (None: none, or it is not heard)
    trainer_params: Any = None        # its feedback.TrainerParams (None without a heard trainer)
    trainer_knows: tuple[int, ...] = ()  # the hidden rules that trainer was told
    origins: Mapping[str, str] = field(default_factory=dict)
    unheard: str | None = None        # who named a trainer that takes no part ("--trainer noisy", ...)
    condition: str = ""               # everything that decides what runs besides scene and seed, as text
    learner_plugin: str = ""          # a learning function of one's own, by name (``with_learner``)

    def combiner(self) -> Any:
        """A fresh copy of the resolved combiner for one run."""
        return copy.deepcopy(self.combiner_spec)

    @property
    def seed(self) -> int:
        return self.options.seed

    @property
    def rerun(self) -> str:
        return self.options.rerun

    @property
    def probe_trials(self) -> int:
        return self.options.probe_trials

    def origin(self, key: str) -> str:
        """Where a setting's value came from (``learning.episodes``, ``physics.jitter``, ``trainer.
        consistency``, ``combiner``...): a flag, a scenario table, a suite condition, or ``default``."""
        return self.origins.get(key, DEFAULT)

    def with_run(self, *, seed: int | None = None, rerun: str | None = None) -> RunSettings:
        """The same settings for another seed or telemetry mode (nothing else depends on them)."""
        changes = {k: v for k, v in (("seed", seed), ("rerun", rerun)) if v is not None}
        if "seed" in changes:
            check_number(changes["seed"], "seed", blame(self.options, "seed"))
        if "rerun" in changes:
            _check_choice(changes["rerun"], RERUN_MODES, blame(self.options, "rerun"))
        return replace(self, options=replace(self.options, **changes))

    def what_ran(self) -> dict[str, Any]:
        """``{"physics": mode, "trainer": preset or None}`` as ``summary.json`` reports them (``custom`` for a
        trainer of one's own), ``combiner`` for a combiner of one's own (the name the summary gives it) and
        ``learner: custom`` for a learning function of one's own."""
        from tabletop.plugins import OWN_COMBINER, OWN_TRAINER, combiner_name

        ran: dict[str, Any] = {"physics": self.config.physics,
                               "trainer": "custom" if self.origins.get("trainer") == OWN_TRAINER else self.trainer}
        if self.origins.get("combiner") == OWN_COMBINER:
            ran["combiner"] = combiner_name(self.combiner_spec)
        if self.learner_plugin:
            ran["learner"] = "custom"
        return ran

    def recording_id(self) -> str:
        """Fixed by the scene, the seed and everything that decides what runs, as resolved, so a seed
        reproduces its recording and the conditions of one sweep never share an id."""
        from tabletop.recording import recording_id_for

        return recording_id_for(self.scenario, self.seed, self.condition)


def resolve(scene: Scene, options: RunOptions, *, combiner: Any = None, trainer: Any = None) -> RunSettings:
    """The run's settings; ``InputError`` (naming the file or flag) on the first bad value.

    ``combiner``: a ``feedback.Combiner`` of one's own (``tabletop.plugins``) in place of a named one;
    ``options.combiner`` and ``options.combiner_params`` must then be left unset, and the scenario's
    ``[combiner]`` table does not apply to it. ``trainer``: a trainer of one's own (``tabletop.plugins``'s
    function of the blocks) in place of a preset, the same way: ``options.trainer`` and
    ``options.trainer_params`` left unset, and the scenario's ``[trainer]`` table not applied."""
    _check_choices(options)
    origins: dict[str, str] = {}
    config = _learning(scene, options, origins)
    physics = _physics(scene, origins)
    if config.success_rates == "auto":  # on where the scenario's physics varies outcomes
        config = replace(config, success_rates="on" if _varies(scene) else "off")
    combiner, preset, trainer_params = _feedback(scene, options, origins, combiner, trainer)
    heard = trainer_params is not None and combiner.uses_feedback  # none when the combiner ignores feedback
    knows: tuple[int, ...] = ()
    if trainer_params is not None:  # checked even when unheard: the scenario or flag is wrong either way
        try:
            knows = trainer_params.known_rules(len(scene.hidden_rules),
                                               source=origins.get("trainer.knowledge", "trainer preset " + preset))
        except InputError as exc:
            raise _in_table(exc, _file(scene), "trainer") from None
    unheard = None
    if trainer_params is not None and not heard:
        given = sorted(k for k, origin in origins.items()  # parameters given with this run, not a file's
                       if k.startswith("trainer.") and origin == blame(options, "trainer_params"))
        if origins.get("trainer", DEFAULT) != DEFAULT:
            unheard = f"{origins['trainer']} {preset}"
        elif given:
            unheard = f"{blame(options, 'trainer_params')} {', '.join(k.split('.', 1)[1] for k in given)}"
    who = repr(trainer_params) if heard else named(trainer) if trainer is not None else None  # one's own: by name
    told = {"known": _digest(sorted(r.text for r in scene.known_rules))} if scene.known_rules else {}
    condition = json.dumps({"learning": asdict(config), "physics": dict(physics), "combiner": repr(combiner),
                            "trainer": who, **told,  # a run told other rules (--kb) records apart
                            "probe_trials": options.probe_trials}, sort_keys=True, default=str)
    return RunSettings(scenario=scene.name, options=options, config=config, physics=physics,
                       combiner_spec=combiner, trainer=preset if heard else None,
                       trainer_params=trainer_params if heard else None, trainer_knows=knows if heard else (),
                       origins=origins, unheard=unheard, condition=condition)


def named(obj: Any) -> str:
    """A plug-in as ``module.qualname`` (its class's for an object that is not a function or a class),
    which tells apart the recordings of runs that differ only by it."""
    kind = obj if callable(obj) and hasattr(obj, "__qualname__") else type(obj)
    return f"{getattr(kind, '__module__', '?')}.{getattr(kind, '__qualname__', type(obj).__name__)}"


def with_learner(settings: RunSettings, learner: Any) -> RunSettings:
    """``settings`` of a run whose learning function is ``learner`` (``tabletop.plugins``): its condition, and
    so its recording id, names it (``resolve`` does not see the learner)."""
    name = named(learner)
    return replace(settings, learner_plugin=name, condition=f"{settings.condition}/learner={name}")


def _digest(texts: list[str]) -> str:
    import hashlib

    return hashlib.sha256("\n".join(texts).encode()).hexdigest()[:12]


def _check_choice(value: Any, allowed: tuple[str, ...], where: str) -> None:
    if value not in allowed:
        raise InputError(where, str(value), f"must be {', '.join(allowed[:-1])} or {allowed[-1]}")


def check_number(value: Any, name: str, where: str) -> int:
    """``value`` when it is a whole number in ``RANGES[name]``, else ``InputError`` naming ``where``."""
    low, high = RANGES[name]
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        extra = " (0: no limit)" if name == "physics_budget" else ""
        raise InputError(where, toml_value(value), f"must be a whole number in [{low}, {high}]{extra}")
    return value


def _check_choices(options: RunOptions) -> None:
    """The modes and numbers, checked before any table is read (a bad flag is reported before a bad file)."""
    for name in ("trainer", "combiner"):  # names here; objects of one's own go through tabletop.plugins
        if getattr(options, name) is not None and not isinstance(getattr(options, name), str):
            raise InputError(blame(options, name), "", f"a {name} name, not {type(getattr(options, name)).__name__} "
                             "(an object of your own goes in tabletop.run, or in run_scene's plugins=)")
    for name, allowed in (("physics", PHYSICS_MODES), ("learn", LEARN_MODES), ("learner", LEARNERS),
                          ("rule_source", RULE_SOURCES), ("rule_language", RULE_LANGUAGES),
                          ("success_rates", SUCCESS_RATE_MODES)):
        if getattr(options, name) is not None:
            _check_choice(getattr(options, name), allowed, blame(options, name))
    _check_choice(options.rerun, RERUN_MODES, blame(options, "rerun"))
    check_number(options.seed, "seed", blame(options, "seed"))
    if options.physics_budget is not None:
        check_number(options.physics_budget, "physics_budget", blame(options, "physics_budget"))
    check_number(options.probe_trials, "probe_trials", blame(options, "probe_trials"))


def _in_table(exc: InputError, file: str, table: str) -> InputError:
    """An error about a value of the scenario's ``[table]`` as ``FILE: table.key: ...``; others as they are."""
    if exc.source == f"{file}: {table}":
        return InputError(file, f"{table}.{exc.where}", exc.message)
    return exc


def _file(scene: Scene) -> str:
    return scene.source or "scenario"


def _learning(scene: Scene, options: RunOptions, origins: dict[str, str]) -> LearningConfig:
    table = scene.params.get("learning", {})
    source = f"{_file(scene)}: learning"
    config = learning_config(table, source=source)
    origins.update({f"learning.{k}": source for k in table})
    chosen = {k: getattr(options, k) for k in ("physics", "learn", "learner", "rule_source", "rule_language",
                                               "physics_budget", "success_rates")
              if getattr(options, k) is not None}
    given = plain_params(options.learning_params)
    try:
        config = learning_config({**given, **chosen}, source=blame(options, "learning_params"), base=config)
    except InputError as exc:  # name the flag given ("--physics: ..."), or one that clashes with the file's
        flag = exc.where if exc.where in chosen else next(iter(chosen), None)
        if flag is None or exc.where in given:
            raise
        raise InputError(blame(options, flag), "" if flag == exc.where else exc.where, exc.message) from None
    origins.update({f"learning.{k}": blame(options, "learning_params") for k in given})
    origins.update({f"learning.{k}": blame(options, k) for k in chosen})
    return config


def _physics(scene: Scene, origins: dict[str, str]) -> dict[str, Any]:
    from tabletop.sim.params import physics_params  # pure Python: no MuJoCo

    table = scene.params.get("physics") or {}
    p = physics_params(table, scene.source)
    origins.update({f"physics.{k}": f"{_file(scene)}: physics" for k in table})
    return {"jitter": p.jitter, "settle_cap_s": p.settle_cap_s, "early_settle": p.early_settle}


def _varies(scene: Scene) -> bool:
    """Whether the scenario's ``[physics]`` makes outcomes vary from trial to trial (jitter, friction or
    mass variation): where ``success_rates = "auto"`` learns success rates."""
    from tabletop.sim.params import physics_params

    p = physics_params(scene.params.get("physics") or {}, scene.source)
    return p.jitter > 0 or p.friction_variation > 0 or p.mass_variation > 0


def _feedback(scene: Scene, options: RunOptions, origins: dict[str, str], own: Any = None, own_trainer: Any = None):
    """The combiner, the trainer preset and its parameters (None without a trainer).

    The scenario's ``[trainer]`` and ``[combiner]`` tables are checked on their own first, so a
    bad value there is blamed on the file; the options' parameters win over them. The
    ``[combiner]`` table may hold parameters of any combiner; the chosen one takes those it has.
    ``own``: a combiner object of one's own, taken as it is; ``own_trainer``: a trainer of one's own,
    which no preset or parameter describes (see ``resolve``).
    """
    from feedback import make_combiner, make_trainer_params
    from feedback.combiners import combiner_table_params
    from feedback.trainer_params import merged_overrides

    file = _file(scene)
    if own is not None:
        if options.combiner_params or options.combiner != Choices.combiner:
            name = "combiner_params" if options.combiner_params else "combiner"
            raise InputError(blame(options, name), "", "not with a combiner object of your own (it is used as it is)")
        from tabletop.plugins import OWN_COMBINER

        try:
            combiner = copy.deepcopy(own)
        except Exception as error:  # a lock, an open file, a generator: no run could take its copy
            raise TypeError(f"combiner {type(own).__name__}: each run takes a copy (copy.deepcopy), and this one "
                            f"cannot be copied: {error}") from error
        origins["combiner"] = OWN_COMBINER
    else:
        name_source = blame(options, "combiner")
        make_combiner(options.combiner, {}, name_source=name_source)  # an unknown combiner is reported first
        table = combiner_table_params(options.combiner, scene.params.get("combiner", {}), source=f"{file}: combiner")
        given = plain_params(options.combiner_params)
        combiner = make_combiner(options.combiner, {**table, **given}, name_source=name_source,
                                 source=blame(options, "combiner_params"))
        origins["combiner"] = name_source if options.combiner != Choices.combiner else DEFAULT
        origins.update({f"combiner.{k}": f"{file}: combiner" for k in table})
        origins.update({f"combiner.{k}": blame(options, "combiner_params") for k in given})

    if own_trainer is not None:
        if options.trainer_params or options.trainer is not None:
            name = "trainer_params" if options.trainer_params else "trainer"
            raise InputError(blame(options, name), "", "not with a trainer of your own (it is used as it is)")
        from tabletop.plugins import OWN_TRAINER

        origins["trainer"] = OWN_TRAINER
        return combiner, None, None
    trainer_table = dict(scene.params.get("trainer", {}))
    file_preset = trainer_table.pop("preset", None)
    if isinstance(file_preset, str) and file_preset.lower() == NO_TRAINER:
        file_preset = None
    trainer = None if options.trainer is not None and options.trainer.lower() == NO_TRAINER else options.trainer
    given = plain_params(options.trainer_params)
    preset = trainer or file_preset
    if preset is None:
        if not combiner.uses_feedback and not trainer_table and not given:
            return combiner, None, None
        preset = "non-expert"  # a combiner of feedback needs somebody giving it
    origins["trainer"] = (blame(options, "trainer") if trainer else f"{file}: trainer.preset" if file_preset
                          else DEFAULT)
    if file_preset is not None:
        make_trainer_params(file_preset, {}, preset_source=f"{file}: trainer.preset")
    try:
        make_trainer_params(preset, trainer_table, preset_source=blame(options, "trainer"), source=f"{file}: trainer")
    except InputError as exc:
        raise _in_table(exc, file, "trainer") from None
    params = make_trainer_params(preset, merged_overrides(trainer_table, given), preset_source=blame(options, "trainer"),
                                 source=blame(options, "trainer_params"))
    origins.update({f"trainer.{k}": f"{file}: trainer" for k in trainer_table})
    origins.update({f"trainer.{k}": blame(options, "trainer_params") for k in given})
    return combiner, preset, params
