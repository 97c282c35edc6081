"""Non-dominated sorting and crowding: NSGA-II's ranking of a population (docs/optimizers.md
section 7; Deb et al. 2002, as Yarpiz YPEA120 writes it).

Both ranking paths (:func:`fronts_2d`, an O(n log n) sweep for two objectives, and
:func:`fronts_general`, Deb's O(M n^2) sort) list each front in Yarpiz's order (F1 by index;
front k+1 in the order its members lose their last dominator while front k is walked), because
that order decides which of several tied points (clones are common here) a stable sort puts at
a front's ends; tests check that the two paths agree exactly.  :func:`constrained_fronts` is
Deb's constrained sort (section 2.5), :func:`crowding` Yarpiz's crowding distance with the
zero-range [bug] guarded, :func:`sort_population` Yarpiz's ``SortPopulation`` and
:func:`survive` one generation's truncation.  Plain arrays in and out, compiled with numba.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from planner.optimizers.archive.dominance import lex_order, one_violation

_SMALL = 32  # below this many items an insertion sort beats np.argsort's call and allocation


@njit(cache=True, inline="always")
def _stable_argsort(vals, out):
    """Stable argsort of ``vals`` into ``out`` (an insertion sort for small inputs)."""
    size = len(vals)
    if size > _SMALL:
        out[:] = np.argsort(vals, kind="mergesort")
        return
    for p in range(size):
        v = vals[p]
        q = p
        while q > 0 and vals[out[q - 1]] > v:
            out[q] = out[q - 1]
            q -= 1
        out[q] = p


@njit(cache=True)
def fronts_general(F):
    """Yarpiz ``NonDominatedSorting`` as written: Deb's O(M n^2) sort, any number of objectives.

    Returns rank (1-based), the fronts one after another in Yarpiz's order, and front offsets.
    """
    n, m = F.shape
    dom = np.zeros((n, n), dtype=np.bool_)
    count = np.zeros(n, dtype=np.int64)
    for i in range(n):
        for j in range(i + 1, n):
            le_ij = True
            lt_ij = False
            le_ji = True
            lt_ji = False
            for k in range(m):
                a = F[i, k]
                b = F[j, k]
                if a > b:
                    le_ij = False
                    lt_ji = True
                elif a < b:
                    le_ji = False
                    lt_ij = True
            if le_ij and lt_ij:
                dom[i, j] = True
                count[j] += 1
            if le_ji and lt_ji:
                dom[j, i] = True
                count[i] += 1
    rank = np.zeros(n, dtype=np.int64)
    order = np.empty(n, dtype=np.int64)
    starts = np.zeros(n + 1, dtype=np.int64)
    filled = 0
    for i in range(n):
        if count[i] == 0:
            order[filled] = i
            rank[i] = 1
            filled += 1
    n_fronts = 1
    starts[1] = filled
    lo = 0
    while filled > lo:
        hi = filled
        for p in range(lo, hi):
            i = order[p]
            for j in range(n):  # a DominationSet is in ascending index order
                if dom[i, j]:
                    count[j] -= 1
                    if count[j] == 0:
                        order[filled] = j
                        rank[j] = n_fronts + 1
                        filled += 1
        lo = hi
        if filled > lo:
            n_fronts += 1
            starts[n_fronts] = filled
    return rank, order, starts[:n_fronts + 1]


@njit(cache=True)
def fronts_2d(F, limit):
    """The same output as :func:`fronts_general` for two objectives, in about O(n log n).

    Ranks: sweep the points in lexicographic (f1, f2) order; front k dominates the next point
    iff its last member (the one with the least f2) has a smaller f2, or the same f2 and a
    smaller f1, and that test is monotone in k, so a binary search finds the rank.  Identical
    points never dominate each other and share a rank.  Yarpiz's order of front k+1 is by the
    position, in front k's order, of each member's last dominator there, then by index.
    Fronts that start at or after position ``limit`` (cut by truncation anyway) keep their
    lexicographic order.
    """
    n = F.shape[0]
    o = lex_order(F)
    rank = np.zeros(n, dtype=np.int64)
    tail1 = np.empty(n)
    tail2 = np.empty(n)
    n_fronts = 0
    for p in range(n):
        i = o[p]
        a1 = F[i, 0]
        a2 = F[i, 1]
        lo = 0
        hi = n_fronts  # first front that does not dominate i lies in [lo, hi]
        while lo < hi:
            mid = (lo + hi) // 2
            if tail2[mid] < a2 or (tail2[mid] == a2 and tail1[mid] < a1):
                lo = mid + 1
            else:
                hi = mid
        rank[i] = lo + 1
        tail1[lo] = a1
        tail2[lo] = a2
        if lo == n_fronts:
            n_fronts += 1
    sizes = np.zeros(n_fronts + 1, dtype=np.int64)
    for i in range(n):
        sizes[rank[i]] += 1
    starts = np.zeros(n_fronts + 1, dtype=np.int64)
    for k in range(n_fronts):
        starts[k + 1] = starts[k] + sizes[k + 1]
    # members of each front in lexicographic order, then Yarpiz's order
    lex = np.empty(n, dtype=np.int64)
    fill = starts[:n_fronts].copy()
    for p in range(n):
        i = o[p]
        k = rank[i] - 1
        lex[fill[k]] = i
        fill[k] += 1
    order = np.empty(n, dtype=np.int64)
    pos = np.empty(n, dtype=np.int64)  # position of each point within its front's order
    p = 0
    for i in range(n):  # F1 in index order
        if rank[i] == 1:
            order[p] = i
            pos[i] = p
            p += 1
    key = np.empty(n, dtype=np.int64)
    srt = np.empty(n, dtype=np.int64)
    for k in range(1, n_fronts):
        ps, pe = starts[k - 1], starts[k]
        s0, s1 = starts[k], starts[k + 1]
        if s0 >= limit:
            order[s0:] = lex[s0:]
            break
        size = s1 - s0
        if size == 1:  # nothing to order (common: penalised problems give chains of fronts)
            order[s0] = lex[s0]
            pos[lex[s0]] = 0
            continue
        # Along front k-1 in lexicographic order f1 rises and f2 falls, so j's dominators
        # there (f1 and f2 no larger than j's) are a window [b, a); both ends only move
        # forward as j walks front k in the same order.
        a = ps
        b = ps
        for p in range(s0, s1):
            j = lex[p]
            while a < pe and F[lex[a], 0] <= F[j, 0]:
                a += 1
            while b < pe and F[lex[b], 1] > F[j, 1]:
                b += 1
            last = -1
            for q in range(b, a):
                last = max(last, pos[lex[q]])
            key[p - s0] = last * n + j
        _stable_argsort(key[:size], srt[:size])
        for p in range(size):
            j = lex[s0 + srt[p]]
            order[s0 + p] = j
            pos[j] = p
    return rank, order, starts


@njit(cache=True)
def fronts(F, limit):
    """The fronts by Pareto dominance in Yarpiz's order: the sweep for two objectives, else
    Deb's sort.  NaN objectives never dominate nor are dominated in Yarpiz's test; the sweep's
    ordering cannot express that, so such sets take the literal path."""
    if F.shape[1] == 2 and not np.isnan(F).any():
        return fronts_2d(F, limit)
    return fronts_general(F)


@njit(cache=True)
def constrained_fronts(F, cv, limit):
    """Deb's constrained non-dominated sort (section 2.5): the rows grouped by violation in
    ascending order, the feasible ones (0) first, and each group sorted into Pareto fronts by
    :func:`fronts` (its rows in index order), the fronts of one group ranked after those of
    the last.  With one violation for every row (all feasible) this is :func:`fronts` of F.
    Same output as :func:`fronts`: rank (1-based), the fronts in order, front offsets."""
    n = F.shape[0]
    if one_violation(cv):
        return fronts(F, limit)
    o = np.argsort(cv, kind="mergesort")  # stable: each group in index order
    rank = np.zeros(n, dtype=np.int64)
    order = np.empty(n, dtype=np.int64)
    starts = np.zeros(n + 1, dtype=np.int64)
    n_fronts = 0
    s = 0
    while s < n:
        e = s + 1
        while e < n and cv[o[e]] == cv[o[s]]:
            e += 1
        if e - s == 1:  # the common case among infeasible points: a front of its own
            order[s] = o[s]
            rank[o[s]] = n_fronts + 1
            n_fronts += 1
            starts[n_fronts] = e
        else:
            group = o[s:e]
            g_rank, g_order, g_starts = fronts(F[group], max(limit - s, 0))
            for p in range(e - s):
                order[s + p] = group[g_order[p]]
                rank[group[p]] = n_fronts + g_rank[p]
            for k in range(1, g_starts.shape[0]):
                starts[n_fronts + k] = s + g_starts[k]
            n_fronts += g_starts.shape[0] - 1
        s = e
    return rank, order, starts[:n_fronts + 1]


@njit(cache=True)
def _f2_order(F, members, by_f1, out):
    """The stable f2 order of a front's ``members`` from their stable f1 order, two objectives
    without NaN: along a front f2 falls as f1 rises, and equal f1 means a copy (equal f2), so
    the f2 order is the f1 order's runs of copies taken last to first, each run as it is."""
    size = by_f1.shape[0]
    q = 0
    e = size
    while e > 0:
        b = e - 1
        while b > 0 and F[members[by_f1[b - 1]], 0] == F[members[by_f1[e - 1]], 0]:
            b -= 1
        for p in range(b, e):
            out[q] = by_f1[p]
            q += 1
        e = b


