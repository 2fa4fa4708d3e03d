"""Each preset's measured behaviour over 10,000 seeded steps matches its parameters.

Tolerances are 4 binomial (or sample) standard errors of the quantity measured,
computed from the parameters, so a zero-variance quantity (the oracle's error
rate, a fixed delay) must match exactly. The expected values are derived here
from the parameter definitions in ``TrainerParams``, independently of the code:

- attended = with probability p (L, after fatigue); a step judged on its outcome
  (failed / goal) always gets a signal when attended: rate p;
- a step judged on progress only (closer / farther) is judged only when not myopic,
  but bias may still speak: rate p * (|b| + (1 - |b|) * (1 - myopia));
- a neutral step gets a signal only from bias: rate p * |b|, with sign(b);
- a judged sign is wrong with probability |b| * [sign(b) != correct] + (1 - |b|) * (1 - C);
- delays are uniform on [delay_min, delay_max].
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from feedback.events import Signal, Transition
from feedback.judgment import judge
from feedback.trainer import PRESETS, Trainer, TrainerParams
from tests.feedback.blocks_world import DISTANCE, GOAL, stream

N = 10_000
SIGMAS = 4.0


def assert_rate(hits: int, n: int, p: float, what: str) -> None:
    """``hits / n`` lies within SIGMAS binomial standard errors of ``p``."""
    assert n > 0, f"{what}: no samples"
    se = math.sqrt(p * (1.0 - p) / n)
    assert abs(hits / n - p) <= SIGMAS * se + 1e-12, f"{what}: {hits}/{n} = {hits / n:.4f}, expected {p:.4f}"


def run(params: TrainerParams, seed: int) -> tuple[list[Transition], dict[int, Signal]]:
    trainer = Trainer(params, GOAL, np.random.default_rng(seed), distance=DISTANCE.get)
    transitions = list(stream(np.random.default_rng(seed + 1), N))
    for t in transitions:
        trainer.observe(t)
    trainer.end_episode()
    by_step = {s.step: s for s in trainer.signals}
    assert len(by_step) == trainer.signals_given, "at most one signal per step"
    return transitions, by_step


def categories(transitions: list[Transition]) -> dict[str, list[tuple[Transition, int]]]:
    """Steps by what decides them: outcome (sign), progress (far-sighted sign), neutral."""
    result: dict[str, list[tuple[Transition, int]]] = {"outcome": [], "progress": [], "neutral": []}
    for t in transitions:
        near = judge(t, myopic=True, goal=GOAL).sign
        far = judge(t, myopic=False, goal=GOAL, distance=DISTANCE.get).sign
        key = "outcome" if near else ("progress" if far else "neutral")
        result[key].append((t, near or far))
    return result


def bias_sign(params: TrainerParams) -> int:
    return 1 if params.bias > 0 else -1


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_rates_errors_bias_and_delay_match_parameters(preset: str) -> None:
    params = dataclasses.replace(PRESETS[preset], fatigue=0.0)  # fatigue has its own test below
    transitions, signals = run(params, seed=sorted(PRESETS).index(preset))
    steps = categories(transitions)
    p, b, m, c, e = params.feedback_probability, abs(params.bias), params.myopia, params.consistency, params.equal

    outcome, progress, neutral = steps["outcome"], steps["progress"], steps["neutral"]
    assert_rate(sum(t.step in signals for t, _ in outcome), len(outcome), p, "feedback rate on outcomes")
    assert_rate(sum(t.step in signals for t, _ in progress), len(progress), p * (b + (1 - b) * (1 - m) * (1 - e)),
                "feedback rate on progress (myopia, equal)")
    assert_rate(sum(t.step in signals for t, _ in neutral), len(neutral), p * b, "bias rate on neutral steps")
    assert all(signals[t.step].sign == bias_sign(params) for t, _ in neutral if t.step in signals)

    for correct in (-1, 1):
        given = [signals[t.step] for t, sign in outcome if sign == correct and t.step in signals]
        wrong = sum(s.sign != correct for s in given)
        expected = b * (bias_sign(params) != correct) + (1 - b) * (1 - c)
        assert_rate(wrong, len(given), expected, f"error rate when the right sign is {correct:+d}")
        assert all(s.correct == correct for s in given)

    judged = {t.step: sign for t, sign in outcome + progress}
    assert all(s.correct in (0, judged.get(s.step, 0)) for s in signals.values())

    lo, hi = params.delay_min, params.delay_max
    complete = [s.delay for s in signals.values() if s.step < N - hi]  # not cut short by the episode's end
    assert min(complete) >= lo and max(complete) <= hi
    sd = math.sqrt(((hi - lo + 1) ** 2 - 1) / 12.0)
    mean = float(np.mean(complete))
    assert abs(mean - params.delay_mean) <= SIGMAS * sd / math.sqrt(len(complete)) + 1e-12, \
        f"mean delay {mean:.3f}, expected {params.delay_mean}"
    if hi > lo:
        counts = np.bincount(np.array(complete) - lo, minlength=hi - lo + 1)
        for k, count in enumerate(counts):
            assert_rate(int(count), len(complete), 1.0 / (hi - lo + 1), f"share of delay {lo + k}")


@pytest.mark.parametrize("preset", sorted(name for name, p in PRESETS.items() if p.fatigue > 0))
def test_fatigue_follows_its_schedule(preset: str) -> None:
    params = PRESETS[preset]
    transitions, signals = run(params, seed=100 + sorted(PRESETS).index(preset))
    outcome = categories(transitions)["outcome"]
    probabilities = [params.feedback_probability
                     * (params.fatigue_floor + (1 - params.fatigue_floor) * (1 - params.fatigue) ** t.step)
                     for t, _ in outcome]
    expected = sum(probabilities)
    sd = math.sqrt(sum(q * (1 - q) for q in probabilities))
    hits = sum(t.step in signals for t, _ in outcome)
    assert abs(hits - expected) <= SIGMAS * sd, f"{hits} signals on outcomes, expected {expected:.1f}"



def test_fatigue_lowers_the_rate_visibly() -> None:
    params = TrainerParams(feedback_probability=1.0, fatigue=0.001)
    transitions, signals = run(params, seed=5)
    outcome = [t for t, _ in categories(transitions)["outcome"]]
    early = [t.step in signals for t in outcome if t.step < 1000]  # p from 1 down to 0.37
    late = [t.step in signals for t in outcome if t.step >= N // 2]  # p below 0.007
    p_early = float(np.mean([params.probability_at(t.step) for t in outcome if t.step < 1000]))
    p_late = params.probability_at(N // 2)
    se = math.sqrt(p_early * (1 - p_early) / len(early) + p_late * (1 - p_late) / len(late))
    assert np.mean(early) - np.mean(late) > SIGMAS * se
    assert np.mean(late) < 0.02


def test_fatigue_floor_keeps_a_share_of_the_rate() -> None:
    params = TrainerParams(feedback_probability=0.5, fatigue=0.5, fatigue_floor=0.2)
    assert params.probability_at(0) == 0.5
    assert params.probability_at(1) == pytest.approx(0.5 * (0.2 + 0.8 * 0.5))
    assert params.probability_at(10_000) == pytest.approx(0.1)
