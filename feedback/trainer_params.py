"""The simulated trainer's parameters, its named presets, and their parsing.

Every field of ``TrainerParams`` is one documented way in which a real person's
feedback departs from an ideal teacher's. The dataclass defaults switch every
irrationality off (an ideal, attentive, consistent, immediate, far-sighted
trainer that knows no hidden rule); the presets in ``PRESETS`` switch them on in
the spirit of B-Pref's simulated teachers (Lee et al. 2021), which model
stochastic, mistaken, myopic, skipping and indifferent teachers.

References (cited by short name in the field docs):

- Griffith, Subramanian, Scholz, Isbell & Thomaz 2013, *Policy Shaping:
  Integrating Human Feedback with Reinforcement Learning*, NeurIPS 26: feedback
  likelihood L and consistency C.
- Knox & Stone 2009, *Interactively Shaping Agents via Human Reinforcement: The
  TAMER Framework*, K-CAP: human feedback arrives late; credit assignment spreads
  one signal over the recent steps it may have been meant for.
- Knox, Glass, Love, Maddox & Stone 2012, *How Humans Teach Agents: A New
  Experimental Perspective*, IJSR 4(4): trainers give less feedback as training
  goes on (fatigue).
- Thomaz & Breazeal 2008, *Teachable Robots: Understanding Human Teaching
  Behavior to Build More Effective Robot Learners*, AIJ 172: people give far more
  positive than negative feedback (positive bias), also to encourage.
- Lee, Smith, Dragan & Abbeel 2021, *B-Pref: Benchmarking Preference-Based
  Reinforcement Learning*, NeurIPS Datasets & Benchmarks: simulated teachers that
  skip, make mistakes and are myopic.
- Cederborg, Grover, Isbell & Thomaz 2015, *Policy Shaping with Human Teachers*,
  IJCAI: real teachers are silent on a large share of steps.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from feedback.coerce import ParamError, to_bool, to_float, to_index_set, to_int, to_probability, toml_value
from kb.errors import InputError

DEFAULT_PRESET = "non-expert"


@dataclass(frozen=True)
class TrainerParams:
    """How one simulated trainer gives feedback. Frozen; build variants with ``dataclasses.replace``."""

    feedback_probability: float = 1.0
    """Probability that the trainer gives feedback on a step it has an opinion about
    (before fatigue): Griffith et al. 2013's likelihood L. Real teachers are silent on
    many steps (Cederborg et al. 2015); B-Pref's "skip" teacher."""

    fatigue: float = 0.0
    """Fraction by which the feedback probability shrinks after each observed step:
    after n steps it is ``L * (floor + (1 - floor) * (1 - fatigue) ** n)``. Trainers give
    less feedback as a session goes on (Knox et al. 2012)."""

    fatigue_floor: float = 0.0
    """Fraction of L that fatigue never takes away (a tired person still reacts now and
    then). 0 lets the rate decay towards zero."""

    consistency: float = 1.0
    """Probability that a judged signal has the right sign: Griffith et al. 2013's C
    (B-Pref's "mistake" teacher flips a label with probability 1 - C). Below 0.5 the
    trainer is adversarial: more often wrong than right."""

    delay_min: int = 0
    """Smallest delay, in observed steps, between the step judged and the signal's
    arrival; the delay of each signal is uniform on ``[delay_min, delay_max]``.
    Human feedback arrives late (Knox & Stone 2009)."""

    delay_max: int = 0
    """Largest delay in observed steps (see ``delay_min``)."""

    credit_window: int = 1
    """Number of most recent observed steps (ending at the step of arrival) over which
    one signal's credit is spread uniformly, TAMER's credit assignment (Knox & Stone
    2009): the learner cannot know which step a late signal meant, so each step in
    the window gets ``sign / window``. With ``credit_window > delay_max`` the judged
    step is always among them. 1 credits only the step of arrival."""

    bias: float = 0.0
    """Leaning towards one sign, in [-1, 1]: on any attended step, with probability
    ``|bias|`` the trainer gives ``sign(bias)`` whatever it judged, also on steps it
    would otherwise be silent about (encouragement or grumbling). People give far more
    positive than negative feedback (Thomaz & Breazeal 2008)."""

    myopia: float = 0.0
    """Probability, per step, that the trainer judges only the immediate outcome (the
    put failed / the goal holds) and not the progress towards the goal: B-Pref's
    myopic teacher (Lee et al. 2021). 1 is a fully myopic trainer."""

    equal: float = 0.0
    """Probability, per step judged only by its progress (closer to the goal or farther), that
    the trainer sees no difference worth a press and stays silent: B-Pref's "equal" teacher
    (Lee et al. 2021), which states no preference when two segments' returns are close,
    calibrated per step (one put's progress is the small difference; a failure or the goal is not)."""

    advice: float = 0.0
    """Advice before the act: probability that the trainer, watching the robot about to make a
    put, speaks up about it (before fatigue, which tires advice as it tires feedback). A person
    standing at the table says "no" to a put it believes will fail: what physics alone does
    (it has watched blocks before) and the hidden rules it knows. The robot then does not make
    that put; a vetoed put runs no physics and is never evidence for rule induction, but the
    learner's human model takes the "no" as a -1 label (``docs/feedback.md``, "Advice before the act")."""

    advice_consistency: float = 1.0
    """Probability that advice, when given, is right: a "no" to a put the trainer believes will
    fail, and silence about one it believes will succeed. With ``1 - advice_consistency`` it gets
    it wrong: it lets a doomed put go, or says "no" to a good one."""

    knowledge: tuple[int, ...] | str = ()
    """Which of the scenario's hidden rules the trainer knows: indices into its
    ``[rules] hidden`` list, or ``"all"``. The caller turns them into the ``forbidden``
    callback (``known_rules`` resolves them); a put a known rule forbids gets -1.
    The seed paper's participants are non-experts who may know some of the rules."""

    certain_of_knowledge: bool = True
    """A put forbidden by a rule the trainer knows is judged without mistakes or bias:
    C models uncertainty about what is right, and a person who knows the rule is not
    uncertain. Sparsity and delay still apply. (A modelling choice of this benchmark.)"""

    def __post_init__(self) -> None:
        for name, check in _CHECKS.items():
            message = check(getattr(self, name))
            if message:
                raise ParamError(name, message)
        if self.delay_max < self.delay_min:
            raise ParamError("delay_max", f"must be >= delay_min ({self.delay_min}), got {self.delay_max}")
        if isinstance(self.knowledge, str):
            if self.knowledge != "all":
                raise ParamError("knowledge", f"expected \"all\" or rule indices, got {toml_value(self.knowledge)}")
        else:
            object.__setattr__(self, "knowledge", tuple(sorted(set(self.knowledge))))
            if any(not isinstance(i, int) or isinstance(i, bool) or i < 0 for i in self.knowledge):
                raise ParamError("knowledge", f"rule indices are integers >= 0, got {toml_value(list(self.knowledge))}")

    def attention_at(self, observed: int) -> float:
        """The share of attention fatigue leaves after ``observed`` steps (1 when rested)."""
        decay = (1.0 - self.fatigue) ** observed
        return self.fatigue_floor + (1.0 - self.fatigue_floor) * decay

    def probability_at(self, observed: int) -> float:
        """The feedback probability after ``observed`` steps (fatigue applied)."""
        return self.feedback_probability * self.attention_at(observed)

    @property
    def delay_mean(self) -> float:
        """Mean delay of a signal, in observed steps."""
        return (self.delay_min + self.delay_max) / 2.0

    def known_rules(self, n_hidden: int, *, source: str = "--trainer-param") -> tuple[int, ...]:
        """The known hidden-rule indices for a scenario with ``n_hidden`` hidden rules.

        Raises ``InputError`` when an index is out of range.
        """
        if self.knowledge == "all":
            return tuple(range(n_hidden))
        bad = [i for i in self.knowledge if i >= n_hidden]
        if bad:
            raise InputError(source, "knowledge",
                             f"rule index {bad[0]} out of range: the scenario has {n_hidden} hidden rule(s)")
        return tuple(self.knowledge)

    def as_dict(self) -> dict[str, object]:
        """Plain values for summaries and results files."""
        values = dataclasses.asdict(self)
        values["knowledge"] = self.knowledge if isinstance(self.knowledge, str) else list(self.knowledge)
        return values


