"""Archive machinery shared by the optimizers (specs/optimizers.md section 2).

Plain arrays in and out.  Every stochastic function takes an explicit ``numpy.random.Generator``.

* non-dominated merges with the two families' duplicate rules (2.1),
* Mirjalili's niche counts, used for leader roulette (1/count) and deletion (count) (2.2),
* the hypercube grid of MOPSO / MOGWO, with leader and deletion roulettes over cells (2.3),
* the Mirjalili and Yarpiz roulette wheels, which differ (2.4).
"""

from __future__ import annotations

import numpy as np
from numba import njit

# ------------------------------------------------------------------------------------------
# dominance


def dominates(a: np.ndarray, b: np.ndarray) -> bool:
    """``a`` dominates ``b``: no worse in every objective, better in one (minimisation)."""
    return bool(np.all(a <= b) and np.any(a < b))


def nondominated_mask_general(F: np.ndarray) -> np.ndarray:
    """True for rows no other row dominates; any number of objectives, O(n^2)."""
    F = np.asarray(F, dtype=np.float64)
    le = np.all(F[:, None, :] <= F[None, :, :], axis=2)
    lt = np.any(F[:, None, :] < F[None, :, :], axis=2)
    return ~np.any(le & lt, axis=0)


def nondominated_mask(F: np.ndarray, duplicates: str = "keep") -> np.ndarray:
    """Mask of the non-dominated rows of F, in F's order.

    ``duplicates`` says what happens to identical objective vectors that are non-dominated:
    ``"keep"`` keeps every copy (Yarpiz ``DetermineDomination``, [quirk]); ``"first"`` keeps the
    first copy in F's order (the fix of Mirjalili's ``UpdateArchive`` [bug]); ``"drop"`` removes
    every copy (the bug itself, for bug-compatibility only).  Two objectives use an
    O(n log n) sweep; more use the O(n^2) test (:func:`nondominated_mask_jit`).
    """
    F = np.ascontiguousarray(np.atleast_2d(F), dtype=np.float64)
    if F.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    return nondominated_mask_jit(F, DUPLICATE_MODES[duplicates])


