"""Rank statistics for Tables 7-10 and the tests the paper lacks (docs/analysis.md section 2).

Conventions: X is blocks x treatments (rows = scenarios, columns = algorithms); lower is
better, so rank 1 goes to the smallest value of a row; ties get average ranks. Symbols follow
Conover (1999) as the spec writes them: R_j rank sums, A1 = sum r_ij^2, B1 = sum R_j^2 / N,
C1 = N k (k+1)^2 / 4. Rank arithmetic stays exact in floating point (ranks are multiples of
1/2), so the degenerate cases are detected with exact comparisons on N*A1 and sum R_j^2.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from itertools import combinations

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

__all__ = [
    "FriedmanResult",
    "HolmControlResult",
    "PairComparison",
    "RunLevelResult",
    "block_ranks",
    "cliffs_delta",
    "conover_p_values",
    "friedman",
    "holm",
    "holm_vs_control",
    "kruskal_mannwhitney",
    "nemenyi_cd",
    "nemenyi_p_values",
    "sd_bounds",
    "sd_possible",
    "vargha_delaney_a12",
    "wilcoxon_holm",
    "wilcoxon_p",
]


# --------------------------------------------------------------------------- Friedman (2)


def _as_blocks(X: ArrayLike) -> np.ndarray:
    arr = np.asarray(X, dtype=float)
    if arr.ndim != 2:
        raise ValueError(f"X must be 2-D (blocks x treatments), got shape {arr.shape}")
    n, k = arr.shape
    if n < 2 or k < 2:
        raise ValueError(f"need at least 2 blocks and 2 treatments, got {n} x {k}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("X contains NaN or inf")
    return arr


@dataclass(frozen=True, eq=False)
class _RankSums:
    ranks: np.ndarray
    rank_sums: np.ndarray
    a1: float
    sum_r2: float
    n: int
    k: int

    @property
    def c1(self) -> float:
        return self.n * self.k * (self.k + 1) ** 2 / 4.0

    @property
    def dof(self) -> int:
        return (self.n - 1) * (self.k - 1)

    @property
    def spread(self) -> float:
        """N*A1 - sum R_j^2 = N (A1 - B1): zero iff every block ranks identically."""
        return self.n * self.a1 - self.sum_r2

    @property
    def pair_se(self) -> float:
        """Standard error of R_i - R_j in the Conover t-test (the sqrt of the LSD formula)."""
        return float(np.sqrt(2.0 * self.spread / self.dof))


def block_ranks(X: ArrayLike) -> np.ndarray:
    """Ranks within each row of X: 1 = smallest value, ties share their average rank."""
    return stats.rankdata(np.asarray(X, dtype=float), method="average", axis=1)


def _rank_blocks(X: ArrayLike) -> _RankSums:
    arr = _as_blocks(X)
    ranks = block_ranks(arr)
    rank_sums = ranks.sum(axis=0)
    n, k = arr.shape
    return _RankSums(ranks, rank_sums, float(np.sum(ranks**2)), float(np.sum(rank_sums**2)), n, k)


@dataclass(frozen=True, eq=False)
class FriedmanResult:
    """Friedman test, Iman-Davenport extension and Conover / Fisher-LSD post hoc (spec 2)."""

    ranks: np.ndarray  # (N, k) within-block average ranks, 1 = smallest value
    rank_sums: np.ndarray  # R_j, what the paper prints in Tables 7 and 8
    mean_ranks: np.ndarray  # R_j / N
    n_blocks: int
    n_treatments: int
    alpha: float
    a1: float
    b1: float
    c1: float
    chi2: float  # tie-corrected T1, equal to scipy.stats.friedmanchisquare
    p_value: float  # chi-square with k - 1 df
    iman_davenport: float  # F_F
    iman_davenport_p: float  # F with (k - 1, (k - 1)(N - 1)) df
    critical_f: float  # F_{1-alpha}(k - 1, (k - 1)(N - 1)), the paper's 3.01
    t_crit: float  # t_{1-alpha/2, (N-1)(k-1)}
    lsd: float  # on rank sums; NaN when every block is fully tied (no post hoc)
    kendall_w: float  # chi2 / (N (k - 1))

    @property
    def df(self) -> tuple[int, int]:
        """Degrees of freedom of the Iman-Davenport F."""
        k, n = self.n_treatments, self.n_blocks
        return k - 1, (k - 1) * (n - 1)

    @property
    def rejects_null(self) -> bool:
        """Omnibus decision as the paper takes it: Iman-Davenport p < alpha."""
        return self.iman_davenport_p < self.alpha

    def differences(self) -> np.ndarray:
        """k x k matrix of |R_i - R_j| on rank sums (Tables 9 and 10)."""
        return np.abs(self.rank_sums[:, None] - self.rank_sums[None, :])

    def lsd_significant(self) -> np.ndarray:
        """k x k boolean matrix: |R_i - R_j| > LSD (the paper's underlining); diagonal False."""
        if np.isnan(self.lsd):
            return np.zeros((self.n_treatments,) * 2, dtype=bool)
        return self.differences() > self.lsd


def friedman(X: ArrayLike, alpha: float = 0.05) -> FriedmanResult:
    """Friedman / Iman-Davenport / Conover-LSD on blocks x treatments X, lower is better.

    T1 = (k-1)(sum R_j^2 - N C1) / (A1 - C1)                               (chi2, tie-corrected)
    F_F = (N-1)(B1 - C1) / (A1 - B1) = (N-1) T1 / (N(k-1) - T1)            (Iman-Davenport)
    LSD = t_{1-alpha/2,(N-1)(k-1)} sqrt(2 (N A1 - sum R_j^2) / ((N-1)(k-1)))  (on rank sums)
    Degenerate: A1 = B1 -> F_F = inf, p = 0, LSD = 0; A1 = C1 -> chi2 = 0, p = 1, LSD = NaN.
    """
    if not 0.0 < alpha < 1.0:
        raise ValueError("alpha must lie in (0, 1)")
    rs = _rank_blocks(X)
    n, k = rs.n, rs.k
    c1 = rs.c1
    df1, df2 = k - 1, rs.dof
    t_crit = float(stats.t.ppf(1.0 - alpha / 2.0, df2))
    if rs.a1 == c1:
        # Every block fully tied: T1 and F_F are 0/0; no evidence of any difference.
        chi2 = f_f = 0.0
        p = p_f = 1.0
        lsd = float("nan")
    else:
        chi2 = (k - 1) * (rs.sum_r2 - n * c1) / (rs.a1 - c1)
        p = float(stats.chi2.sf(chi2, df1))
        if rs.spread == 0:
            # Kendall W = 1: identical rankings in every block, the F ratio has a zero denominator.
            f_f, p_f = float("inf"), 0.0
        else:
            f_f = (n - 1) * (rs.sum_r2 - n * c1) / rs.spread
            p_f = float(stats.f.sf(f_f, df1, df2))
        lsd = t_crit * rs.pair_se
    return FriedmanResult(
        ranks=rs.ranks,
        rank_sums=rs.rank_sums,
        mean_ranks=rs.rank_sums / n,
        n_blocks=n,
        n_treatments=k,
        alpha=alpha,
        a1=rs.a1,
        b1=rs.sum_r2 / n,
        c1=c1,
        chi2=float(chi2),
        p_value=p,
        iman_davenport=float(f_f),
        iman_davenport_p=p_f,
        critical_f=float(stats.f.ppf(1.0 - alpha, df1, df2)),
        t_crit=t_crit,
        lsd=float(lsd),
        kendall_w=float(chi2) / (n * (k - 1)),
    )


def conover_p_values(X: ArrayLike) -> np.ndarray:
    """Unadjusted two-sided Conover p for every pair (k x k, diagonal 1) (spec 2).

    t_ij = |R_i - R_j| / sqrt(2 (N A1 - sum R_j^2) / ((N-1)(k-1))) on (N-1)(k-1) df; the p
    behind the LSD decision (= scikit-posthocs posthoc_conover_friedman, p_adjust=None).
    """
    rs = _rank_blocks(X)
    diff = np.abs(rs.rank_sums[:, None] - rs.rank_sums[None, :])
    se = rs.pair_se
    if se == 0:
        # Identical rankings everywhere: any nonzero difference is certain, zero is no evidence.
        return np.where(diff > 0, 0.0, 1.0)
    p = 2.0 * stats.t.sf(diff / se, rs.dof)
    np.fill_diagonal(p, 1.0)
    return p


# --------------------------------------------------------------------------- multiplicity


def holm(pvalues: ArrayLike) -> np.ndarray:
    """Holm (1979) step-down adjusted p-values, same shape as the input.

    adj_(i) = max_{j <= i} min(1, (m - j + 1) p_(j)) over the sorted p; NaN entries are left
    NaN and do not count in m.
    """
    p = np.asarray(pvalues, dtype=float)
    flat = p.ravel()
    ok = ~np.isnan(flat)
    q = flat[ok]
    if np.any((q < 0) | (q > 1)):
        raise ValueError("p-values must lie in [0, 1]")
    m = q.size
    order = np.argsort(q, kind="stable")
    adjusted = np.minimum(np.maximum.accumulate((m - np.arange(m)) * q[order]), 1.0)
    out_ok = np.empty(m)
    out_ok[order] = adjusted
    out = np.full(flat.shape, np.nan)
    out[ok] = out_ok
    return out.reshape(p.shape)


@dataclass(frozen=True, eq=False)
class HolmControlResult:
    """Derrac et al. (2011) z-tests of every treatment against a control, Holm-adjusted."""

    control: int
    mean_ranks: np.ndarray
    se: float  # sqrt(k (k+1) / (6 N)), in average-rank units
    z: np.ndarray  # |Rbar_i - Rbar_c| / se; NaN at the control
    p_value: np.ndarray  # unadjusted two-sided normal p; NaN at the control
    p_holm: np.ndarray  # Holm over the k - 1 comparisons; NaN at the control
    significant: np.ndarray  # p_holm < alpha; False at the control
    alpha: float


def holm_vs_control(X: ArrayLike, control: int, alpha: float = 0.05) -> HolmControlResult:
    """Friedman post hoc against one control treatment (column index), Holm step-down (spec 2).

    z_i = |Rbar_i - Rbar_c| / sqrt(k(k+1)/(6N)), two-sided standard normal p. Arrays have one
    entry per column of X, NaN (False) at the control, so they align with X's columns.
    """
    rs = _rank_blocks(X)
    if not -rs.k <= control < rs.k:
        raise ValueError(f"control {control} is not a column of X (k = {rs.k})")
    control %= rs.k
    mean_ranks = rs.rank_sums / rs.n
    se = float(np.sqrt(rs.k * (rs.k + 1) / (6.0 * rs.n)))
    z = np.abs(mean_ranks - mean_ranks[control]) / se
    p = 2.0 * stats.norm.sf(z)
    z[control] = p[control] = np.nan
    p_holm = holm(p)
    significant = np.nan_to_num(p_holm, nan=1.0) < alpha
    return HolmControlResult(control, mean_ranks, se, z, p, p_holm, significant, alpha)


def nemenyi_cd(k: int, N: int, alpha: float = 0.05) -> float:
    """Nemenyi critical difference in average ranks: q_{alpha}(k, inf)/sqrt(2) sqrt(k(k+1)/(6N)).

    Multiply by N for rank-sum units (Demsar 2006).
    """
    if k < 2 or N < 1:
        raise ValueError("need k >= 2 treatments and N >= 1 blocks")
    q = stats.studentized_range.ppf(1.0 - alpha, k, np.inf) / np.sqrt(2.0)
    return float(q * np.sqrt(k * (k + 1) / (6.0 * N)))


def nemenyi_p_values(X: ArrayLike) -> np.ndarray:
    """Nemenyi p for every pair (k x k, diagonal 1): studentized range of the mean-rank gap.

    = scikit-posthocs posthoc_nemenyi_friedman.
    """
    rs = _rank_blocks(X)
    mean_ranks = rs.rank_sums / rs.n
    se = np.sqrt(rs.k * (rs.k + 1) / (6.0 * rs.n))
    q = np.abs(mean_ranks[:, None] - mean_ranks[None, :]) * np.sqrt(2.0) / se
    p = stats.studentized_range.sf(q, rs.k, np.inf)
    p = np.clip(p, 0.0, 1.0)
    np.fill_diagonal(p, 1.0)
    return p


def wilcoxon_p(d: ArrayLike) -> float:
    """Two-sided Wilcoxon signed-rank p of the paired differences d; 1 when every difference
    is zero (nothing to test). Zero differences are dropped (Wilcoxon's own rule, scipy's
    default)."""
    d = np.asarray(d, dtype=float)
    return 1.0 if not np.any(d != 0) else float(stats.wilcoxon(d).pvalue)


def wilcoxon_holm(X: ArrayLike, alpha: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """Wilcoxon signed-rank tests of every pair of treatments over the blocks of X (blocks x
    treatments), two-sided, Holm-adjusted over the k (k - 1) / 2 pairs.

    Returns (p, p_holm), both k x k and symmetric with 1 on the diagonal. A pair whose
    differences are all zero has p = 1 (nothing to test). Zero differences are dropped
    (Wilcoxon's own rule), as scipy's default does.
    """
    A = _as_blocks(X)
    k = A.shape[1]
    p = np.ones((k, k))
    pairs = [(i, j) for i in range(k) for j in range(i + 1, k)]
    raw = [wilcoxon_p(A[:, i] - A[:, j]) for i, j in pairs]
    adj = holm(np.array(raw)) if raw else np.array([])
    p_holm = np.ones((k, k))
    for (i, j), r, h in zip(pairs, raw, adj, strict=True):
        p[i, j] = p[j, i] = r
        p_holm[i, j] = p_holm[j, i] = h
    return p, p_holm


def bootstrap_mean_ci(x: ArrayLike, *, level: float = 0.95, resamples: int = 2000,
                      seed: int = 20260101) -> tuple[float, float, float]:
    """(mean, low, high): the sample mean and its percentile bootstrap interval.

    The resampling generator is seeded, so the interval is the same on every run; NaN values
    are dropped, and an empty sample gives NaN for all three.
    """
    a = _as_sample(x)
    if a.size == 0:
        return (float("nan"),) * 3
    rng = np.random.default_rng(seed)
    means = a[rng.integers(0, a.size, size=(resamples, a.size))].mean(axis=1)
    tail = (1.0 - level) / 2.0
    lo, hi = np.quantile(means, [tail, 1.0 - tail])
    return float(a.mean()), float(lo), float(hi)


# --------------------------------------------------------------------------- run level (2.2)


def _as_sample(x: ArrayLike) -> np.ndarray:
    arr = np.asarray(x, dtype=float).ravel()
    return arr[~np.isnan(arr)]


def vargha_delaney_a12(x: ArrayLike, y: ArrayLike) -> float:
    """A12 = P(X > Y) + P(X = Y) / 2 (Vargha & Delaney 2000); NaN values are dropped.

    With lower-is-better data, A12 < 0.5 means x tends to be better than y.
    """
    a, b = _as_sample(x), _as_sample(y)
    if a.size == 0 or b.size == 0:
        raise ValueError("both samples need at least one non-NaN value")
    gt = np.sum(a[:, None] > b[None, :])
    eq = np.sum(a[:, None] == b[None, :])
    return float((gt + 0.5 * eq) / (a.size * b.size))


def cliffs_delta(x: ArrayLike, y: ArrayLike) -> float:
    """Cliff's delta = P(X > Y) - P(X < Y) = 2 A12 - 1."""
    return 2.0 * vargha_delaney_a12(x, y) - 1.0


@dataclass(frozen=True)
class PairComparison:
    """Mann-Whitney U of sample a against sample b, with effect sizes."""

    a: str
    b: str
    u: float  # U statistic of a (pairs with a > b, ties counting 1/2)
    p_value: float  # two-sided, unadjusted
    p_holm: float  # Holm over all pairs of the call
    a12: float  # Vargha-Delaney A12 of a over b
    cliffs_delta: float
    significant: bool  # p_holm < alpha


@dataclass(frozen=True)
class RunLevelResult:
    """Kruskal-Wallis over all samples, then pairwise Mann-Whitney (spec 2.2)."""

    labels: tuple[str, ...]
    n: tuple[int, ...]  # non-NaN runs per sample
    h: float
    p_value: float
    alpha: float
    pairs: tuple[PairComparison, ...]

    def pair(self, a: str, b: str) -> PairComparison:
        """The comparison of a and b, in either order (a12 and delta refer to the stored a)."""
        for c in self.pairs:
            if {c.a, c.b} == {a, b}:
                return c
        raise KeyError((a, b))


def kruskal_mannwhitney(samples: Mapping[str, ArrayLike], alpha: float = 0.05) -> RunLevelResult:
    """Per-scenario tests on the runs: Kruskal-Wallis H, then every pair by Mann-Whitney U
    (two-sided, scipy's default method), Holm-adjusted, with A12 and Cliff's delta.

    NaN runs are dropped (their count shows in `n`); a sample left empty is an error. When
    every value is identical scipy's H is 0/0; it is reported as H = 0, p = 1.
    """
    labels = tuple(samples)
    if len(labels) < 2:
        raise ValueError("need at least two samples")
    data = [_as_sample(samples[name]) for name in labels]
    empty = [name for name, d in zip(labels, data, strict=True) if d.size == 0]
    if empty:
        raise ValueError(f"samples without any non-NaN value: {empty}")
    pooled = np.concatenate(data)
    if np.all(pooled == pooled[0]):
        h, p_kw = 0.0, 1.0
    else:
        res = stats.kruskal(*data)
        h, p_kw = float(res.statistic), float(res.pvalue)
    idx = list(combinations(range(len(labels)), 2))
    tests = [stats.mannwhitneyu(data[i], data[j], alternative="two-sided") for i, j in idx]
    p_raw = np.array([float(t.pvalue) for t in tests])
    p_adj = holm(p_raw)
    pairs = tuple(
        PairComparison(
            a=labels[i],
            b=labels[j],
            u=float(t.statistic),
            p_value=float(pr),
            p_holm=float(pa),
            a12=(a12 := vargha_delaney_a12(data[i], data[j])),
            cliffs_delta=2.0 * a12 - 1.0,
            significant=bool(pa < alpha),
        )
        for (i, j), t, pr, pa in zip(idx, tests, p_raw, p_adj, strict=True)
    )
    return RunLevelResult(labels, tuple(d.size for d in data), h, p_kw, alpha, pairs)


# --------------------------------------------------------------------------- summary sanity (2.1)


def sd_bounds(minimum: float, mean: float, maximum: float, n: int) -> tuple[float, float]:
    """Range of standard deviations that n values with this min, mean and max can have.

    Lower: range / sqrt(2n), reached by the population SD with one value at each end and the
    rest at the midpoint (the sample SD is larger still). Upper: Bhatia-Davis,
    sqrt((max - mean)(mean - min) n / (n - 1)), for the sample SD (the population SD is
    smaller). Either formula the paper used, a printed SD outside [lower, upper] is
    impossible (spec 2.1, erratum 6). Upper is NaN when the mean lies outside [min, max].
    """
    if n < 2:
        raise ValueError("need n >= 2 values")
    lo, hi = min(minimum, maximum), max(minimum, maximum)
    lower = (hi - lo) / np.sqrt(2.0 * n)
    if not lo <= mean <= hi:
        return float(lower), float("nan")
    upper = np.sqrt((hi - mean) * (mean - lo) * n / (n - 1))
    return float(lower), float(upper)


def sd_possible(std: float, minimum: float, mean: float, maximum: float, n: int) -> bool:
    """Whether a summary (min, mean, max, SD) of n values can exist at all (see sd_bounds)."""
    lower, upper = sd_bounds(minimum, mean, maximum, n)
    return bool(lower <= std <= upper)  # False when upper is NaN
