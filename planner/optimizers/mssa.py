"""MSSA: the multi-objective salp swarm algorithm (specs/optimizers.md section 4).

A salp chain moves towards one food source per iteration.  The first half of the chain are
leaders: each component jumps to ``food +/- c1 * ((ub - lb) c2 + lb)`` (the SSA code's N/2
leaders and 0.5 threshold, not the paper's single leader, section 10.6).  The others are
followers: each moves to the midpoint of itself and the salp in front of it, which has already
moved (Gauss-Seidel along the chain).  The archive is Mirjalili's (section 2.2): niche counts
pick the food (roulette on ``1 / count``) and delete members when it overflows (roulette on
``count``, Eq. 19).

Variants (section 1 conventions):

* ``"reference"``: the MSSA v1.0 loop with its [quirk]s - the lb-offset leader step, counts
  computed once before an overflow deletion and not refreshed, a zero count (a one-member
  archive) giving an infinite food weight that the Mirjalili wheel resolves to member 1.
* ``"clean"``: counts lifted to at least 1 and refreshed after every deletion (2.2).

Both variants fix the [bug] of 2.1: identical objective vectors keep their first copy
(``duplicates="first"``; ``"drop"`` restores the wholesale drop for bug-compatibility only).
Both spend exactly ``pop_size * iterations`` evaluations (section 8); the last move is never
evaluated.

The archive update, the counts, the deletions, the food and the chain move run in one numba
kernel per iteration; every random number is drawn from the caller's ``rng`` in numpy, one
batch per iteration, and passed in (sections 12.1 and 13).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.optimizers import archive as A
from planner.optimizers.base import (
    Evaluator,
    OptimizeResult,
    budget_cap,
    check_params,
    initial_population,
)

DEFAULTS = {
    # Table 2 calls MSSA "parameter-free"; these are the values the paper leaves out (section 9).
    "archive_size": 100,
    "niche_divisor": 20.0,
    "c1_scale": 2.0,  # c1(t) = c1_scale * exp(-(c1_decay * t / T)^2), Eq. 3.2 of the SSA paper
    "c1_decay": 4.0,
    "leader_share": 0.5,  # salps i <= share * N lead (the code's N/2)
    "step_form": "canonical",  # "canonical": c1*((ub-lb) c2 + lb) [quirk]; "range": c1*(ub-lb) c2
    "duplicates": "first",  # Mirjalili's merge drops all copies [bug]; "drop" restores that
}


def c1_schedule(t: int, T: int, scale: float = 2.0, decay: float = 4.0) -> float:
    """Leader step coefficient ``c1(t) = 2 exp(-(4t/T)^2)`` (section 4; t is 1-based)."""
    return scale * math.exp(-((decay * t / T) ** 2))


def n_leaders(pop_size: int, share: float = 0.5) -> int:
    """Salps ``i <= share * N`` (1-based) are leaders: 25 of 50; at least one heads the chain."""
    return max(1, min(pop_size, int(math.floor(share * pop_size))))


# ------------------------------------------------------------------------------------------
# compiled pieces (each mirrors a function of archive.py; tests/test_mssa.py checks them)


@njit(cache=True)
def _niche_radius(F, alive, divisor):
    """``(max_k - min_k) / divisor`` over the alive rows (2.2)."""
    m = F.shape[1]
    r = np.empty(m)
    for k in range(m):
        lo = np.inf
        hi = -np.inf
        for i in range(F.shape[0]):
            if alive[i]:
                lo = min(lo, F[i, k])
                hi = max(hi, F[i, k])
        r[k] = (hi - lo) / divisor
    return r


@njit(cache=True)
def _near(F, i, j, r):
    for k in range(F.shape[1]):
        if not abs(F[j, k] - F[i, k]) < r[k]:
            return False
    return True


@njit(cache=True)
def _counts(F, alive, r):
    """Mirjalili's ``RankingProcess`` over the alive rows (0 for dead rows).

    The same counts as the all-pairs loop: rows are visited in f1 order and each row is only
    compared with the rows after it whose f1 lies within ``r_1`` (``fl(a - b)`` is monotone in
    ``a``, so the window ends exactly where the all-pairs test would start failing in f1).
    """
    n = F.shape[0]
    idx = np.flatnonzero(alive)
    order = idx[np.argsort(F[idx, 0])]
    counts = np.zeros(n)
    for p in range(order.shape[0]):
        i = order[p]
        if _near(F, i, i, r):
            counts[i] += 1.0
        for q in range(p + 1, order.shape[0]):
            j = order[q]
            if not F[j, 0] - F[i, 0] < r[0]:
                break
            if _near(F, i, j, r):
                counts[i] += 1.0
                counts[j] += 1.0
    return counts


@njit(cache=True)
def niche_counts_jit(F, divisor, at_least_one):
    """:func:`archive.niche_counts` in numba: neighbours within ``range / divisor``."""
    alive = np.ones(F.shape[0], dtype=np.bool_)
    counts = _counts(F, alive, _niche_radius(F, alive, divisor))
    if at_least_one:
        counts = np.maximum(counts, 1.0)
    return counts


@njit(cache=True)
def wheel_mirjalili(w, u):
    """:func:`archive.roulette_mirjalili` with the spin ``u`` given: first index whose
    cumulative weight exceeds ``u * total``, -1 when there is none (inf, NaN or zero weights)."""
    n = w.shape[0]
    c = np.empty(n)
    total = 0.0
    for i in range(n):
        total += w[i]
        c[i] = total
    threshold = u * total
    for i in range(n):
        if c[i] > threshold:
            return i
    return -1


@njit(cache=True)
def delete_by_niche_jit(F, n_remove, u, divisor, refresh):
    """Survivor mask after ``n_remove`` count-roulette deletions (2.2, Eq. 19), spins ``u``.

    ``refresh=False`` (reference): counts computed once on the full archive [quirk].
    ``refresh=True`` (clean): counts of the survivors, at least 1, after every removal - kept
    up to date by decrementing the removed member's neighbours, with a full recount only when
    the removal changed the objective range (and so the niche radius).
    Each spin is the Mirjalili wheel over the survivors in archive order; the weights are
    whole numbers, so the running sums are exact and equal ``np.cumsum``'s.  A failed spin
    (all-zero weights) removes the first survivor, as the reference falls back to index 1.
    """
    n, m = F.shape
    alive = np.ones(n, dtype=np.bool_)
    r = _niche_radius(F, alive, divisor)
    counts = _counts(F, alive, r)
    w = np.maximum(counts, 1.0) if refresh else counts.copy()
    total = 0.0
    for i in range(n):
        total += w[i]
    lo = np.empty(m)
    hi = np.empty(m)
    for k in range(m):
        lo[k] = F[:, k].min()
        hi[k] = F[:, k].max()
    for s in range(n_remove):
        threshold = u[s] * total
        acc = 0.0
        victim = -1
        first = -1
        for i in range(n):
            if alive[i]:
                if first < 0:
                    first = i
                acc += w[i]
                if acc > threshold:
                    victim = i
                    break
        if victim < 0:
            victim = first
        alive[victim] = False
        total -= w[victim]
        if not refresh:
            continue
        same_radius = True
        for k in range(m):
            if not lo[k] < F[victim, k] < hi[k]:  # the victim held a bound: re-measure
                lo[k] = np.inf
                hi[k] = -np.inf
                for i in range(n):
                    if alive[i]:
                        lo[k] = min(lo[k], F[i, k])
                        hi[k] = max(hi[k], F[i, k])
                if (hi[k] - lo[k]) / divisor != r[k]:
                    same_radius = False
        if same_radius:  # only the victim's neighbours lose one
            for j in range(n):
                if alive[j] and _near(F, victim, j, r):
                    counts[j] -= 1.0
                    new_w = max(counts[j], 1.0)
                    total -= w[j] - new_w
                    w[j] = new_w
        else:
            r = _niche_radius(F, alive, divisor)
            counts = _counts(F, alive, r)
            total = 0.0
            for i in range(n):
                w[i] = max(counts[i], 1.0) if alive[i] else 0.0
                total += w[i]
    return alive


@njit(cache=True)
def move_chain(X, food, c1, c2, c3, lower, upper, n_lead, canonical):
    """The salp chain move of section 4 step 4, salp by salp, each clamped at once.

    Leaders (rows < ``n_lead``): ``food_j +/- c1 ((ub_j - lb_j) c2 + lb_j)``, plus when
    ``c3 < 0.5``.  Followers: midpoint of the old self and the already moved salp in front.
    """
    N, D = X.shape
    Xn = np.empty((N, D))
    for i in range(N):
        for j in range(D):
            if i < n_lead:
                span = (upper[j] - lower[j]) * c2[i, j]
                step = c1 * (span + lower[j]) if canonical else c1 * span
                x = food[j] + step if c3[i, j] < 0.5 else food[j] - step
            else:
                x = (X[i, j] + Xn[i - 1, j]) / 2.0
            Xn[i, j] = min(max(x, lower[j]), upper[j])
    return Xn


@njit(cache=True)
def _iteration(XA, FA, X, F, u, c1, lower, upper, capacity, divisor, dup_mode, clean,
               canonical, n_lead):
    """Section 4 steps 2-4 after the evaluation of step 1: archive, food, chain move."""
    N, D = X.shape
    Xc = np.concatenate((XA, X))
    Fc = np.concatenate((FA, F))
    keep = A.nondominated_mask_jit(Fc, dup_mode)
    XA = Xc[keep]
    FA = Fc[keep]
    n = FA.shape[0]
    if n > capacity:
        alive = delete_by_niche_jit(FA, n - capacity, u[:N], divisor, clean)
        XA = XA[alive]
        FA = FA[alive]
    counts = niche_counts_jit(FA, divisor, clean)
    w = np.empty(counts.shape[0])
    for i in range(counts.shape[0]):
        w[i] = 1.0 / counts[i] if counts[i] > 0 else np.inf  # c / N_i; 0 -> inf as in MATLAB
    food_idx = max(wheel_mirjalili(w, u[N]), 0)
    m = n_lead * D
    c2 = u[N + 1:N + 1 + m].reshape((n_lead, D))
    c3 = u[N + 1 + m:N + 1 + 2 * m].reshape((n_lead, D))
    Xn = move_chain(X, XA[food_idx], c1, c2, c3, lower, upper, n_lead, canonical)
    return XA, FA, Xn


# ------------------------------------------------------------------------------------------


def run(fun, lower: np.ndarray, upper: np.ndarray, *, pop_size: int, iterations: int,
        rng: np.random.Generator, variant: str = "reference", x0=None,
        **params) -> OptimizeResult:
    """One MSSA run (section 4); the output is the archive.  ``pop_size * iterations`` evals."""
    prm = check_params("mssa", params, DEFAULTS)
    if prm["duplicates"] not in A.DUPLICATE_MODES:
        raise ValueError(f"mssa: duplicates must be one of {sorted(A.DUPLICATE_MODES)}")
    if prm["step_form"] not in ("canonical", "range"):
        raise ValueError("mssa: step_form must be 'canonical' or 'range'")
    if int(prm["archive_size"]) < 1:
        raise ValueError("mssa: archive_size must be >= 1")
    clean = variant == "clean"
    N, D, T = pop_size, len(lower), iterations
    n_lead = n_leaders(N, prm["leader_share"])
    lower = np.ascontiguousarray(lower, dtype=np.float64)
    upper = np.ascontiguousarray(upper, dtype=np.float64)
    evaluate = Evaluator(fun, budget_cap(variant, N, T))
    X = np.ascontiguousarray(initial_population(rng, lower, upper, N, x0))
    XA = np.empty((0, D))
    FA = None
    args = (lower, upper, int(prm["archive_size"]), float(prm["niche_divisor"]),
            A.DUPLICATE_MODES[prm["duplicates"]], clean, prm["step_form"] == "canonical",
            n_lead)
    for t in range(1, T + 1):
        F = np.ascontiguousarray(evaluate(X))
        if FA is None:
            FA = np.empty((0, F.shape[1]))
        c1 = c1_schedule(t, T, prm["c1_scale"], prm["c1_decay"])
        # spins: N deletions at most (archive <= capacity before the merge), the food, c2, c3
        u = rng.random(N + 1 + 2 * n_lead * D)
        XA, FA, X = _iteration(XA, FA, X, F, u, c1, *args)
    if clean and evaluate.n_evals != N * T:
        raise AssertionError(f"mssa clean spent {evaluate.n_evals} evaluations, not {N * T}")
    return OptimizeResult(XA, FA, evaluate.n_evals, "mssa", variant, prm)