@njit(cache=True)
def crowding(F, order, starts, limit):
    """Yarpiz ``CalcCrowdingDistance`` per front, with the zero-range [bug] guarded; fronts
    starting at or after ``limit`` are skipped (left at 0)."""
    n, m = F.shape
    crowd = np.zeros(n)
    vals = np.empty(n)
    so = np.empty(n, dtype=np.int64)
    by_f1 = np.empty(n, dtype=np.int64)
    for f in range(len(starts) - 1):
        if starts[f] >= limit:
            break
        members = order[starts[f]:starts[f + 1]]
        size = len(members)
        if size <= 2:  # both ends of every objective: infinite
            for p in range(size):
                crowd[members[p]] = np.inf
            continue
        nan = False
        for k in range(m):
            for p in range(size):
                vals[p] = F[members[p], k]
                nan = nan or np.isnan(vals[p])
            if k == 1 and m == 2 and not nan:
                _f2_order(F, members, by_f1[:size], so[:size])
            else:
                _stable_argsort(vals[:size], so[:size])  # MATLAB's sort is stable
            if k == 0:
                by_f1[:size] = so[:size]
            span = abs(vals[so[0]] - vals[so[size - 1]])
            crowd[members[so[0]]] += np.inf
            if span > 0.0:  # a zero range (only clones) leaves interiors at 0, not 0/0 = NaN
                for p in range(1, size - 1):
                    crowd[members[so[p]]] += abs(vals[so[p + 1]] - vals[so[p - 1]]) / span
            crowd[members[so[size - 1]]] += np.inf
    return crowd