# The range of every number of a trainer, (low, high), both included except where _OPEN_HIGH says: the one
# place they are stated; docs/limits.md ("Input files and numbers") says why each bound. Delays and the
# credit window are counted in observed steps: a run observes a few thousand, so a delay of more than
# 1,000 steps is feedback that never arrives.
MAX_DELAY_STEPS = 1_000
RANGES: dict[str, tuple[float, float]] = {
    "feedback_probability": (0.0, 1.0),
    "fatigue": (0.0, 1.0),
    "fatigue_floor": (0.0, 1.0),
    "consistency": (0.0, 1.0),
    "delay_min": (0, MAX_DELAY_STEPS),
    "delay_max": (0, MAX_DELAY_STEPS),
    "credit_window": (1, MAX_DELAY_STEPS),
    "bias": (-1.0, 1.0),
    "myopia": (0.0, 1.0),
    "equal": (0.0, 1.0),
    "advice": (0.0, 1.0),
    "advice_consistency": (0.0, 1.0),
}
_OPEN_HIGH = {"fatigue"}  # a fatigue of 1 silences the trainer after one step


def _range_check(name: str) -> Callable[[object], str]:
    low, high = RANGES[name]
    close = ")" if name in _OPEN_HIGH else "]"

    wanted = (f"must be >= {low} and <= {high}" if isinstance(low, int) and isinstance(high, int)
              else f"must lie in [{low:g}, {high:g}{close}")

    def check(value: object) -> str:
        ok = low <= value < high if name in _OPEN_HIGH else low <= value <= high  # type: ignore[operator]
        return "" if ok else f"{wanted}, got {toml_value(value)}"

    return check


