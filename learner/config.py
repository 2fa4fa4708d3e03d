"""Learning parameters (the scenario's optional ``[learning]`` table).

Defaults follow the paper where it gives a value (learning rate 0.01, discount
0.8, section 4.1) and are documented in docs/physics.md ("Scenario tables of this implementation") otherwise.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

from kb.errors import InputError


@dataclass(frozen=True)
class LearningConfig:
    alpha: float = 0.01
    """Q-learning rate (paper, section 4.1)."""
    gamma: float = 0.8
    """Discount factor (paper, section 4.1)."""
    episodes: int = 300
    """Q-learning episodes per scene (the scenario's scene and each variation)."""
    max_steps: int = 0
    """Step cap per episode; 0 means 3 x the number of blocks."""
    epsilon_start: float = 1.0
    """Exploration at the first episode (epsilon-greedy)."""
    epsilon_end: float = 0.05
    """Exploration after the decay."""
    epsilon_decay_fraction: float = 0.7
    """Share of the episodes over which epsilon falls linearly from start to end."""
    variations: int = 8
    """Extra scenes per learning phase, with block attributes drawn at random from ``[space]``
    (Algorithm 1's optional step); 0 learns on the scenario's own scene only."""
    threshold: float = 0.25
    """A row onto a block is a candidate forbidden put when its utility <= -threshold x the largest
    absolute utility of the rows onto blocks in the summed table (a relative threshold)."""
    max_literals: int = 3
    """Longest conjunction of attribute literals rule induction considers (the relational outcome model
    starts from two and lengthens up to this as failures need it: ``OutcomeModel.literal_bound``)."""
    verify_trials: int = 3
    """Physics trials a surprising success gets before it may block a general rule
    (see ``ClosedLoop._verify_surprises``); 1 turns verification off."""
    max_rounds: int = 3
    """Learn-revise-replan rounds before the loop gives up."""
    physics: str = "cached"
    """``cached`` (transition memory; only unseen transitions run in MuJoCo) or ``every-step``."""
    learn: str = "always"
    """``always`` (learn at least once) or ``after-failure`` (learn only when a plan fails)."""
    learner: str = ""
    """``relational`` (Q-values and outcomes kept by relational features, ``learner.relational``) or
    ``tabular`` (the paper's Q-learning over concrete states, ``learner.qlearning``); unset (``""``):
    relational, except with ``every-step`` physics, which is the tabular learner's mode (the paper as
    written). Read it through ``learner_kind``."""
    exploration: str = "focused"
    """Relational learner: ``focused`` (explore the puts that test the explanations of observed
    failures first, ``learner.exploration``) or ``epsilon`` (uniform)."""
    heed_advice: str = "where-failed"
    """Relational learner: when a trainer's "no" before a put (advice, ``feedback.Trainer.advise``) stops
    it: ``where-failed`` (only where physics has seen a put of the same moved and target attributes
    fail; elsewhere the "no" is heard, H learns from it, and physics tries the put, since a vetoed put
    is never evidence and heeding it there would withhold the failure its rule is learned from) or
    ``always``. The tabular learner always heeds."""
    adopt_rules: str = "after-phase"
    """Relational learner: when induced executability rules start to restrict the legal puts.
    ``after-phase`` (Algorithm 1's order: induction, with its refutation trials, at the end of each
    learning phase; the rules hold from the next plan and phase on) or ``at-checkpoints`` (besides, the
    rules induction gives from the evidence so far, at each progress checkpoint and after each scene,
    restrict the rest of the phase, without trials; the phase's induction then decides as before). The
    tabular learner adopts after the phase."""
    rule_source: str = "gated"
    """What rule induction learns from (docs/learner.md, "Ablations of the rule learner"): ``gated``
    (Algorithm 1's strongly negative rows that physics observed to fail; no rule covers a cell observed
    to succeed), ``physics`` (every cell physics observed to fail, no utility table; the same gate) or
    ``utility`` (Algorithm 1 as the paper writes it: the strongly negative rows alone; no rule covers a
    row of the table that is not one; no physics gate, no verification trials)."""
    rule_language: str = "state"
    """What a learned rule may read: ``state`` (the attributes of X and Y, their relations, and where Y
    stands: on the table or a block, the block below it, its level; CONTRACT section 2b) or
    ``attributes`` (the paper's language: the attributes of X and Y and their relations alone;
    evidence is then pooled over where the target stands)."""
    physics_budget: int = 0
    """MuJoCo puts learning may spend in a run (exploration and verification; plan executions are
    not counted); once spent, learning stops and the rules learned so far are kept. 0: no limit."""
    revise_known: str = "physics"
    """What physics may do to the known rules (docs/learner.md, "Revising known rules"): ``physics``
    (a known executability rule is tested on a few puts it forbids, within the physics budget, and a
    known rule physics contradicts is dropped and replaced by what induction learns; ``learner.revision``)
    or ``never`` (the paper's: known rules are facts, never tested)."""

    success_rates: str = "auto"
    """Whether outcomes are read as success rates (CONTRACT 2d, docs/learner.md "Uncertain outcomes"):
    ``on`` (cells physics makes succeed only sometimes get ``p_success`` rules instead of executability
    rules, trials go to the goal's least certain puts, plans take the most reliable way, and a failure
    the KB expected is met by replanning from the observed state), ``off`` (majority vote: a put is
    allowed or forbidden) or ``auto`` (``on`` when the scenario's ``[physics]`` varies outcomes: jitter,
    friction or mass variation; ``tabletop.settings`` resolves it)."""
    rate_trials: int = 60
    """With success rates on: physics trials per learning phase for the least certain puts of the
    plans that reach the goal (``learner.uncertainty``); within the physics budget."""
    rate_std: float = 0.1
    """With success rates on: the rate trials stop once the posterior standard deviation of every such
    put's cell is below this (``learner.uncertainty``)."""
    rate_model: str = "auto"
    """With success rates on: how trials become ``p_success`` rules: ``groups`` (the cells with enough
    trials each, grouped by rate and covered, ``learner.success_rates``), ``tree`` (a regression tree
    over the put's literals that pools cells with few trials each, ``learner.rate_tree``) or ``auto``
    (``tree`` with a survey, ``survey_trials`` above 0, whose trials are one or two per cell; else
    ``groups``)."""
    survey_trials: int = 0
    """With success rates on: physics trials per learning phase of puts of two blocks on the table
    anywhere in the attribute space, the goal's or not, where the rates are least known
    (``learner.survey``; 0: none). Within the physics budget."""
    replans: int = 2
    """With success rates on: replans from the observed state after a put the KB expected could fail
    (its success rate under 100 %) failed, per plan execution (execution monitoring)."""

    def __post_init__(self) -> None:
        """Every value checked as a ``[learning]`` table's is (``learning_config``): a config built by hand
        (``LearningConfig(learner="tabluar")``) is refused at once, not run as something else."""
        problem = _problem(self)
        if problem is not None:
            raise InputError("LearningConfig", *problem)

    @property
    def rate_tree(self) -> bool:
        """Whether success rates are learned by the tree (``rate_model``, ``auto`` resolved)."""
        return self.rate_model == "tree" or (self.rate_model == "auto" and self.survey_trials > 0)

    @property
    def learner_kind(self) -> str:
        """The learner that runs: ``relational`` or ``tabular``."""
        return self.learner or ("tabular" if self.physics == "every-step" else "relational")

    def step_cap(self, n_blocks: int) -> int:
        return self.max_steps or 3 * n_blocks

    def epsilon(self, episode: int) -> float:
        decay = max(1, int(self.episodes * self.epsilon_decay_fraction))
        frac = min(1.0, episode / decay)
        return self.epsilon_start + frac * (self.epsilon_end - self.epsilon_start)


# The modes of learning, named once (``tabletop.settings`` re-exports them beside the telemetry's).
PHYSICS_MODES = ("cached", "every-step")
LEARN_MODES = ("always", "after-failure")
LEARNERS = ("relational", "tabular")
EXPLORATIONS = ("focused", "epsilon")
RULE_SOURCES = ("gated", "physics", "utility")
RULE_LANGUAGES = ("state", "attributes")
REVISE_MODES = ("physics", "never")
SUCCESS_RATE_MODES = ("auto", "on", "off")
HEED_MODES = ("where-failed", "always")
ADOPT_MODES = ("after-phase", "at-checkpoints")
RATE_MODELS = ("auto", "groups", "tree")
_CHOICES = {"heed_advice": HEED_MODES, "adopt_rules": ADOPT_MODES, "success_rates": SUCCESS_RATE_MODES, "rate_model": RATE_MODELS, "physics": PHYSICS_MODES, "learn": LEARN_MODES, "learner": LEARNERS, "exploration": EXPLORATIONS,
            "rule_source": RULE_SOURCES, "rule_language": RULE_LANGUAGES, "revise_known": REVISE_MODES}


# The range of every number of the [learning] table, (low, high), both included (alpha excludes 0):
# the one place they are stated; docs/limits.md ("Input files and numbers") says why each bound.
RANGES: dict[str, tuple[float, float]] = {
    "alpha": (0.0, 1.0),
    "gamma": (0.0, 1.0),
    "episodes": (1, 10**6),
    "max_steps": (0, 10_000),
    "epsilon_start": (0.0, 1.0),
    "epsilon_end": (0.0, 1.0),
    "epsilon_decay_fraction": (0.0, 1.0),
    "variations": (0, 1_000),
    "threshold": (0.0, 1.0),
    "max_literals": (1, 10),
    "verify_trials": (0, 100),
    "max_rounds": (1, 100),
    "physics_budget": (0, 10**7),
    "rate_trials": (0, 10**5),
    "rate_std": (0.0, 0.5),
    "survey_trials": (0, 10**5),
    "replans": (0, 100),
}
_OPEN_LOW = {"alpha"}  # a learning rate of 0 learns nothing


def _problem(config: LearningConfig) -> tuple[str, str] | None:
    """The first field of ``config`` whose value is of the wrong kind, not a choice or out of range, as
    (field, message); None for a sound config."""
    for f in fields(config):
        value, default = getattr(config, f.name), f.default
        kind = type(default)
        if isinstance(value, bool) != isinstance(default, bool) or not (
                isinstance(value, kind) or (kind is float and isinstance(value, int))):
            return f.name, f"{_spell(value)} is not a valid {kind.__name__}"
        if (problem := _value_problem(f.name, value, _spell(value))) and not (f.name == "learner" and value == ""):
            return f.name, problem  # learner "" is the default: chosen by the physics mode
    if config.learner == "relational" and config.physics == "every-step":
        return "physics", ("every-step physics is the tabular learner's mode (the relational learner keeps "
                           "outcomes by features): use learner = tabular")
    return None


def _value_problem(key: str, value: Any, shown: str) -> str | None:
    """What is wrong with ``value`` of ``key`` (``shown`` as the user wrote it): not one of the choices, or
    outside the range; None when nothing is. One check for a table (``learning_config``) and a config."""
    if key in _CHOICES and value not in _CHOICES[key]:
        return f"{shown} is not one of {', '.join(_CHOICES[key])}"
    if key in RANGES and not in_range(key, value):  # nan is in no range
        return f"{shown} is outside {range_text(key)}"
    return None


def range_text(key: str) -> str:
    """``[1, 1000000]`` or ``(0, 1]``: the range of a learning parameter as error messages give it."""
    low, high = RANGES[key]
    return f"{'(' if key in _OPEN_LOW else '['}{low}, {high}]"


def in_range(key: str, value: float) -> bool:
    low, high = RANGES[key]
    return (value > low if key in _OPEN_LOW else value >= low) and value <= high


def _spell(value: Any) -> str:
    from kb.errors import toml_value

    return toml_value(value)


def parse_assignments(items: Iterable[str], flag: str) -> dict[str, Any]:
    """``KEY=VALUE`` strings (a benchmark's repeatable ``--learning-param``) as a ``[learning]`` table for
    ``learning_config``: each VALUE read as a TOML value, a bare word as a string. ``InputError`` naming
    ``flag`` on an item without ``=`` or key."""
    import tomllib

    table: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise InputError(flag, repr(item), "expected KEY=VALUE")
        try:
            value = tomllib.loads(f"v = {raw}")["v"]
        except tomllib.TOMLDecodeError:
            value = raw.strip()  # a bare word: a string
        table[key.strip()] = value
    return table


def learning_config(params: Mapping[str, Any], *, source: str = "[learning]", base: LearningConfig | None = None
                    ) -> LearningConfig:
    """A config from a TOML table (typed values: ``episodes = "100"`` is refused); ``InputError`` on bad keys or
    values, each number checked against ``RANGES``."""
    base = base or LearningConfig()
    known = {f.name: f for f in fields(LearningConfig)}
    changes: dict[str, Any] = {}
    for key, raw in params.items():
        if key not in known:
            raise InputError(source, key, f"unknown learning parameter (known: {', '.join(known)})")
        kind = type(getattr(base, key))
        try:
            if isinstance(raw, bool) or isinstance(raw, str) != (kind is str):
                raise ValueError  # true/false is no number; TOML values come typed ("100" is text)
            if kind is int and isinstance(raw, float) and not raw.is_integer():
                raise ValueError  # 10.5, inf and nan are no whole numbers
            value = kind(raw)
        except (TypeError, ValueError, OverflowError):
            raise InputError(source, key, f"{_spell(raw)} is not a valid {kind.__name__}") from None
        if (problem := _value_problem(key, value, _spell(raw))) is not None:
            raise InputError(source, key, problem)
        changes[key] = value
    try:
        return replace(base, **changes)  # the checks across fields (``_problem``)
    except InputError as exc:
        raise InputError(source, exc.where, exc.message) from None
