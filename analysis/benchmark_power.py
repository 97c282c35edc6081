"""What the benchmark's pairwise tests can detect: the power of the Wilcoxon signed-rank test
over N instances at the Holm levels (docs/suite.md section 9).

The model is the one the test is about: the paired differences of two algorithms over the
instances are independent draws of one continuous distribution, here a normal one shifted so
that A beats B on a share ``s`` of the instances, P(d < 0) = s (the matched-pairs probability
of superiority; Vargha and Delaney's bounds 0.56, 0.64, 0.71 for a small, medium and large
effect).  A seeded Monte Carlo estimates the rejection rate of the two-sided test, as
analysis.stats.wilcoxon_holm runs it (scipy's default), at two levels: alpha / m, the level
Holm's first step gives the most significant of m pairs (every pair that must beat it, the
worst case), and alpha, the level of its last step.  The exact test also has a floor: with n
non-zero differences no two-sided p falls below 2 / 2^n, so at the paper's N = 5 no pair can be
significant at 0.05 whatever the data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

# Vargha and Delaney (2000): the superiority at the lower bound of a small, medium, large effect
EFFECTS = (("small", 0.56), ("medium", 0.64), ("large", 0.71))
REPLICATIONS = 2000
SEED = 20260113  # the power simulation's own generator (no global RNG)
PAPER_BLOCKS = 5  # the paper's five scenarios


def min_p(n: int) -> float:
    """The smallest two-sided p of the exact signed-rank test on n non-zero differences: every
    difference of one sign, probability 2 / 2^n under the null."""
    return min(1.0, 2.0 / 2.0**n)


@dataclass(frozen=True)
class Power:
    """Estimated rejection rates of the signed-rank test over ``n`` instances."""

    n: int  # instances (blocks)
    pairs: int  # m, the pairs Holm adjusts over
    alpha: float
    # (name, superiority, power at alpha / m, power at alpha)
    effects: tuple[tuple[str, float, float, float], ...]
    replications: int
    floor: float  # min_p(n)

    def at(self, effect: str) -> tuple[float, float]:
        """(power at alpha / m, power at alpha) for a named effect."""
        for name, _, strict, lenient in self.effects:
            if name == effect:
                return strict, lenient
        raise KeyError(effect)


def rejection_rate(n: int, superiority: float, level: float, rng: np.random.Generator,
                   replications: int = REPLICATIONS) -> float:
    """Share of ``replications`` samples of n paired differences, P(d < 0) = superiority,
    whose two-sided Wilcoxon signed-rank p is below ``level``."""
    shift = -stats.norm.ppf(superiority)
    D = rng.standard_normal((replications, n)) + shift
    p = stats.wilcoxon(D, axis=1).pvalue
    return float(np.mean(p < level))


def power(n: int, pairs: int, alpha: float, replications: int = REPLICATIONS,
          seed: int = SEED) -> Power:
    """The test's power over n instances for each effect of :data:`EFFECTS`, at alpha / pairs
    and at alpha; every estimate from its own seeded stream, so each is reproducible alone."""
    if n < 2 or pairs < 1:
        raise ValueError(f"need at least 2 instances and 1 pair, got {n} and {pairs}")
    rows = []
    for i, (name, s) in enumerate(EFFECTS):
        rates = [rejection_rate(n, s, level, np.random.default_rng([seed, n, i]), replications)
                 for level in (alpha / pairs, alpha)]
        rows.append((name, s, *rates))
    return Power(n, pairs, alpha, tuple(rows), replications, min_p(n))