_CHECKS: dict[str, Callable[[object], str]] = {name: _range_check(name) for name in RANGES}

_PARSERS: dict[str, Callable[[object], object]] = {
    "feedback_probability": to_float,
    "fatigue": to_float,
    "fatigue_floor": to_float,
    "consistency": to_float,
    "delay_min": to_int,
    "delay_max": to_int,
    "credit_window": to_int,
    "bias": to_float,
    "myopia": to_probability,
    "equal": to_probability,
    "advice": to_probability,
    "advice_consistency": to_probability,
    "knowledge": to_index_set,
    "certain_of_knowledge": to_bool,
}

ALIASES: dict[str, tuple[str, ...]] = {
    "delay": ("delay_min", "delay_max"),  # delay=2: every signal exactly 2 steps late
    "L": ("feedback_probability",),
    "C": ("consistency",),
}
"""Short names accepted in overrides, each setting the listed fields to one value."""

COMPLEMENTS: dict[str, str] = {
    "skip": "feedback_probability",  # B-Pref's skip rate: silent on a step with this probability
    "mistake": "consistency",        # B-Pref's mistake rate: a judged signal's sign flipped
}
"""B-Pref's names (Lee et al. 2021) for the complements of two fields: ``skip = 0.3`` sets
``feedback_probability = 0.7``, ``mistake = 0.1`` sets ``consistency = 0.9``."""

PRESETS: dict[str, TrainerParams] = {
    # Griffith et al. 2013's ideal trainer; knows every hidden rule.
    "oracle": TrainerParams(knowledge="all"),
    # The default: a well-meaning non-expert. Gives feedback on half the steps it has an
    # opinion about and tires slowly, is right 80% of the time, sometimes a step late,
    # leans a little positive, judges only the outcome a quarter of the time.
    # It speaks up before a put it believes will fail as often and as reliably as it gives feedback.
    "non-expert": TrainerParams(feedback_probability=0.5, fatigue=0.002, fatigue_floor=0.2, consistency=0.8,
                                delay_min=0, delay_max=1, credit_window=2, bias=0.1, myopia=0.25,
                                advice=0.5, advice_consistency=0.8),
    # Rare but right: Griffith et al.'s reduced-frequency condition.
    "sparse": TrainerParams(feedback_probability=0.1),
    # Always there, barely better than chance: Griffith et al.'s reduced-consistency condition.
    "noisy": TrainerParams(feedback_probability=1.0, consistency=0.55),
    # Tires fast, reacts late, looks only at outcomes: B-Pref's skipping, myopic teacher.
    "lazy": TrainerParams(feedback_probability=0.4, fatigue=0.01, fatigue_floor=0.1, consistency=0.8,
                          delay_min=1, delay_max=2, credit_window=3, myopia=1.0),
    # Praises a lot, as Thomaz & Breazeal's participants did.
    "biased": TrainerParams(feedback_probability=0.5, consistency=0.8, bias=0.5),
    # More often wrong than right (consistency well below 0.5).
    "adversarial": TrainerParams(feedback_probability=0.5, consistency=0.2, advice=0.5, advice_consistency=0.2),
    # Single irrationalities, for ablations.
    "delayed": TrainerParams(delay_min=1, delay_max=3, credit_window=4),
    "myopic": TrainerParams(myopia=1.0),
    # B-Pref's scripted teachers (Lee et al. 2021), calibrated per step at B-Pref's own rates: each
    # departs from the ideal trainer in one way.
    "skip": TrainerParams(feedback_probability=0.9),     # skips 10% of the steps (B-Pref's skip)
    "equal": TrainerParams(equal=0.1),                   # no preference on 10% of the progress steps
    "mistake": TrainerParams(consistency=0.9),           # flips 10% of its labels (B-Pref's mistake)
    # Cederborg et al. 2015: real teachers left about 30% of the steps without feedback; otherwise
    # the non-expert.
    "cederborg": TrainerParams(feedback_probability=0.7, fatigue=0.002, fatigue_floor=0.2, consistency=0.8,
                               delay_min=0, delay_max=1, credit_window=2, bias=0.1, myopia=0.25,
                               advice=0.7, advice_consistency=0.8),
}


