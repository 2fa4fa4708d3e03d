"""Ways to combine the environment's reward R with the human-feedback model H.

A Q-learner asks its combiner three things per step: the reward in the target
(``target_reward``), the values maximised over in the target (``bootstrap_values``),
and the behaviour policy over the legal actions (``action_probabilities``); the
update is

    Q(s,a) += alpha * (target_reward(R, H(s,a))
                       + gamma * max(bootstrap_values(Q(s'), H(s'))) - Q(s,a)).

Sources:

- Knox & Stone 2010, *Combining Manual Feedback with Subsequent MDP Reward Signals
  for Reinforcement Learning*, AAMAS, and Knox & Stone 2012, *Reinforcement Learning
  from Simultaneous Human and MDP Reward*, AAMAS: reward shaping (R + beta H),
  Q-augmentation (Q + beta H in learning and acting), action biasing (Q + beta H in
  action choice only), control sharing (follow argmax H with probability beta), with
  the weight annealed over episodes so that the MDP reward takes over.
- Knox & Stone 2009 (TAMER): learning from H alone.
- Griffith et al. 2013, *Policy Shaping*, NeurIPS: feedback as direct policy labels,
  P(a optimal) = C^Delta / (C^Delta + (1 - C)^Delta), multiplied with the agent's policy.
- Sridharan 2011, *Augmented Reinforcement Learning for Interaction with Non-Expert
  Humans in Agent Domains*, ICMLA (cited by the seed paper): estimating the relative
  reliability of human and environmental feedback online; the ``adaptive`` combiner
  weighs H by how often its sign has agreed with the environment's reward.

The weight of H: H lies in [-1, 1], the environment's rewards in [-100, 100]. Reward shaping,
Q-augmentation, action biasing and ``adaptive`` take ``beta`` relative to the reward magnitude by
default (``beta_relative = true``: H enters as ``beta * 100 * H``), so that the trainer can move a
decision; ``beta_relative = false`` is Knox & Stone's absolute form. Control sharing's ``beta`` is a
probability and policy shaping has none.

Exploration: ``action_probabilities`` takes an optional ``explore`` distribution for its epsilon
part (uniform when absent); the relational learner passes its explorer's choice there, so policy
shaping's feedback labels weigh exploratory puts too (Griffith et al. multiply the whole policy).

Combiners are small mutable objects (their annealed weight and agreement counts
change during a run); their parameters are dataclass fields with defaults.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from feedback.coerce import ParamError, to_bool, to_float
from feedback.policies import boltzmann, epsilon_greedy, feedback_optimality, greedy
from kb.errors import InputError

Array = NDArray[np.float64]
"""Values aligned with the legal actions of one state."""

MAX_BETA = 10_000
"""Largest ``beta``: relative, a "no" weighed as 10,000 failures, far beyond any decision it can move;
``beta * 100 * H`` stays finite (``beta = 1e308`` overflowed to nan in the first update)."""
MAX_PRIOR = 10**6
"""Largest ``adaptive`` ``prior`` (pseudo-counts of agreement): a million would outweigh any run's comparisons."""

COMBINERS: tuple[str, ...] = ("env-only", "human-only", "reward-shaping", "q-augmentation", "action-biasing",
                              "control-sharing", "policy-shaping", "adaptive")


def _aligned(q: Array, *others: Array) -> tuple[Array, ...]:
    arrays = tuple(np.asarray(a, dtype=float) for a in (q, *others))
    if arrays[0].ndim != 1 or len(arrays[0]) == 0:
        raise ValueError(f"expected a non-empty 1-D array of action values, got shape {arrays[0].shape}")
    if any(a.shape != arrays[0].shape for a in arrays[1:]):
        raise ValueError(f"arrays not aligned: shapes {[a.shape for a in arrays]}")
    return arrays


