"""The archive library (planner/optimizers/archive) restated in plain numpy, one line of the
reference codes at a time (docs/optimizers.md section 2).

Slow and obvious on purpose: every function here draws its random numbers from an object with
``random()`` (a ``numpy.random.Generator``, or :class:`Scripted` to replay the spins a compiled
kernel was given), so the two can be compared spin for spin.
"""

from __future__ import annotations

import numpy as np


class Scripted:
    """Stands in for a Generator: replays uniforms one at a time, ``integers(n)`` as
    ``floor(u n)`` (MATLAB's ``randi``, as the kernels draw members)."""

    def __init__(self, u):
        self.u = list(np.ravel(u))

    def random(self, size=None):
        assert size is None
        return self.u.pop(0)

    def integers(self, n):
        return min(int(self.u.pop(0) * n), n - 1)


# ------------------------------------------------------------------------------------------
# dominance and duplicates (2.1)


def dominates(a: np.ndarray, b: np.ndarray) -> bool:
    """``a`` dominates ``b``: no worse in every objective, better in one (minimisation)."""
    return bool(np.all(a <= b) and np.any(a < b))


def nondominated_mask_general(F: np.ndarray) -> np.ndarray:
    """True for rows no other row dominates; any number of objectives, O(n^2)."""
    F = np.asarray(F, dtype=np.float64)
    le = np.all(F[:, None, :] <= F[None, :, :], axis=2)
    lt = np.any(F[:, None, :] < F[None, :, :], axis=2)
    return ~np.any(le & lt, axis=0)


def nondominated_brute(F: np.ndarray, duplicates: str) -> np.ndarray:
    """The non-dominated mask by definition, with the duplicate rules keep / first / drop."""
    n = len(F)
    dominated = [any(dominates(F[j], F[i]) for j in range(n) if j != i) for i in range(n)]
    out = []
    for i in range(n):
        same = [j for j in range(n) if np.array_equal(F[j], F[i])]
        if dominated[i]:
            out.append(False)
        elif duplicates == "keep":
            out.append(True)
        elif duplicates == "first":
            out.append(same[0] == i)
        else:
            out.append(len(same) == 1)
    return np.array(out, dtype=bool)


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


def merge_archive(XA, FA, X, F, duplicates: str = "first", tol: float | None = None):
    """Non-dominated set of archive ∪ new points, archive rows first, then the tolerance rule."""
    Xc, Fc = np.vstack([XA, X]), np.vstack([FA, F])
    mask = nondominated_brute(Fc, duplicates)
    Xc, Fc = Xc[mask], Fc[mask]
    if tol is not None:
        keep = dedupe_mask(Fc, tol)
        Xc, Fc = Xc[keep], Fc[keep]
    return Xc, Fc


# ------------------------------------------------------------------------------------------
# roulette wheels (2.4)


def roulette_mirjalili(weights: np.ndarray, rng) -> int:
    """First index whose cumulative weight exceeds ``U(0,1) * total``; -1 if none."""
    c = np.cumsum(np.asarray(weights, dtype=np.float64))
    with np.errstate(invalid="ignore"):  # 0 * inf: no index qualifies, as in MATLAB
        u = rng.random() * c[-1]
    hits = np.flatnonzero(c > u)
    return int(hits[0]) if hits.size else -1


def roulette_yarpiz(p: np.ndarray, rng) -> int:
    """First index with ``U(0,1) <= cumsum(p / sum(p))`` among the positive weights; when the
    weights cannot be normalised or none qualifies, the first positive one (-1 if none)."""
    p = np.asarray(p, dtype=np.float64)
    positive = np.flatnonzero(p > 0)
    first = int(positive[0]) if positive.size else -1
    total = p[positive].sum() if positive.size else 0.0
    u = rng.random()
    if not np.isfinite(total) or total <= 0:
        return first
    acc = 0.0
    for i in positive:
        acc += p[i] / total
        if u <= acc:
            return int(i)
    return first


# ------------------------------------------------------------------------------------------
# niche counts (2.2)


def niche_counts(F: np.ndarray, divisor: float = 20.0, at_least_one: bool = False) -> np.ndarray:
    """Mirjalili's ``RankingProcess``: neighbours within ``range_k / divisor`` in every objective,
    the point itself included; a zero range gives 0 everywhere."""
    F = np.asarray(F, dtype=np.float64)
    r = (F.max(axis=0) - F.min(axis=0)) / divisor
    near = np.all(np.abs(F[:, None, :] - F[None, :, :]) < r, axis=2)
    counts = near.sum(axis=1).astype(np.float64)
    return np.maximum(counts, 1.0) if at_least_one else counts