def targets_of(key: str) -> tuple[str, ...]:
    """The fields an override named ``key`` sets: an alias's, a complement's, or its own."""
    return ALIASES.get(key, (COMPLEMENTS.get(key, key),))


def merged_overrides(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` overridden by ``over`` (a scenario's ``[trainer]`` table by a run's parameters), field by
    field under whatever name sets it: ``feedback_probability`` in ``over`` replaces ``L`` in ``base``,
    and ``delay_min`` replaces half of ``delay`` (its ``delay_max`` stays)."""
    taken = {t for key in over for t in targets_of(key)}
    kept: dict[str, Any] = {}
    for key, value in base.items():
        targets = targets_of(key)
        if taken.isdisjoint(targets):
            kept[key] = value
        elif key in ALIASES:  # an alias sets each of its fields to the same value: keep the untouched ones
            kept.update({t: value for t in targets if t not in taken})
    return {**kept, **over}


def make_trainer_params(preset: str | None, overrides: Mapping[str, str | float | int | bool], *,
                        preset_source: str = "--trainer", source: str = "--trainer-param") -> TrainerParams:
    """The named preset (``non-expert`` when ``None``) with single parameters overridden.

    ``overrides`` come as strings from the CLI (``"0.7"``, ``"true"``, ``"[0,1]"``) or
    typed from a TOML ``[trainer]`` table; short names in ``ALIASES`` are accepted.
    Raises ``InputError(preset_source, preset, ...)`` for an unknown preset and
    ``InputError(source, name, ...)`` for an unknown parameter or a bad value (pass
    the scenario file as ``source`` for values read from it).
    """
    name = DEFAULT_PRESET if preset is None else preset
    if not isinstance(name, str):  # a TOML list or table: not a name, and unhashable
        raise InputError(preset_source, "", f"expected a preset name, got {toml_value(name)}")
    if name not in PRESETS:
        raise InputError(preset_source, name, f"unknown trainer preset; choose one of {', '.join(PRESETS)}")
    fields: dict[str, object] = {}
    set_by: dict[str, str] = {}  # field -> the override that set it
    for key, raw in overrides.items():
        targets = targets_of(key)
        if targets[0] not in _PARSERS:
            known = ", ".join([*_PARSERS, *ALIASES, *COMPLEMENTS])
            raise InputError(source, key, f"unknown trainer parameter; known: {known}")
        other = next((set_by[t] for t in targets if t in set_by), None)
        if other is not None:  # L = 0.3 and feedback_probability = 0.9: which one was meant?
            raise InputError(source, key, f"sets {', '.join(targets)} as {other} does; give one of them")
        set_by.update(dict.fromkeys(targets, key))
        try:
            value = _PARSERS[targets[0]](raw)
        except ValueError as exc:
            raise InputError(source, key, str(exc)) from None
        if key in COMPLEMENTS:
            if not 0.0 <= value <= 1.0:  # nan is in no range
                raise InputError(source, key, f"must lie in [0, 1], got {toml_value(value)}")
            value = 1.0 - value
        for target in targets:
            fields[target] = value
    try:
        return dataclasses.replace(PRESETS[name], **fields)
    except ParamError as exc:
        where = exc.field if exc.field in overrides else next(
            (k for k, t in [*ALIASES.items(), *((c, (f,)) for c, f in COMPLEMENTS.items())]
             if k in overrides and exc.field in t), exc.field)
        raise InputError(source, where, exc.message) from None
