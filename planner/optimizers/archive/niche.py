"""Mirjalili's niche archive of MOMVO and MSSA (docs/optimizers.md section 2.2).

A member's niche count is the number of members (itself included) within ``range_k / divisor``
of it in every objective k (``RankingProcess``).  Crowded members are deleted first: on
overflow, members are removed one at a time by roulette with weights ``count`` (Eq. 19).
Sparse members lead: the leader (MOMVO's ``Best``, MSSA's food source) is drawn by roulette
with weights ``1 / count`` (the paper's ``P_i = c / N_i``).  Both roulettes are Mirjalili's
wheel (:mod:`~planner.optimizers.archive.wheels`).

The reference codes compute the counts once per overflow [quirk], and with a zero range (a
one-member archive) every count is 0, whose infinite leader weight the wheel resolves to the
first member.  ``refresh=True`` (the clean variants) lifts counts to at least 1 and recomputes
them after every removal.

Every random number is passed in: spins ``u`` in [0, 1), drawn by the caller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from configmodel import param
from planner import fpmath
from planner.optimizers.archive import dominance, wheels
from planner.optimizers.archive.dominance import DUPLICATES, ConstraintParams


@dataclass(frozen=True)
class NicheParams(ConstraintParams):
    """The niche archive's parameters, part of MOMVO's and MSSA's."""

    archive_size: int = param(100, range=(1, 100_000), doc="archive capacity")
    niche_divisor: float = param(20.0, positive=True, range=(0.0, 1e6),
                                 doc="niche radius = objective range / divisor (section 2.2)")
    duplicates: str = param("first", choices=DUPLICATES,
                            doc="identical objective vectors in the archive (section 2.1): the "
                            "first copy stays; 'drop' is Mirjalili's merge [bug]")
    # variant behaviour, set by the presets only
    refresh_counts: bool = False  # counts >= 1, recomputed after every deletion


@njit(cache=True)
def radius(F, alive, divisor):
    """``(max_k - min_k) / divisor`` over the alive rows."""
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
def _counts(F, alive, r, by_f1=None):
    """Niche counts of the alive rows for radius ``r`` (0 for dead rows).

    The same counts as the all-pairs loop: rows are visited in f1 order and each row is only
    compared with the rows after it whose f1 lies within ``r_1`` (``fl(a - b)`` is monotone in
    ``a``, so the window ends exactly where the all-pairs test would start failing in f1).
    Each pair is tested once whatever the order of equal f1s, so any f1 order will do: a
    caller that has every row of F in f1 order already (``by_f1``, NaN f1 last) passes it
    instead of having the rows sorted again.
    """
    n = F.shape[0]
    if by_f1 is None:
        idx = np.flatnonzero(alive)
        order = idx[np.argsort(F[idx, 0])]
    else:
        order = by_f1[alive[by_f1]]
    if F.shape[1] == 2:
        staircase = _staircase_counts(F, order, r)
        if staircase.shape[0] == n:
            return staircase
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
def _staircase_counts(F, order, r):
    """:func:`_counts` of two objectives when the rows, in f1 order, have a non-increasing f2
    (an archive: a non-dominated set), in O(n) after the sort; an empty array otherwise.

    Along such a staircase the rows within ``r_1`` of a row in f1 are one run of the order and
    those within ``r_2`` in f2 another (``fl(a - b)`` is monotone in ``a``), and both runs move
    forward with the row, so two pairs of pointers find them: the count is the size of their
    overlap, the very pairs the all-pairs test accepts.  Values must be finite (inf - inf
    breaks the monotony), as an optimizer's objectives are.
    """
    k = order.shape[0]
    n = F.shape[0]
    counts = np.zeros(n)
    if not (r[0] > 0.0 and r[1] > 0.0):  # (or NaN): no row is near any, itself included
        return counts
    for p in range(k):
        a, b = F[order[p], 0], F[order[p], 1]
        if not (np.isfinite(a) and np.isfinite(b)):
            return np.empty(0)
        if p > 0 and b > F[order[p - 1], 1]:
            return np.empty(0)
    lo1 = hi1 = lo2 = hi2 = 0
    for p in range(k):
        a, b = F[order[p], 0], F[order[p], 1]
        while not abs(F[order[lo1], 0] - a) < r[0]:
            lo1 += 1
        hi1 = max(hi1, p + 1)
        while hi1 < k and abs(F[order[hi1], 0] - a) < r[0]:
            hi1 += 1
        while not abs(F[order[lo2], 1] - b) < r[1]:
            lo2 += 1
        hi2 = max(hi2, p + 1)
        while hi2 < k and abs(F[order[hi2], 1] - b) < r[1]:
            hi2 += 1
        counts[order[p]] = float(min(hi1, hi2) - max(lo1, lo2))
    return counts


@njit(cache=True)
def counts(F, divisor, at_least_one, by_f1=None):
    """Every member's niche count; with a zero range all are 0, lifted to 1 by
    ``at_least_one``.  ``by_f1``: the members in f1 order, when the caller has it."""
    alive = np.ones(F.shape[0], dtype=np.bool_)
    c = _counts(F, alive, radius(F, alive, divisor), by_f1)
    if at_least_one:
        c = np.maximum(c, 1.0)
    return c