@dataclass
class Combiner:
    """Base class; its defaults are the environment-only behaviour.

    Target reward R, bootstrap over Q, epsilon-greedy on Q; ``observe`` does
    nothing; ``end_episode`` counts the episodes of the current learning run (which drives
    annealing in subclasses) and ``start_learning`` sets the count back to zero.
    """

    name: ClassVar[str] = "base"
    uses_feedback: ClassVar[bool] = True
    """False only for ``env-only``: the learner may skip the trainer entirely."""

    episodes: int = field(default=0, init=False)
    reward_scale: float = field(default=1.0, init=False)

    def target_reward(self, env_reward: float, h: float) -> float:
        """The reward in the Q-learning target."""
        return env_reward

    def bootstrap_values(self, q: Array, h: Array) -> Array:
        """The values over the next state's actions whose maximum enters the target."""
        (q,) = _aligned(q)
        return q

    def action_probabilities(self, q: Array, h: Array, delta: Array, epsilon: float,
                             explore: Array | None = None) -> Array:
        """The behaviour policy over the legal actions (arrays aligned with them)."""
        q, h, delta = _aligned(q, h, delta)
        return epsilon_greedy(q, epsilon, explore)

    def observe(self, env_reward: float, h: float, had_feedback: bool) -> None:
        """Called once per physics-executed learning step with the step's env reward and H(s, a)."""

    def start_learning(self, reward_scale: float = 1.0) -> None:
        """Called when a Q-learning run starts (one per scene and round): the annealing schedule
        restarts with it, as the exploration schedule does. What a combiner learned about the
        trainer (``adaptive``'s agreement counts) is kept: it is the same trainer.

        ``reward_scale`` is the magnitude of the environment's rewards (the learner passes
        ``learner.protocol.REWARD_SCALE``, 100): a relative ``beta`` is measured in it."""
        if not reward_scale > 0:
            raise ValueError(f"reward_scale must be > 0, got {reward_scale}")
        self.reward_scale = reward_scale
        self.episodes = 0

    def end_episode(self) -> None:
        """Called after each episode: advances the annealing schedule."""
        self.episodes += 1

    def describe(self) -> dict[str, object]:
        """Name, parameters and current state, for summaries."""
        values: dict[str, object] = {"name": self.name}
        values.update({f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.init})
        values["episodes"] = self.episodes
        return values

    @classmethod
    def parameters(cls) -> tuple[str, ...]:
        """The parameter names ``make_combiner`` accepts for this combiner."""
        return tuple(f.name for f in dataclasses.fields(cls) if f.init)


@dataclass
class EnvOnly(Combiner):
    """Ignore the human: plain Q-learning on the environment's reward (the baseline)."""

    name: ClassVar[str] = "env-only"
    uses_feedback: ClassVar[bool] = False


@dataclass
class HumanOnly(Combiner):
    """TAMER-like (Knox & Stone 2009): the reward is H, and actions are chosen epsilon-greedily on H."""

    name: ClassVar[str] = "human-only"

    def target_reward(self, env_reward: float, h: float) -> float:
        return h

    def action_probabilities(self, q: Array, h: Array, delta: Array, epsilon: float,
                             explore: Array | None = None) -> Array:
        q, h, delta = _aligned(q, h, delta)
        return epsilon_greedy(h, epsilon, explore)


@dataclass
class _Annealed(Combiner):
    """A combiner with weight ``beta`` annealed per episode: ``beta_now = beta * beta_decay ** episodes``."""

    beta: float = 1.0
    """Weight of H (Knox & Stone 2010, 2012)."""
    beta_decay: float = 0.99
    """Multiplicative decay of beta after each episode, so that the MDP reward takes over
    (Knox & Stone anneal the combination weight); 1 keeps beta constant."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.beta <= MAX_BETA:
            raise ParamError("beta", f"must lie in [0, {MAX_BETA:,}], got {self.beta}")
        if not 0.0 < self.beta_decay <= 1.0:
            raise ParamError("beta_decay", f"must lie in (0, 1], got {self.beta_decay}")

    @property
    def beta_now(self) -> float:
        return self.beta * self.beta_decay ** self.episodes

    def describe(self) -> dict[str, object]:
        return {**super().describe(), "beta_now": self.beta_now}


@dataclass
class _Weighted(_Annealed):
    """An annealed combiner that adds ``beta`` H to a reward or a value.

    H lies in [-1, 1] and the environment's rewards are +-100 (goal, failure): an absolute
    ``beta = 1`` makes the trainer a tie-breaker. By default ``beta`` is therefore relative to the
    reward magnitude: H enters as ``beta_now * reward_scale * H``, so ``beta = 1`` weighs a
    trainer's "no" like a failure and its "yes" like the goal. ``beta_relative = false`` keeps
    Knox & Stone's absolute form (``beta_now * H``).
    """

    beta_relative: bool = True
    """Measure ``beta`` in units of the environment's reward magnitude (true) or absolutely (false)."""

    @property
    def h_weight(self) -> float:
        """The factor H is multiplied by now: annealed beta, in reward units when relative."""
        return self.beta_now * (self.reward_scale if self.beta_relative else 1.0)

    def describe(self) -> dict[str, object]:
        return {**super().describe(), "h_weight": self.h_weight}