@njit(cache=True)
def rank_and_crowding(F, cv, limit):
    """Rank (by constraint domination, violations ``cv``) and crowding (on F), exact for every
    front that starts before position ``limit``."""
    rank, order, starts = constrained_fronts(F, cv, limit)
    return rank, crowding(F, order, starts, limit), starts


@njit(cache=True)
def sort_population(F, cv, limit):
    """Yarpiz ``SortPopulation``: stable sort by crowding descending, then stable by rank.

    Equivalently: the fronts in rank order, each in index order and then stably by crowding
    descending.  Only the first ``limit`` positions are guaranteed (truncation cuts the rest).
    Returns the permutation, and rank and crowding in the new order.
    """
    rank, crowd, starts = rank_and_crowding(F, cv, limit)
    return _by_rank_and_crowding(rank, crowd, starts, limit)


@njit(cache=True)
def _by_rank_and_crowding(rank, crowd, starts, limit):
    """:func:`sort_population`'s permutation (and rank and crowding in its order) from the
    rank, crowding and front offsets."""
    n = rank.shape[0]
    perm = np.empty(n, dtype=np.int64)
    fill = starts[:-1].copy()
    for i in range(n):
        perm[fill[rank[i] - 1]] = i
        fill[rank[i] - 1] += 1
    vals = np.empty(n)
    so = np.empty(n, dtype=np.int64)
    seg = np.empty(n, dtype=np.int64)
    for k in range(len(starts) - 1):
        s0, s1 = starts[k], starts[k + 1]
        if s0 >= limit:
            break
        size = s1 - s0
        if size < 2:
            continue
        for p in range(size):
            seg[p] = perm[s0 + p]
            vals[p] = -crowd[seg[p]]
        _stable_argsort(vals[:size], so[:size])
        for p in range(size):
            perm[s0 + p] = seg[so[p]]
    return perm, rank[perm], crowd[perm]


@njit(cache=True)
def survive(F, cv, n_keep):
    """One generation's selection: sort the merged set, keep the first ``n_keep``, then rank,
    crowd and sort the survivors again (Yarpiz does both).  Indices into F, and their ranks."""
    perm, rank, _ = sort_population(F, cv, n_keep)
    keep = perm[:n_keep]
    Fk = np.empty((n_keep, F.shape[1]))
    for p in range(n_keep):
        Fk[p] = F[keep[p]]
    if rank[n_keep - 1] == 1:  # every survivor in the first front (common once converged)
        perm2, rank, _ = sort_one_front(Fk, n_keep)
    else:
        perm2, rank, _ = sort_population(Fk, cv[keep], n_keep)
    return keep[perm2], rank


@njit(cache=True)
def sort_one_front(F, limit):
    """:func:`sort_population` of points that are all in the first front, as survivors from
    the first front of a larger set are: no point dominates another, and all have the least
    violation of that set, so each ranking path (:func:`constrained_fronts`) makes them one
    front in index order; only the crowding is left to compute."""
    n = F.shape[0]
    order = np.arange(n)
    starts = np.array([0, n])
    return _by_rank_and_crowding(np.ones(n, dtype=np.int64), crowding(F, order, starts, limit),
                                 starts, limit)
