"""Beta posteriors of success rates: how sure physics trials make us of how often a put succeeds.

A put's successes ``s`` and failures ``f`` give ``Beta(1+s, 1+f)`` (a uniform prior). Its quantiles
with integer parameters are binomial tails, ``I_x(a,b) = P(Binomial(a+b-1, x) >= a)``: exact, no scipy.
Used by ``learner.success_rates`` (which cells are uncertain), ``learner.uncertainty`` (where the next
trial goes) and ``learner.evidence`` (whether two contexts' outcomes differ beyond noise).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

MIN_TRIALS = 5
LEVEL = 0.9
LOW, HIGH = 0.1, 0.9
# two contexts' outcomes differ beyond noise when their central 80 % intervals are disjoint (three
# failures against three successes already are)
DIFFER_LEVEL = 0.8


@dataclass(frozen=True)
class Posterior:
    """``Beta(1+successes, 1+failures)``: its mean and its central interval."""

    successes: int
    failures: int
    mean: float
    low: float
    high: float

    @property
    def trials(self) -> int:
        return self.successes + self.failures

    def contains(self, rate: float) -> bool:
        return self.low <= rate <= self.high

    def describe(self) -> str:
        return (f"{self.trials} trials, {self.successes} successes; posterior mean {self.mean:.2f}, "
                f"interval [{self.low:.2f}, {self.high:.2f}]")


def beta_cdf(x: float, a: int, b: int) -> float:
    """The CDF at ``x`` of ``Beta(a, b)`` for integers ``a, b >= 1``: ``P(Binomial(a+b-1, x) >= a)``."""
    if x <= 0:
        return 0.0
    if x >= 1:
        return 1.0
    n = a + b - 1
    return min(1.0, sum(math.comb(n, j) * x ** j * (1 - x) ** (n - j) for j in range(a, n + 1)))


def beta_quantile(q: float, a: int, b: int) -> float:
    """The ``q`` quantile of ``Beta(a, b)`` (integers), by bisection to 1e-9."""
    lo, hi = 0.0, 1.0
    while hi - lo > 1e-9:
        mid = (lo + hi) / 2
        if beta_cdf(mid, a, b) < q:
            lo = mid
        else:
            hi = mid
    return (lo + hi) / 2


def posterior(successes: int, failures: int, level: float = LEVEL) -> Posterior:
    """The posterior of a success rate after ``successes`` and ``failures`` (uniform prior), with its
    central ``level`` interval."""
    a, b = 1 + int(successes), 1 + int(failures)
    tail = (1 - level) / 2
    return Posterior(int(successes), int(failures), a / (a + b), beta_quantile(tail, a, b),
                     beta_quantile(1 - tail, a, b))


def uncertain(p: Posterior, *, min_trials: int = MIN_TRIALS, low: float = LOW, high: float = HIGH) -> bool:
    """Whether physics shows a put that succeeds only sometimes: enough trials, and the interval
    strictly between ``low`` and ``high``."""
    return p.trials >= min_trials and p.low > low and p.high < high


def beta_std(successes: int, failures: int) -> float:
    """The standard deviation of ``Beta(1+successes, 1+failures)``."""
    a, b = 1 + int(successes), 1 + int(failures)
    return math.sqrt(a * b / ((a + b) ** 2 * (a + b + 1)))


def sometimes_succeeds(successes: int, failures: int, *, low: float = LOW, level: float = LEVEL) -> bool:
    """Whether the trials rule out a put that never succeeds: the posterior's interval lies above
    ``low``. Such a put is no executability rule's evidence (it gets a success rate instead)."""
    return posterior(successes, failures, level).low >= low


def differ(a: tuple[int, int], b: tuple[int, int], *, level: float = DIFFER_LEVEL) -> bool:
    """Whether two (successes, failures) tallies show different success rates beyond noise: their
    central ``level`` intervals are disjoint."""
    pa, pb = posterior(*a, level), posterior(*b, level)
    return pa.high < pb.low or pb.high < pa.low