@dataclass
class RewardShaping(_Weighted):
    """Knox & Stone 2010/2012 reward shaping: the target uses R + beta H; acting is epsilon-greedy on Q."""

    name: ClassVar[str] = "reward-shaping"

    def target_reward(self, env_reward: float, h: float) -> float:
        return env_reward + self.h_weight * h


@dataclass
class QAugmentation(_Weighted):
    """Knox & Stone 2012 Q-augmentation: Q + beta H both in the target's max and in action choice.

    Bootstrapping through ``max(Q + beta H)`` adds the trainer's reward of the *next* put to every
    target, so puts the trainer likes earn it over and over around a cycle (Ng et al. 1999's positive
    circuits): on scale-6 seed 1 with the non-expert and a relative beta, the late episodes put one
    block on another and back (both liked, Q about 11-12 each) until the step cap. ``look_ahead``
    makes beta H a potential over puts instead (Wiewiora, Cottrell & Elkan 2003, look-ahead advice):
    the target's reward is ``R - beta H(s, a)``, so the human terms of a path telescope and a cycle
    earns none; Q learns ``Q* - beta H`` and acting on ``Q + beta H`` follows the environment's
    values. It is off by default (Knox & Stone's form), because on the benchmark it does not help:
    ``bench_feedback.py --scenarios scale-6 --seeds 5 --combiners q-augmentation`` gave trials to the
    rules 60.8 vs 39.0, physics trials 122 vs 93, rule F1 0.94 vs 1.00 (docs/feedback.md)."""

    name: ClassVar[str] = "q-augmentation"
    look_ahead: bool = False
    """Treat beta H as a potential over puts (Wiewiora et al. 2003), not as a reward earned per put."""

    def target_reward(self, env_reward: float, h: float) -> float:
        return env_reward - self.h_weight * h if self.look_ahead else env_reward

    def bootstrap_values(self, q: Array, h: Array) -> Array:
        q, h = _aligned(q, h)
        return q + self.h_weight * h

    def action_probabilities(self, q: Array, h: Array, delta: Array, epsilon: float,
                             explore: Array | None = None) -> Array:
        q, h, delta = _aligned(q, h, delta)
        return epsilon_greedy(q + self.h_weight * h, epsilon, explore)


@dataclass
class ActionBiasing(_Weighted):
    """Knox & Stone 2012 action biasing: Q + beta H in action choice only; Q learns from R alone."""

    name: ClassVar[str] = "action-biasing"

    def action_probabilities(self, q: Array, h: Array, delta: Array, epsilon: float,
                             explore: Array | None = None) -> Array:
        q, h, delta = _aligned(q, h, delta)
        return epsilon_greedy(q + self.h_weight * h, epsilon, explore)


