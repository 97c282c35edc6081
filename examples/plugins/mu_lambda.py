"""A (mu + lambda) evolution strategy with a non-dominated archive, as a quadmvo plugin.

Self-contained on purpose (numpy only, nothing from quadmvo): it shows the whole contract.

    algorithms = ["momvo", "examples.plugins.mu_lambda:optimize"]

The run spends exactly N T evaluations: the N random parents, then T - 1 generations of N
children.  A child is a parent (chosen uniformly) plus Gaussian noise of step ``sigma`` times
the box width, shrinking geometrically to ``sigma * sigma_decay`` at the end, clipped into the
box (the evaluator refuses any point outside it).  The next N parents are the best of parents
and children by non-dominated rank, then by crowding distance.  The archive keeps every
non-dominated point seen, cut to the ``archive_size`` least crowded; it is the result.
"""

from types import SimpleNamespace

import numpy as np


def nondominated(F):
    """Mask of the rows of F (minimised) that no other row dominates (exact duplicates do not
    dominate each other)."""
    if F.shape[1] == 2:  # by a sort: the waypoint problem has two objectives
        order = np.lexsort((F[:, 1], F[:, 0]))
        f1, f2 = F[order, 0], F[order, 1]
        best_before = np.minimum.accumulate(np.r_[np.inf, f2])  # [k]: min f2 of the first k
        group = np.searchsorted(f1, f1, side="left")  # first row with the same f1
        # dominated: an earlier row has a smaller f2, or a smaller f1 and no larger f2
        dominated = (best_before[:-1] < f2) | (best_before[group] <= f2)
        mask = np.empty(len(F), dtype=bool)
        mask[order] = ~dominated
        return mask
    le = np.all(F[:, None, :] <= F[None, :, :], axis=2)
    lt = np.any(F[:, None, :] < F[None, :, :], axis=2)
    return ~np.any(le & lt, axis=0)


def crowding(F):
    """Crowding distance of each row (infinite at the extremes of each objective)."""
    n, m = F.shape
    d = np.zeros(n)
    for k in range(m):
        order = np.argsort(F[:, k], kind="stable")
        span = F[order[-1], k] - F[order[0], k]
        d[order[[0, -1]]] = np.inf
        if n > 2 and span > 0:
            d[order[1:-1]] += (F[order[2:], k] - F[order[:-2], k]) / span
    return d


def best(F, count):
    """Indices of the ``count`` best rows: by non-dominated rank, then by crowding."""
    left, chosen = np.arange(len(F)), []
    while len(chosen) < count:
        front = left[nondominated(F[left])]
        if len(chosen) + len(front) > count:  # the last front is cut by crowding
            order = np.argsort(-crowding(F[front]), kind="stable")
            front = front[order[:count - len(chosen)]]
        chosen.extend(front.tolist())
        left = np.setdiff1d(left, front)
    return np.array(chosen)


def update_archive(AX, AF, X, F, size):
    """The non-dominated points of archive and newcomers, thinned by crowding to ``size``."""
    AX, AF = np.vstack([AX, X]), np.vstack([AF, F])
    AF, first = np.unique(AF, axis=0, return_index=True)  # exact duplicates once
    AX = AX[first]
    keep = nondominated(AF)
    AX, AF = AX[keep], AF[keep]
    if len(AF) > size:  # keep the least crowded (NSGA-II's truncation, in one pass)
        keep = np.sort(np.argsort(-crowding(AF), kind="stable")[:size])
        AX, AF = AX[keep], AF[keep]
    return AX, AF


def optimize(fun, lower, upper, *, pop_size, iterations, rng, sigma=0.2, sigma_decay=0.05,
             archive_size=100):
    """Minimise ``fun`` in the box [lower, upper] with N T evaluations; see the module."""
    width = upper - lower
    X = lower + rng.random((pop_size, len(lower))) * width
    F = fun(X)
    AX, AF = update_archive(X[:0], F[:0], X, F, archive_size)
    for t in range(1, iterations):
        step = sigma * sigma_decay ** (t / max(iterations - 1, 1))
        parents = rng.integers(0, pop_size, pop_size)
        C = np.clip(X[parents] + step * width * rng.standard_normal(X.shape), lower, upper)
        FC = fun(C)
        AX, AF = update_archive(AX, AF, C, FC, archive_size)
        pool_X, pool_F = np.vstack([X, C]), np.vstack([F, FC])
        survivors = best(pool_F, pop_size)
        X, F = pool_X[survivors], pool_F[survivors]
    return SimpleNamespace(X=AX, F=AF, n_evals=pop_size * iterations)