@njit(cache=True)
def leader(F, divisor, refresh, u, by_f1=None):
    """The leader's row: roulette with weights ``1 / count`` (a count of 0 weighs inf).

    An empty archive has no leader: only the bug-compatible rule ``duplicates="drop"`` can
    empty it, and the reference code fails there too.
    """
    if F.shape[0] == 0:
        raise ValueError("the archive is empty: duplicates='drop' removed every member")
    c = counts(F, divisor, refresh, by_f1)
    w = np.empty(c.shape[0])
    for i in range(c.shape[0]):
        w[i] = 1.0 / c[i] if c[i] > 0 else np.inf
    return max(wheels.mirjalili(w, wheels.total(w), u), 0)


@njit(cache=True)
def delete_by_spins(F, n_remove, u, divisor, refresh, by_f1=None):
    """Survivor mask after ``n_remove`` removals, one wheel spin ``u[s]`` each (Eq. 19).

    Each spin is Mirjalili's wheel over the members in archive order with weights ``count``
    (0 for the removed); a failed spin (all-zero weights) removes the first survivor.  With
    ``refresh`` the counts are the survivors', at least 1, after every removal: kept up to date
    by decrementing the removed member's neighbours, with a full recount only when the removal
    changed the objective range (and so the radius).  The weights are whole numbers, so the
    running total stays exact.
    """
    n, m = F.shape
    alive = np.ones(n, dtype=np.bool_)
    r = radius(F, alive, divisor)
    c = _counts(F, alive, r, by_f1)
    w = np.maximum(c, 1.0) if refresh else c.copy()
    w_total = wheels.total(w)
    lo = np.empty(m)
    hi = np.empty(m)
    for k in range(m):
        lo[k] = F[:, k].min()
        hi[k] = F[:, k].max()
    for s in range(n_remove):
        victim = wheels.mirjalili(w, w_total, u[s])
        if victim < 0:
            victim = np.flatnonzero(alive)[0]
        alive[victim] = False
        w_total -= w[victim]
        w[victim] = 0.0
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
                    c[j] -= 1.0
                    new_w = max(c[j], 1.0)
                    w_total -= w[j] - new_w
                    w[j] = new_w
        else:
            r = radius(F, alive, divisor)
            c = _counts(F, alive, r, by_f1)
            w_total = 0.0
            for i in range(n):
                w[i] = max(c[i], 1.0) if alive[i] else 0.0
                w_total += w[i]
    return alive


@njit(cache=True)
def delete_by_keys(F, n_remove, log_u, divisor, by_f1=None):
    """Survivor mask after ``n_remove`` removals with the counts computed once, drawn in one
    pass: member i gets the key ``log(u_i) / count_i`` and the largest keys go (Efraimidis and
    Spirakis' weighted sampling without replacement, the same distribution as one spin per
    removal).  Members of count 0 go only once the others are exhausted, in archive order.

    ``log_u`` holds the ``log`` of one uniform per member, taken by the caller
    (:func:`shrink`: planner.fpmath's).
    """
    n = F.shape[0]
    c = counts(F, divisor, False, by_f1)
    neg_key = np.empty(n)
    n_positive = 0
    for i in range(n):
        if c[i] > 0:
            neg_key[i] = -(log_u[i] / c[i])
            n_positive += 1
        else:
            neg_key[i] = np.inf
    alive = np.ones(n, dtype=np.bool_)
    n_keyed = min(n_remove, n_positive)
    if n_keyed > 0:  # the n_keyed smallest negated keys go, ties by archive order
        cut = np.partition(neg_key, n_keyed - 1)[n_keyed - 1]  # (the keys are never NaN)
        at_cut = n_keyed
        for i in range(n):
            if neg_key[i] < cut:
                alive[i] = False
                at_cut -= 1
        for i in range(n):
            if at_cut == 0:
                break
            if neg_key[i] == cut:
                alive[i] = False
                at_cut -= 1
    rest = n_remove - n_keyed
    for i in range(n):
        if rest == 0:
            break
        if alive[i]:
            alive[i] = False
            rest -= 1
    return alive


@njit(cache=True)
def shrink(A, n_remove, u, divisor, refresh, keyed=False):
    """The archive ``A`` (:class:`~.dominance.Archive`) after ``n_remove`` niche deletions:
    one spin of ``u`` per removal (:func:`delete_by_spins`), or, ``keyed``, one uniform of
    ``u`` per member whose ``log`` is its key (:func:`delete_by_keys`; planner.fpmath's
    ``log``, the same bits on every CPU, which neither numpy's vectorised log nor the C
    library's gives)."""
    if keyed:
        n = A.F.shape[0]
        log_u = np.empty(n)
        for i in range(n):
            log_u[i] = fpmath.log(u[i])
        alive = delete_by_keys(A.F, n_remove, log_u, divisor, A.order)
    else:
        alive = delete_by_spins(A.F, n_remove, u, divisor, refresh, A.order)
    return dominance.select(A, alive)