def select_leader_by_niche(F, rng, divisor: float = 20.0, at_least_one: bool = False) -> int:
    """Roulette with weights ``1 / count`` (a zero count weighs inf); a failed spin gives 0."""
    counts = niche_counts(F, divisor, at_least_one)
    with np.errstate(divide="ignore"):
        idx = roulette_mirjalili(1.0 / counts, rng)
    return max(idx, 0)


def delete_by_niche(X, F, capacity: int, rng, divisor: float = 20.0, refresh: bool = False):
    """Remove members until ``capacity`` remain, each by roulette with weights ``count``
    (Eq. 19): counts computed once (reference) or, with ``refresh``, recomputed on the
    survivors, at least 1, before every removal.  A failed spin removes the first survivor."""
    alive = np.ones(len(F), dtype=bool)
    counts = niche_counts(F, divisor)
    for _ in range(len(F) - capacity):
        idx = np.flatnonzero(alive)
        w = niche_counts(F[idx], divisor, at_least_one=True) if refresh else counts[idx]
        k = roulette_mirjalili(w, rng)
        alive[idx[max(k, 0)]] = False
    return X[alive], F[alive]


def delete_by_keys(F, n_remove: int, u: np.ndarray, divisor: float = 20.0) -> np.ndarray:
    """Survivor mask of the one-pass deletion with Efraimidis-Spirakis keys ``log(u) / count``
    (counts computed once); members of count 0 go last, first first."""
    counts = niche_counts(F, divisor)
    alive = np.ones(len(F), dtype=bool)
    with np.errstate(divide="ignore"):
        keys = np.where(counts > 0, np.log(u) / np.where(counts > 0, counts, 1.0), -np.inf)
    positive = int(np.count_nonzero(counts > 0))
    drop = np.argsort(-keys, kind="stable")[:min(n_remove, positive)]
    alive[drop] = False
    rest = n_remove - len(drop)
    if rest > 0:
        alive[np.flatnonzero(alive)[:rest]] = False
    return alive


# ------------------------------------------------------------------------------------------
# hypercube grid (2.3)


def grid_edges(F: np.ndarray, n_edges: int, alpha: float = 0.1) -> np.ndarray:
    """Edges per objective, shape (M, n_edges), on ``[min - alpha range, max + alpha range]``.

    One ``linspace`` per objective, as the MATLAB codes loop over objectives: numpy's
    linspace over all objectives at once switches every column to its zero-step formula as
    soon as one objective has a zero range, which moves edges by an ulp.
    """
    F = np.asarray(F, dtype=np.float64)
    lo, hi = F.min(axis=0), F.max(axis=0)
    span = hi - lo
    return np.array([np.linspace(a, b, n_edges)
                     for a, b in zip(lo - alpha * span, hi + alpha * span, strict=True)])


def grid_index(F: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Cell id per row: per objective ``searchsorted(side="right")``, mixed radix with
    ``n_edges + 1`` cells each, first objective most significant."""
    F = np.atleast_2d(np.asarray(F, dtype=np.float64))
    n_cells = edges.shape[1] + 1
    cell = np.zeros(len(F), dtype=np.int64)
    for k in range(F.shape[1]):
        cell = cell * n_cells + np.searchsorted(edges[k], F[:, k], side="right")
    return cell


def grid_select(cells: np.ndarray, rng, weight) -> int:
    """A member chosen by Yarpiz's wheel over the occupied cells with ``weight(occupancy)``,
    then uniformly among the cell's members (in index order)."""
    occupied, counts = np.unique(cells, return_counts=True)
    c = roulette_yarpiz(weight(counts.astype(np.float64)), rng)
    members = np.flatnonzero(cells == occupied[c])
    return int(members[rng.integers(len(members))])


def grid_delete(cells: np.ndarray, n_remove: int, rng, weight) -> np.ndarray:
    """Mask of survivors after removing ``n_remove`` members, one at a time: a cell by roulette
    with ``weight(occupancy)`` (occupancy recomputed each time), then a member uniformly."""
    alive = np.ones(len(cells), dtype=bool)
    for _ in range(n_remove):
        idx = np.flatnonzero(alive)
        k = grid_select(cells[idx], rng, weight)
        alive[idx[k]] = False
    return alive