def dedupe_mask(F: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """Keep the first of rows whose objectives agree within ``tol`` in every coordinate."""
    F = np.asarray(F, dtype=np.float64)
    n = len(F)
    keep = np.ones(n, dtype=bool)
    for i in range(n):
        if keep[i]:
            close = np.all(np.abs(F[i + 1:] - F[i]) <= tol, axis=1)
            keep[i + 1:] &= ~close
    return keep


def merge_archive(XA: np.ndarray, FA: np.ndarray, X: np.ndarray, F: np.ndarray,
                  duplicates: str = "first") -> tuple[np.ndarray, np.ndarray]:
    """Non-dominated set of archive ∪ new points (2.1); archive rows come first."""
    Xc = np.vstack([XA, X])
    Fc = np.vstack([FA, F])
    mask = nondominated_mask(Fc, duplicates)
    return Xc[mask], Fc[mask]


# ------------------------------------------------------------------------------------------
# roulette wheels (2.4)


def roulette_mirjalili(weights: np.ndarray, rng: np.random.Generator) -> int:
    """First index whose cumulative weight exceeds ``U(0,1) * total``; -1 if none.

    Negative, zero or infinite weights behave as the MATLAB original does (3.3).
    """
    c = np.cumsum(np.asarray(weights, dtype=np.float64))
    u = rng.random() * c[-1]
    hits = np.flatnonzero(c > u)
    return int(hits[0]) if hits.size else -1


def roulette_yarpiz(p: np.ndarray, rng: np.random.Generator) -> int:
    """First index with ``U(0,1) <= cumsum(p / sum(p))``; 0 when that is undefined."""
    p = np.asarray(p, dtype=np.float64)
    total = p.sum()
    if not np.isfinite(total) or total <= 0:
        return 0
    hits = np.flatnonzero(rng.random() <= np.cumsum(p / total))
    return int(hits[0]) if hits.size else 0


# ------------------------------------------------------------------------------------------
# niche counts (2.2)


def niche_counts(F: np.ndarray, divisor: float = 20.0, at_least_one: bool = False) -> np.ndarray:
    """Mirjalili's ``RankingProcess``: neighbours within ``range_k / divisor`` in every objective.

    The point itself counts.  With a zero range the strict test never holds and every count is
    0; ``at_least_one`` (clean mode) lifts counts to 1.
    """
    F = np.ascontiguousarray(F, dtype=np.float64)
    r = (F.max(axis=0) - F.min(axis=0)) / divisor
    counts = _neighbour_counts(F, r)
    return np.maximum(counts, 1.0) if at_least_one else counts


@njit(cache=True)
def _neighbour_counts(F, r):
    n, m = F.shape
    counts = np.zeros(n)
    for i in range(n):
        for j in range(i, n):
            near = True
            for k in range(m):
                if not abs(F[j, k] - F[i, k]) < r[k]:
                    near = False
                    break
            if near:
                counts[i] += 1.0
                if j != i:
                    counts[j] += 1.0
    return counts


def select_leader_by_niche(F: np.ndarray, rng: np.random.Generator, divisor: float = 20.0,
                           at_least_one: bool = False) -> int:
    """Leader / food by roulette with weights ``1 / count`` (the paper's ``P_i = c / N_i``).

    Counts of zero give infinite weights, which the Mirjalili wheel resolves to index 0.
    """
    counts = niche_counts(F, divisor, at_least_one)
    with np.errstate(divide="ignore"):
        idx = roulette_mirjalili(1.0 / counts, rng)
    return max(idx, 0)


def delete_by_niche(X: np.ndarray, F: np.ndarray, capacity: int, rng: np.random.Generator,
                    divisor: float = 20.0, refresh: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Remove members until ``capacity`` remain, each by roulette with weights ``count`` (Eq. 19).

    The reference computes the counts once [quirk]; ``refresh=True`` recomputes them after every
    removal (clean mode).  A failed roulette (all-zero weights) removes the first member.

    With fixed counts, removing one member at a time by roulette is weighted sampling without
    replacement, drawn here in one pass with Efraimidis-Spirakis keys ``u^(1/w)`` (the same
    distribution as the sequential wheel, without ``extra`` Python-level spins).
    """
    extra = len(F) - capacity
    if extra <= 0:
        return X, F
    alive = np.ones(len(F), dtype=bool)
    counts = niche_counts(F, divisor, at_least_one=refresh)
    if not refresh:
        u = rng.random(len(F))
        if np.any(counts > 0):
            with np.errstate(divide="ignore"):
                keys = np.where(counts > 0, np.log(u) / np.where(counts > 0, counts, 1.0),
                                -np.inf)
            # members with zero weight go only once the positive ones are exhausted, first first
            positive = int(np.count_nonzero(counts > 0))
            drop = np.argsort(-keys, kind="stable")[:min(extra, positive)]
            alive[drop] = False
            rest = extra - len(drop)
        else:
            rest = extra
        if rest > 0:
            alive[np.flatnonzero(alive)[:rest]] = False
        return X[alive], F[alive]
    for _ in range(extra):
        idx_alive = np.flatnonzero(alive)
        if refresh:
            counts_alive = niche_counts(F[idx_alive], divisor, at_least_one=True)
        else:
            counts_alive = counts[idx_alive]
        k = roulette_mirjalili(counts_alive, rng)
        alive[idx_alive[max(k, 0)]] = False
    return X[alive], F[alive]


# ------------------------------------------------------------------------------------------
# hypercube grid (2.3)


def grid_edges(F: np.ndarray, n_edges: int, alpha: float = 0.1) -> np.ndarray:
    """Inner cell edges per objective, shape (M, n_edges), over the inflated range of F.

    Edges are equally spaced on ``[min - alpha * range, max + alpha * range]``; the open cells
    below the first and above the last edge make ``n_edges + 1`` cells per objective.
    """
    F = np.asarray(F, dtype=np.float64)
    lo, hi = F.min(axis=0), F.max(axis=0)
    span = hi - lo
    return np.linspace(lo - alpha * span, hi + alpha * span, n_edges).T


def grid_index(F: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Cell id of each row: per objective the first cell whose upper edge exceeds the value
    (``searchsorted(side="right")``), combined mixed-radix with ``n_edges + 1`` cells each."""
    F = np.atleast_2d(np.asarray(F, dtype=np.float64))
    n_cells = edges.shape[1] + 1
    cell = np.zeros(len(F), dtype=np.int64)
    for k in range(F.shape[1]):
        sub = np.searchsorted(edges[k], F[:, k], side="right")
        cell = cell * n_cells + sub
    return cell


def grid_select(cells: np.ndarray, rng: np.random.Generator, weight, wheel: str) -> int:
    """A member chosen by roulette over occupied cells with ``weight(occupancy)``, then uniformly.

    ``wheel`` is ``"yarpiz"`` (normalise, then the first ``r <= cumsum``: MOPSO, and MOGWO's own
    ``RouletteWheelSelection``) or ``"mirjalili"`` (a failed spin gives cell 0).
    """
    occupied, counts = np.unique(cells, return_counts=True)
    w = weight(counts.astype(np.float64))
    if wheel == "yarpiz":
        c = roulette_yarpiz(w, rng)
    else:
        c = max(roulette_mirjalili(w, rng), 0)
    members = np.flatnonzero(cells == occupied[c])
    return int(members[rng.integers(len(members))])


def grid_delete(cells: np.ndarray, n_remove: int, rng: np.random.Generator, weight,
                wheel: str) -> np.ndarray:
    """Mask of survivors after removing ``n_remove`` members, one at a time: a cell by roulette
    with ``weight(occupancy)`` (occupancy recomputed each time), then a member uniformly."""
    alive = np.ones(len(cells), dtype=bool)
    for _ in range(n_remove):
        idx = np.flatnonzero(alive)
        k = grid_select(cells[idx], rng, weight, wheel)
        alive[idx[k]] = False
    return alive


# ------------------------------------------------------------------------------------------
# compiled non-dominated mask, for optimizer loops that run inside numba (MSSA, MOGWO)

DUPLICATE_MODES = {"keep": 0, "first": 1, "drop": 2}


@njit(cache=True)
def nondominated_mask_jit(F, mode):
    """:func:`nondominated_mask` callable from numba code, the same mask bit for bit.

    ``mode`` is ``DUPLICATE_MODES[duplicates]`` (0 keep, 1 first, 2 drop).  ``F`` is a float64
    (n, m) array.  Two objectives use the lexicographic sweep (two stable argsorts stand in for
    ``lexsort``); any other m uses the O(n^2) pairwise test.
    """
    n, m = F.shape
    mask = np.zeros(n, dtype=np.bool_)
    if n == 0:
        return mask
    if m == 2:
        o = np.argsort(F[:, 1], kind="mergesort")
        order = o[np.argsort(F[o, 0], kind="mergesort")]
        best_before = np.inf  # minimum f2 over all earlier duplicate groups
        s = 0
        while s < n:
            i0 = order[s]
            e = s + 1
            while e < n and F[order[e], 0] == F[i0, 0] and F[order[e], 1] == F[i0, 1]:
                e += 1
            f2 = F[i0, 1]
            if f2 < best_before:
                if mode == 0:
                    for q in range(s, e):
                        mask[order[q]] = True
                elif mode == 1:
                    first = order[s]
                    for q in range(s + 1, e):
                        first = min(first, order[q])
                    mask[first] = True
                elif e - s == 1:
                    mask[i0] = True
            if f2 < best_before or np.isnan(f2):  # np.minimum.accumulate: NaN propagates
                best_before = f2
            s = e
        return mask
    for i in range(n):
        keep = True
        for j in range(n):
            if j == i:
                continue
            le = True
            lt = False
            same = True
            for k in range(m):
                if not F[j, k] <= F[i, k]:
                    le = False
                if F[j, k] < F[i, k]:
                    lt = True
                if F[j, k] != F[i, k]:
                    same = False
            if le and lt:
                keep = False
                break
            if same and (mode == 2 or (mode == 1 and j < i)):
                keep = False
                break
        mask[i] = keep
    return mask
