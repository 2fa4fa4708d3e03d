"""Benchmark suites (TOML): scenarios x conditions x seeds, validated up front.

A suite file names the scenarios, the learning conditions to compare (trainer
preset, combiner, physics mode, learn mode and any learning, trainer or combiner
parameter) and the seeds. ``load_suite`` turns it into a :class:`Suite`;
``Suite.runs()`` expands it into one :class:`RunSpec` per (scenario, condition,
seed), each with a stable run id. Every mistake in a suite file raises
``InputError`` naming the file and the field, before any run starts, so a sweep
never dies an hour in on a typo. The format is documented in
docs/bench.md.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from kb.errors import InputError, toml_value
from tabletop.scenario import MAX_SCENARIO_NAME
from tabletop.settings import (
    LEARN_MODES,
    LEARNERS,
    MAX_SEED,
    NO_TRAINER,
    PHYSICS_MODES,
    RULE_SOURCES,
    Choices,
    RunOptions,
    check_number,
)
from tabletop.tomlfiles import bundled, read_toml, regular_file_error, resolve

_TOP_LEVEL = {"name", "description", "scenarios", "seeds", "defaults", "grid", "condition", "run_timeout_s"}
_SCALARS: dict[str, tuple[type, ...]] = {"trainer": (str,), "combiner": (str,), "physics": (str,),
                                         "learn": (str,), "learner": (str,), "rule_source": (str,),
                                         "probe_trials": (int,), "physics_budget": (int,)}
_TABLES = ("learning", "trainer_params", "combiner_params")
_CONDITION_KEYS = {"name", "plugins", "kb", *_SCALARS, *_TABLES}  # plugins, kb: [[condition]], [defaults]
_CHOICES = {"physics": PHYSICS_MODES, "learn": LEARN_MODES, "learner": LEARNERS, "rule_source": RULE_SOURCES}
_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.,=+-]*")
DEFAULT_SEEDS = 3
# The size of a sweep (docs/limits.md, "Input files and numbers"): bounds that no study reaches, chosen so
# that a typo (seeds = 1000000000) is refused at load instead of filling memory with run specs.
MAX_SEEDS = 10_000          # seeds per suite (a count K, a list, or --seeds K)
MAX_SCENARIOS = 1_000       # entries of scenarios = [...]
MAX_CONDITIONS = 1_000      # conditions, explicit and from the [grid] product together
MAX_RUNS = 100_000          # scenarios x conditions x seeds
# A run id, <scenario>__<condition>__s<seed>__<digest>, is a folder name (DIR/runs/<run id>/), at most 255
# bytes on Linux: 64 (scenario) + 128 (condition) + 10 (seed < 2**32) + 6 (digest) + 7 = 215, 40 to spare.
MAX_CONDITION_NAME = 128
MAX_SUITE_NAME = 128
MAX_RUN_TIMEOUT_S = 30 * 24 * 3600.0  # the worker's timers take no more (1e10 s overflows time_t)


@dataclass(frozen=True, kw_only=True)
class Condition(Choices):
    """One learning condition of a suite: its name and the choices its runs make (``Choices``)."""

    name: str
    plugins: tuple[tuple[str, str], ...] = ()
    """A researcher's own trainer, combiner or learner, as ``(key, "module:attribute")`` pairs
    (``tabletop.plugins.load_plugins``), imported in the sweep and in each worker."""
    kb: tuple[tuple[str, str, str], ...] = ()
    """Rule files known from the start, after the scenario's known rules (``tabletop run --kb``): the path
    as the suite gives it, the file it names (resolved against the suite's folder) and the text read and
    checked at load, which every worker parses (a file edited during the sweep changes no run)."""
    kb_digest: str = ""
    """sha256 of those files' texts (12 hex digits): a changed file gets new run ids."""

    @property
    def learning(self) -> tuple[tuple[str, Any], ...]:
        """The ``learning`` table of the suite file (``learning_params``)."""
        return self.learning_params

    def as_dict(self) -> dict[str, Any]:
        """The condition as the JSON object stored in each results line."""
        out = {"name": self.name, "trainer": self.trainer, "combiner": self.combiner, "physics": self.physics,
               "learn": self.learn, "probe_trials": self.probe_trials, "learning": dict(self.learning_params),
               "trainer_params": dict(self.trainer_params), "combiner_params": dict(self.combiner_params)}
        for key in ("learner", "rule_source", "physics_budget"):  # only when chosen: the run ids of older sweeps stay as they were
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        if self.plugins:
            out["plugins"] = dict(self.plugins)
        if self.kb:
            out["kb"] = {"files": [given for given, _, _ in self.kb], "sha256": self.kb_digest}
        return out

    def with_kb(self, scene: Any) -> Any:
        """``scene`` with the condition's ``kb`` files' rules known too, the known rules a ``learned.lp``
        says its run revised left out (as ``tabletop run --kb`` does); ``scene`` itself without ``kb``."""
        if not self.kb:
            return scene
        from kb.rules import kb_of_text

        rules: list = []
        revised: list[str] = []
        for _, path, text in self.kb:
            more, less = kb_of_text(text, path)
            rules += more
            revised += less
        return scene.with_known_rules(rules, revised)

    def plugin_objects(self) -> Any:
        """The condition's plug-ins, imported (``tabletop.plugins.Plugins``; none: ``NO_PLUGINS``)."""
        from tabletop.plugins import NO_PLUGINS, load_plugins

        return load_plugins(self.plugins) if self.plugins else NO_PLUGINS

    def digest(self) -> str:
        """Six hex digits of the settings (not the name): a changed condition gets new run ids."""
        settings = {k: v for k, v in self.as_dict().items() if k != "name"}
        return hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()[:6]


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: a scenario file, a condition, a seed, and its stable id."""

    run_id: str
    suite: str
    scenario: str
    scenario_path: str
    condition: Condition
    seed: int
    suite_file: str = ""  # the suite's TOML file (errors name it), or "" for a suite made in Python

    def options(self, rerun: str) -> RunOptions:
        """The ``RunOptions`` of this run: its condition's choices, its seed, the sweep's telemetry mode.
        An error in them names the suite's file, the condition and the scenario it was checked against."""
        return RunOptions(**vars(self.condition.choices()), seed=self.seed, rerun=rerun,
                          source=f"{self.suite_file or self.suite}: scenario {self.scenario}: "
                                 f"condition {self.condition.name}")


@dataclass(frozen=True)
class Suite:
    name: str
    source: str
    scenarios: tuple[tuple[str, str], ...]   # (scenario name, scenario file)
    conditions: tuple[Condition, ...]
    seeds: tuple[int, ...]
    description: str = ""
    run_timeout_s: float | None = None       # a run still going after this long is stopped and recorded failed

    def with_seed_count(self, count: int, *, option: str = "--seeds") -> Suite:
        """The same suite with seeds 0..count-1 (``--seeds K``); ``InputError`` naming ``option`` when
        ``count`` is outside [1, ``MAX_SEEDS``] or the sweep would hold more than ``MAX_RUNS`` runs."""
        def fail(where: str, message: str) -> InputError:
            return InputError(option, where, message)

        if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= MAX_SEEDS:
            raise fail(toml_value(count), f"must be a whole number in [1, {MAX_SEEDS}]")
        _check_size(len(self.scenarios), len(self.conditions), count, fail, str(count))
        return replace(self, seeds=tuple(range(count)))

    def runs(self) -> list[RunSpec]:
        """Every run, ordered scenario, condition, seed."""
        return [RunSpec(run_id=run_id(scenario, condition, seed), suite=self.name, scenario=scenario,
                        scenario_path=path, condition=condition, seed=seed, suite_file=self.source)
                for scenario, path in self.scenarios for condition in self.conditions for seed in self.seeds]


def run_id(scenario: str, condition: Condition, seed: int) -> str:
    """``<scenario>__<condition>__s<seed>__<digest>``: readable, a valid folder name, stable across resumes."""
    return f"{scenario}__{condition.name}__s{seed}__{condition.digest()}"


def bundled_suites() -> dict[str, Path]:
    """Name -> path of every suite shipped in ``tabletop/suites``."""
    return bundled("suites")


def resolve_suite_path(name_or_path: str) -> Path:
    """A suite file as given, or the bundled suite of that name."""
    return resolve(name_or_path, "suites", what="suite", option="--suite")


def load_suite(name_or_path: str) -> Suite:
    """Read and validate a suite file (or a bundled suite by name), scenarios included."""
    path = resolve_suite_path(name_or_path)
    source = str(path)
    data = read_toml(path)
    return suite_from_dict(data, source, base_dir=path.parent)


def suite_from_dict(data: Mapping[str, Any], source: str, *, base_dir: Path) -> Suite:
    def fail(where: str, message: str) -> InputError:
        return InputError(source, where, message)

    unknown = set(data) - _TOP_LEVEL
    if unknown:
        raise fail(min(unknown), f"unknown key or table (known: {', '.join(sorted(_TOP_LEVEL))})")
    name = data.get("name")
    if not isinstance(name, str) or not _NAME_RE.fullmatch(name):
        raise fail("name", "required; letters, digits and - _ . only")
    if len(name) > MAX_SUITE_NAME:
        raise fail("name", f"{len(name)} characters, more than {MAX_SUITE_NAME}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise fail("description", "must be a string")
    scenarios = _scenarios(data.get("scenarios"), base_dir, fail)
    seeds = _seeds(data.get("seeds", DEFAULT_SEEDS), fail)

    defaults = data.get("defaults", {})
    if not isinstance(defaults, dict):
        raise fail("defaults", "must be a table")
    _check_keys(defaults, _CONDITION_KEYS - {"name"}, "defaults", fail)
    if isinstance(defaults.get("learning"), dict):  # its own fault, not the first condition's
        from learner.config import learning_config

        try:
            learning_config(defaults["learning"])
        except InputError as exc:
            raise fail(f"defaults.learning.{exc.where}", exc.message) from None
    conditions: list[tuple[str, dict[str, Any]]] = []
    explicit = data.get("condition", [])
    if not isinstance(explicit, list) or not all(isinstance(c, dict) for c in explicit):
        raise fail("condition", "must be an array of tables ([[condition]])")
    if len(explicit) > MAX_CONDITIONS:
        raise fail("condition", f"{len(explicit)} conditions, more than {MAX_CONDITIONS}")
    for i, entry in enumerate(explicit):
        where = f"condition[{i}]"
        _check_keys(entry, _CONDITION_KEYS, where, fail)
        if "name" not in entry:
            raise fail(f"{where}.name", "required")
        conditions.append((where, _merge(defaults, entry)))
    if "grid" in data:
        conditions.extend(_grid(data["grid"], defaults, fail, room=MAX_CONDITIONS - len(conditions)))
    if not conditions:
        conditions.append(("defaults", {"name": "default", **defaults}))
    if len(conditions) > MAX_CONDITIONS:
        raise fail("condition", f"{len(conditions)} conditions, more than {MAX_CONDITIONS}")
    _check_size(len(scenarios), len(conditions), len(seeds), fail, "seeds")

    built: list[Condition] = []
    seen: dict[str, str] = {}
    for where, raw in conditions:
        condition = _condition(raw, where, fail, base_dir)
        if condition.name in seen:
            raise fail(f"{where}.name", f"duplicate condition name {toml_value(condition.name)} (also {seen[condition.name]})")
        seen[condition.name] = where
        built.append(condition)
    return Suite(name=name, source=source, scenarios=scenarios, conditions=tuple(built), seeds=seeds,
                 description=description, run_timeout_s=run_timeout(data.get("run_timeout_s"), "run_timeout_s", fail))


def _check_size(scenarios: int, conditions: int, seeds: int, fail: Callable[[str, str], InputError], where: str
                ) -> None:
    runs = scenarios * conditions * seeds
    if runs > MAX_RUNS:
        raise fail(where, f"{scenarios} scenarios x {conditions} conditions x {seeds} seeds = {runs} runs, "
                          f"more than {MAX_RUNS} in one sweep")


def run_timeout(raw: Any, where: str, fail: Callable[[str, str], InputError]) -> float | None:
    """A per-run time limit in seconds (a positive number), or None for no limit."""
    if raw is None:
        return None
    if isinstance(raw, bool) or not isinstance(raw, (int, float)) or not 0 < raw <= MAX_RUN_TIMEOUT_S:
        raise fail(where, f"must be a positive number of seconds, at most {MAX_RUN_TIMEOUT_S:.0f} (30 days)")
    return float(raw)


def _check_keys(table: Mapping[str, Any], known: set[str], where: str, fail: Callable[[str, str], InputError]
                ) -> None:
    extra = set(table) - known
    if extra:
        raise fail(f"{where}.{min(extra)}", f"unknown key (known: {', '.join(sorted(known))})")


def _merge(defaults: Mapping[str, Any], entry: Mapping[str, Any]) -> dict[str, Any]:
    """A condition over the defaults; parameter tables merge key by key."""
    merged = {**defaults, **entry}
    for table in (*_TABLES, "plugins"):
        if isinstance(defaults.get(table), dict) and isinstance(entry.get(table), dict):
            merged[table] = {**defaults[table], **entry[table]}
    return merged


def _scenarios(raw: Any, base_dir: Path, fail: Callable[[str, str], InputError]) -> tuple[tuple[str, str], ...]:
    from tabletop.scenario import bundled_scenarios, load_scene

    if not isinstance(raw, list) or not raw or not all(isinstance(s, str) and s for s in raw):
        raise fail("scenarios", "required: a non-empty list of bundled scenario names or scenario files")
    if len(raw) > MAX_SCENARIOS:
        raise fail("scenarios", f"{len(raw)} entries, more than {MAX_SCENARIOS}")
    bundled = bundled_scenarios()
    out: list[tuple[str, str]] = []
    names: set[str] = set()
    for i, entry in enumerate(raw):
        if entry in bundled and not entry.endswith(".toml"):
            path = bundled[entry]
        else:
            path = (Path(entry) if Path(entry).is_absolute() else base_dir / entry).resolve()  # workers' cwd differs
            if not path.exists():
                raise fail(f"scenarios[{i}]", f"{toml_value(entry)} is neither a bundled scenario "
                                              f"({', '.join(sorted(bundled))}) nor a file")
            problem = regular_file_error(path)  # /dev/zero, a named pipe, a folder: refused unread
            if problem is not None:
                raise fail(f"scenarios[{i}]", f"{toml_value(entry)} {problem}")
        scene = load_scene(path)  # a broken scenario fails the suite now, with its own file and field
        if scene.name in names:
            raise fail(f"scenarios[{i}]", f"scenario {toml_value(scene.name)} listed twice")
        names.add(scene.name)
        out.append((scene.name, str(path)))
    return tuple(out)


def _seeds(raw: Any, fail: Callable[[str, str], InputError]) -> tuple[int, ...]:
    if isinstance(raw, int) and not isinstance(raw, bool):
        if not 1 <= raw <= MAX_SEEDS:  # before range(): a count of 10**9 would fill memory
            raise fail("seeds", f"{toml_value(raw)}: a count of seeds must be in [1, {MAX_SEEDS}]")
        return tuple(range(raw))
    if (isinstance(raw, list) and raw and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in raw)
            and len(set(raw)) == len(raw)):
        if len(raw) > MAX_SEEDS:
            raise fail("seeds", f"{len(raw)} seeds, more than {MAX_SEEDS}")
        for i, seed in enumerate(raw):
            if seed > MAX_SEED:
                raise fail(f"seeds[{i}]", f"{toml_value(seed)}: a seed must be in [0, {MAX_SEED}]")
        return tuple(raw)
    raise fail("seeds", "a count K (seeds 0..K-1) or a list of distinct non-negative integers")


def _grid(raw: Any, defaults: Mapping[str, Any], fail: Callable[[str, str], InputError], *, room: int
          ) -> list[tuple[str, dict[str, Any]]]:
    """The cartesian product of the ``[grid]`` lists, each combination one condition over the defaults."""
    if not isinstance(raw, dict) or not raw:
        raise fail("grid", "must be a non-empty table of lists")
    _check_keys(raw, _CONDITION_KEYS - {"name", "plugins", "kb"}, "grid", fail)
    axes: list[tuple[str, str | None, list[Any]]] = []  # (key, sub-key of a parameter table, values)
    for key, value in raw.items():
        if key in _TABLES:
            if not isinstance(value, dict) or not value:
                raise fail(f"grid.{key}", "must be a table of lists")
            for sub, values in value.items():
                if not isinstance(values, list) or not values:
                    raise fail(f"grid.{key}.{sub}", "must be a non-empty list")
                axes.append((key, sub, values))
        else:
            if not isinstance(value, list) or not value:
                raise fail(f"grid.{key}", "must be a non-empty list")
            axes.append((key, None, value))
    size = 1
    for _, _, values in axes:  # counted before the product is made: ten lists of ten are 10**10 conditions
        size *= len(values)
        if size > room:
            raise fail("grid", f"the product of its lists and the {MAX_CONDITIONS - room} [[condition]] tables "
                               f"make more than {MAX_CONDITIONS} conditions")
    varying = [axis for axis in axes if len(axis[2]) > 1]
    out: list[tuple[str, dict[str, Any]]] = []
    for combo in itertools.product(*(values for _, _, values in axes)):
        entry: dict[str, Any] = {}
        labels: list[str] = []
        for (key, sub, values), value in zip(axes, combo):
            if sub is None:
                entry[key] = value
            else:
                entry.setdefault(key, {})[sub] = value
            if len(values) > 1:
                label = f"{sub or key}={value}" if len(varying) > 1 else str(value)
                labels.append(label)
        entry["name"] = ",".join(labels) or "default"
        where = "grid[" + ",".join(f"{sub or key}={value}" for (key, sub, _), value in zip(axes, combo)) + "]"
        out.append((where, _merge(defaults, entry)))
    return out


def _condition(raw: Mapping[str, Any], where: str, fail: Callable[[str, str], InputError],
               base_dir: Path = Path(".")) -> Condition:
    from feedback import PRESETS, make_combiner, make_trainer_params
    from learner.config import learning_config

    for key, kinds in _SCALARS.items():
        if key in raw and (not isinstance(raw[key], kinds) or isinstance(raw[key], bool)):
            raise fail(f"{where}.{key}", f"must be a {' or '.join(k.__name__ for k in kinds)}")
    for key, allowed in _CHOICES.items():
        if key in raw and raw[key] not in allowed:
            raise fail(f"{where}.{key}", f"{toml_value(raw[key])} is not one of {', '.join(allowed)}")
    tables: dict[str, dict[str, Any]] = {}
    for key in _TABLES:
        value = raw.get(key, {})
        if not isinstance(value, dict):
            raise fail(f"{where}.{key}", "must be a table")
        tables[key] = value
    trainer = raw.get("trainer")
    if trainer == NO_TRAINER:
        trainer = None
    if trainer is not None and trainer not in PRESETS:
        raise fail(f"{where}.trainer", f"unknown trainer preset {toml_value(trainer)} "
                                       f"(known: {NO_TRAINER}, {', '.join(PRESETS)})")
    for key in ("probe_trials", "physics_budget"):  # the ranges of tabletop.settings.RANGES
        if key in raw:
            try:
                check_number(raw[key], key, key)
            except InputError as exc:
                raise fail(f"{where}.{key}", f"{exc.where}: {exc.message}") from None
    probe_trials = raw.get("probe_trials", 2)
    combiner = raw.get("combiner", "env-only")

    def check(field_name: str, call: Callable[[], object]) -> None:
        try:
            call()
        except InputError as exc:
            detail = f".{exc.where}" if exc.where and exc.where != combiner else ""
            raise fail(f"{where}.{field_name}{detail}", exc.message) from None

    check("combiner", lambda: make_combiner(combiner, {}))
    check("combiner_params", lambda: make_combiner(combiner, tables["combiner_params"]))
    check("trainer_params", lambda: make_trainer_params(trainer, tables["trainer_params"]))
    check("learning", lambda: learning_config(tables["learning"]))
    plugins = _plugins(raw, tables, where, fail)
    kb, kb_digest = _kb_files(raw.get("kb"), base_dir, where, fail)
    name = raw.get("name")  # last: a grid's name is made of its values, so a bad value is the real fault
    if not isinstance(name, str) or not _NAME_RE.fullmatch(name):
        raise fail(f"{where}.name", f"{toml_value(name)}: letters, digits and _ . , = + - only "
                                    "(it becomes a folder name)")
    if len(name) > MAX_CONDITION_NAME:
        raise fail(f"{where}.name", f"{len(name)} characters, more than {MAX_CONDITION_NAME} (it becomes part of "
                                    f"a folder name, with the scenario's name of at most {MAX_SCENARIO_NAME})")
    return Condition(name=name, trainer=trainer, combiner=combiner, physics=raw.get("physics"),
                     learn=raw.get("learn"), learner=raw.get("learner"), rule_source=raw.get("rule_source"),
                     physics_budget=raw.get("physics_budget"),
                     probe_trials=probe_trials, learning_params=tables["learning"],
                     trainer_params=tables["trainer_params"], combiner_params=tables["combiner_params"],
                     plugins=plugins, kb=kb, kb_digest=kb_digest)


def _kb_files(raw: Any, base_dir: Path, where: str, fail: Callable[[str, str], InputError]
              ) -> tuple[tuple[tuple[str, str, str], ...], str]:
    """A condition's ``kb``: a list of rule files, relative to the suite's folder, each read and checked now
    (an error names its file and line, as ``tabletop run --kb`` does), with their texts and their digest."""
    if raw is None:
        return (), ""
    if not isinstance(raw, list) or not raw or not all(isinstance(p, str) and p and "\0" not in p for p in raw):
        raise fail(f"{where}.kb", "must be a non-empty list of rule files")
    from kb.rules import kb_of_text, read_rule_text

    digest = hashlib.sha256()
    files = []
    for given in raw:
        path = str((Path(given) if Path(given).is_absolute() else base_dir / given).resolve())
        text = read_rule_text(path)
        kb_of_text(text, path)  # InputError naming the file and its line
        digest.update(text.encode())
        files.append((given, path, text))
    return tuple(files), digest.hexdigest()[:12]


def _plugins(raw: Mapping[str, Any], tables: Mapping[str, dict[str, Any]], where: str,
             fail: Callable[[str, str], InputError]) -> tuple[tuple[str, str], ...]:
    """A condition's ``plugins`` table, checked: known keys, ``"module:attribute"`` texts that import as a
    trainer function, a combiner or a learning function (``tabletop.plugins``), none of them beside the
    named choice or the parameters it replaces, and a trainer only with a combiner that hears it."""
    from feedback import make_combiner
    from tabletop.plugins import PLUGIN_KEYS, check, load_plugins

    table = raw.get("plugins", {})
    if not isinstance(table, dict):
        raise fail(f"{where}.plugins", "must be a table")
    replaced = {"trainer": ("trainer", "trainer_params"), "combiner": ("combiner", "combiner_params"),
                "learner": ("learner",)}
    for key, spec in table.items():
        if key not in PLUGIN_KEYS:
            raise fail(f"{where}.plugins.{key}", f"not a plug-in (known: {', '.join(PLUGIN_KEYS)})")
        if not isinstance(spec, str):
            raise fail(f"{where}.plugins.{key}", 'must be a "package.module:attribute" text')
        named = [k for k in replaced[key] if raw.get(k) is not None and raw.get(k) != {}]
        if named:
            raise fail(f"{where}.plugins.{key}", f"not with {named[0]} (a plug-in of your own is used as it is)")
    try:
        loaded = load_plugins(sorted(table.items()))
    except (ValueError, TypeError) as exc:
        raise fail(f"{where}.plugins", str(exc)) from None
    if loaded.trainer is not None:
        try:
            check(loaded, loaded.combiner or make_combiner(raw.get("combiner", "env-only"), {}))
        except InputError as exc:
            raise fail(f"{where}.plugins.trainer", exc.message) from None
    return tuple(sorted(table.items()))


__all__ = [
    "NO_TRAINER",
    "Condition",
    "RunSpec",
    "Suite",
    "bundled_suites",
    "load_suite",
    "resolve_suite_path",
    "run_id",
    "suite_from_dict",
]