@dataclass
class ControlSharing(_Annealed):
    """Knox & Stone 2012 control sharing: with probability beta follow argmax H, else epsilon-greedy Q.

    Only in states with feedback (some action has H != 0 or Delta != 0); elsewhere
    plain epsilon-greedy on Q. ``beta`` is a probability here.
    """

    name: ClassVar[str] = "control-sharing"
    beta: float = 0.5
    """Probability of following argmax H (Knox & Stone 2012), annealed by ``beta_decay``."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.beta > 1.0:
            raise ParamError("beta", f"is a probability here and must lie in [0, 1], got {self.beta}")

    def action_probabilities(self, q: Array, h: Array, delta: Array, epsilon: float,
                             explore: Array | None = None) -> Array:
        q, h, delta = _aligned(q, h, delta)
        q_policy = epsilon_greedy(q, epsilon, explore)
        if not (np.any(h != 0) or np.any(delta != 0)):
            return q_policy
        beta = self.beta_now
        return beta * greedy(h) + (1.0 - beta) * q_policy


@dataclass
class PolicyShaping(Combiner):
    """Griffith et al. 2013 policy shaping (Advise): feedback as labels on the policy.

    ``pi(a) ~ pi_Q(a) * C^Delta(a) / (C^Delta(a) + (1 - C)^Delta(a))``, renormalised,
    where ``pi_Q`` is epsilon-greedy (or Boltzmann) on Q and C the assumed consistency.
    Q itself learns from R alone. No annealing: the feedback's weight comes from Delta.
    """

    name: ClassVar[str] = "policy-shaping"
    consistency: float = 0.8
    """The learner's estimate of the trainer's consistency C (Griffith et al. 2013)."""
    q_policy: str = "epsilon-greedy"
    """The Q policy multiplied with the feedback policy: ``epsilon-greedy`` or ``boltzmann``."""
    temperature: float = 1.0
    """Boltzmann temperature (only with ``q_policy = boltzmann``)."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.consistency <= 1.0:
            raise ParamError("consistency", f"must lie in [0, 1], got {self.consistency}")
        if self.q_policy not in ("epsilon-greedy", "boltzmann"):
            raise ParamError("q_policy", f"must be epsilon-greedy or boltzmann, got {self.q_policy!r}")
        if self.temperature <= 0:
            raise ParamError("temperature", f"must be > 0, got {self.temperature}")

    def action_probabilities(self, q: Array, h: Array, delta: Array, epsilon: float,
                             explore: Array | None = None) -> Array:
        q, h, delta = _aligned(q, h, delta)
        if self.q_policy == "epsilon-greedy":
            q_policy = epsilon_greedy(q, epsilon, explore)
        else:
            q_policy = boltzmann(q, self.temperature)
        combined = q_policy * feedback_optimality(delta, self.consistency)
        total = combined.sum()
        return q_policy if total <= 0 else combined / total


@dataclass
class Adaptive(_Weighted):
    """Action biasing whose weight is learned: how often H's sign has agreed with the environment.

    Each physics-executed step (the learner does not call ``observe`` for replays from
    its transition memory) with feedback (``had_feedback``, ``h != 0``) and an informative env
    reward (``env_reward != reward_baseline``) is a comparison; it agrees when
    ``sign(h) == sign(env_reward - reward_baseline)``. With a Beta(prior, prior)
    prior the agreement rate is ``a = (agreements + prior) / (comparisons + 2 prior)``;
    the weight of H is ``w = max(0, 2a - 1)`` (agreement above chance; a trainer that
    is right half the time or less gets no say), or ``a`` itself when
    ``chance_corrected`` is false. Acting is epsilon-greedy on ``Q + h_weight * w * H``;
    Q learns from R alone, so a bad trainer can slow learning but not corrupt Q.
    In the spirit of Sridharan 2011's online estimate of the relative reliability of
    human and environmental feedback.
    """

    name: ClassVar[str] = "adaptive"
    beta_decay: float = 1.0
    """No extra annealing by default: the agreement weight already adapts."""
    prior: float = 1.0
    """Pseudo-counts of agreement and of disagreement before any comparison."""
    reward_baseline: float = -1.0
    """Env reward that says nothing: rewards above it count as +, below as -. The default is
    the benchmark's per-step cost (``tabletop.sim.outcome.STEP_REWARD``), so that only goal
    (+100) and failure (-100) rewards are compared with the human's sign."""
    chance_corrected: bool = True
    """Weight ``max(0, 2a - 1)`` (true) or ``a`` (false)."""
    agreements: int = field(default=0, init=False)
    comparisons: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0.0 < self.prior <= MAX_PRIOR:
            raise ParamError("prior", f"must lie in (0, {MAX_PRIOR:,}], got {self.prior}")

    @property
    def agreement(self) -> float:
        return (self.agreements + self.prior) / (self.comparisons + 2.0 * self.prior)

    @property
    def weight(self) -> float:
        """The current weight of H (before beta)."""
        return max(0.0, 2.0 * self.agreement - 1.0) if self.chance_corrected else self.agreement

    def observe(self, env_reward: float, h: float, had_feedback: bool) -> None:
        env = env_reward - self.reward_baseline
        if not had_feedback or h == 0 or env == 0:
            return
        self.comparisons += 1
        self.agreements += int((h > 0) == (env > 0))

    def action_probabilities(self, q: Array, h: Array, delta: Array, epsilon: float,
                             explore: Array | None = None) -> Array:
        q, h, delta = _aligned(q, h, delta)
        return epsilon_greedy(q + self.h_weight * self.weight * h, epsilon, explore)

    def describe(self) -> dict[str, object]:
        return {**super().describe(), "agreements": self.agreements, "comparisons": self.comparisons,
                "agreement": self.agreement, "weight": self.weight}


