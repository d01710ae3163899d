"""Statistical scenarios: a rate over trials instead of every seed.

    - {name: robust, trials: 50, seed: 1000,
       expect: {success_rate: {at_least: 0.95, confidence: 0.95}, time_mean_below: 12 s}}

A trial succeeds when the scenario's per-run expectations hold (outcome ``accept`` when
none is given). The scenario passes when the one-sided lower Clopper-Pearson bound on the
success rate reaches ``at_least``, and the cycle-time limits hold.

Clopper-Pearson rather than Wilson: it is exact (its coverage is never below the stated
confidence, for any n and rate), and "at least 95 % with 95 % confidence" is a claim a
process is signed off on; Wilson's interval is narrower on average but under-covers for
some n and p, most at the high rates assembly cells run at. The price is trials: with
every trial a success the bound is (1 - confidence)^(1/n), so at_least 0.95 at 95 %
confidence needs 59 trials (Wilson: 52); ``min_trials`` says so before anything runs.

Industrial figures are reported beside it: first-time-through (succeeded along the
expected ``visited`` path exactly, i.e. no retry or recovery on the way; without
``visited``, no state entered twice) and cycle time mean + 3 sigma. Times are over every
trial, failures included: the time the cell spends per attempt.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


def _upper_tail(k: int, n: int, p: float) -> float:
    """P(X >= k) for X ~ Binomial(n, p), summed in log space (no overflow at large n)."""
    if p <= 0.0:
        return 1.0 if k <= 0 else 0.0
    if p >= 1.0:
        return 1.0
    lp, lq = math.log(p), math.log1p(-p)
    logs = [math.lgamma(n + 1) - math.lgamma(i + 1) - math.lgamma(n - i + 1) + i * lp + (n - i) * lq
            for i in range(k, n + 1)]
    top = max(logs)
    return min(1.0, math.exp(top) * sum(math.exp(v - top) for v in logs))


def lower_bound(successes: int, trials: int, confidence: float) -> float:
    """One-sided lower Clopper-Pearson bound: the rate p at which ``successes`` or more
    of ``trials`` has probability 1 - confidence (0 when there is no success)."""
    if not 0 <= successes <= trials or trials < 1:
        raise ValueError(f"need 0 <= successes <= trials, trials >= 1; got {successes}/{trials}")
    if successes == 0:
        return 0.0
    alpha = 1.0 - confidence
    if successes == trials:
        return alpha ** (1.0 / trials)  # closed form
    lo, hi = 0.0, successes / trials  # P(X >= k | p) rises with p: bisect
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if _upper_tail(successes, trials, mid) < alpha:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def min_trials(at_least: float, confidence: float) -> int:
    """The fewest trials with which the bound can reach ``at_least`` (all succeeding)."""
    if at_least <= 0.0:
        return 1
    if at_least >= 1.0:
        return math.inf
    return max(1, math.ceil(math.log(1.0 - confidence) / math.log(at_least) - 1e-12))


def first_time_through(expect, result) -> bool:
    """Succeeded without a retry: along the expected path exactly, or, without one, no
    state entered twice."""
    if expect.visited:
        return list(result.visited) == list(expect.visited)
    return len(set(result.visited)) == len(result.visited)


@dataclass
class RateReport:
    trials: int
    successes: int
    first_time: int
    times: list[float]
    at_least: float | None = None
    confidence: float = 0.95
    problems: list[str] = field(default_factory=list)   # what the scenario did not meet
    failures: list[tuple[int, str]] = field(default_factory=list)  # (seed, why) per failed trial

    @property
    def rate(self) -> float:
        return self.successes / self.trials

    @property
    def bound(self) -> float:
        return lower_bound(self.successes, self.trials, self.confidence)

    @property
    def ftt(self) -> float:
        return self.first_time / self.trials

    @property
    def time_mean(self) -> float:
        return float(np.mean(self.times))

    @property
    def time_p95(self) -> float:
        return float(np.percentile(self.times, 95))

    @property
    def time_3sigma(self) -> float:
        sd = float(np.std(self.times, ddof=1)) if len(self.times) > 1 else 0.0
        return self.time_mean + 3.0 * sd

    def summary(self) -> str:
        head = (f"{self.successes}/{self.trials} succeeded (rate {self.rate:.3f}, "
                f"lower {self.confidence:.0%} bound {self.bound:.3f}")
        head += f", needed {self.at_least:g})" if self.at_least is not None else ")"
        return (head + f"; first-time-through {self.ftt:.3f}; cycle time mean {self.time_mean:.2f} s, "
                f"p95 {self.time_p95:.2f} s, mean+3sd {self.time_3sigma:.2f} s")

    def as_dict(self) -> dict:
        return {"trials": self.trials, "successes": self.successes, "rate": self.rate,
                "bound": self.bound, "confidence": self.confidence, "at_least": self.at_least,
                "first_time_through": self.ftt, "time_mean": self.time_mean,
                "time_p95": self.time_p95, "time_mean_3sigma": self.time_3sigma,
                "problems": self.problems, "failures": [list(f) for f in self.failures]}


def judge(expect, trials: list[tuple[int, object, list[str]]]) -> RateReport:
    """The scenario's verdict over ``trials`` = [(seed, RunResult, unmet per-run
    expectations)]; ``report.problems`` is empty when it passes."""
    successes = first = 0
    failures = []
    for seed, result, unmet in trials:
        why = list(unmet)
        if expect.outcome is None and result.outcome != "accept":
            why.append(f"outcome {result.outcome} ({result.fault or 'no fault'}), expected accept")
        if why:
            failures.append((seed, "; ".join(why)))
        else:
            successes += 1
            first += first_time_through(expect, result)
    at_least, confidence = expect.success_rate or (None, 0.95)
    rep = RateReport(len(trials), successes, first, [r.sim_time for _, r, _ in trials],
                     at_least, confidence, failures=failures)
    if at_least is not None and rep.bound < at_least:
        need = min_trials(at_least, confidence)
        hint = (f"; {rep.trials} trials cannot show it even if all succeed (needs {need})"
                if need > rep.trials else "")
        rep.problems.append(f"success rate lower {confidence:.0%} bound {rep.bound:.3f} "
                            f"({successes}/{rep.trials}), expected at least {at_least:g}{hint}")
    if expect.success_rate is None and failures:
        rep.problems.append(f"{len(failures)} of {rep.trials} trials failed")
    if expect.time_mean_below is not None and rep.time_mean >= expect.time_mean_below:
        rep.problems.append(f"cycle time mean {rep.time_mean:.2f} s, expected below {expect.time_mean_below:g} s")
    if expect.time_p95_below is not None and rep.time_p95 >= expect.time_p95_below:
        rep.problems.append(f"cycle time p95 {rep.time_p95:.2f} s, expected below {expect.time_p95_below:g} s")
    return rep