COMBINER_CLASSES: dict[str, type[Combiner]] = {
    cls.name: cls for cls in (EnvOnly, HumanOnly, RewardShaping, QAugmentation, ActionBiasing, ControlSharing,
                              PolicyShaping, Adaptive)
}

_PARSERS: dict[str, Callable[[object], object]] = {
    "float": to_float, "bool": to_bool, "str": lambda v: str(v).strip(),
}


def make_combiner(name: str, params: Mapping[str, str | float | int | bool], *,
                  name_source: str = "--combiner", source: str = "--combiner-param") -> Combiner:
    """A fresh combiner by name with parameters overridden (strings from the CLI or typed from TOML).

    Raises ``InputError(name_source, name, ...)`` for an unknown combiner and
    ``InputError(source, parameter, ...)`` for an unknown parameter or a bad value.
    """
    cls = COMBINER_CLASSES.get(name)
    if cls is None:
        raise InputError(name_source, name, f"unknown combiner; choose one of {', '.join(COMBINERS)}")
    types = _parameter_types(cls)
    values: dict[str, object] = {}
    for key, raw in params.items():
        if key not in types:
            known = ", ".join(types) or "none"
            raise InputError(source, key, f"unknown parameter of combiner {name}; known: {known}")
        try:
            values[key] = _PARSERS[types[key]](raw)
        except ValueError as exc:
            raise InputError(source, key, str(exc)) from None
    try:
        return cls(**values)
    except ParamError as exc:
        raise InputError(source, exc.field, exc.message) from None


def _parameter_types(cls: type[Combiner]) -> dict[str, str]:
    return {f.name: str(f.type) for f in dataclasses.fields(cls) if f.init}


def combiner_table_params(name: str, table: Mapping[str, object], *, source: str) -> dict[str, object]:
    """The entries of a scenario's ``[combiner]`` table that combiner ``name`` takes.

    The scenario cannot know which combiner a run or a suite condition chooses, so its
    table may hold parameters of any combiner: each value is checked by the first
    combiner that takes it, a key that no combiner takes is refused (a typo), and the
    entries ``name`` does not take are left out.
    """
    taken = _parameter_types(COMBINER_CLASSES[name]) if name in COMBINER_CLASSES else {}
    for key, value in table.items():
        owner = next((n for n, cls in COMBINER_CLASSES.items() if key in _parameter_types(cls)), None)
        if owner is None:
            known = sorted({k for cls in COMBINER_CLASSES.values() for k in _parameter_types(cls)})
            raise InputError(source, key, f"no combiner takes this parameter; known: {', '.join(known)}")
        make_combiner(owner, {key: value}, source=source)
    mine = {key: value for key, value in table.items() if key in taken}
    if name in COMBINER_CLASSES:
        make_combiner(name, mine, source=source)  # a value may suit the first taker, not this one
    return mine
