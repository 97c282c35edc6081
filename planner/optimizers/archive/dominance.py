"""Pareto dominance and who may join an archive (docs/optimizers.md section 2.1).

An archive is the non-dominated set of itself and the new points, archive rows first.  What
happens to identical objective vectors is the one thing the reference codes disagree on:

* ``"keep"``: every copy stays (Yarpiz ``DetermineDomination``: copies do not dominate each
  other) [quirk];
* ``"first"``: the first copy stays (the fix of Mirjalili's ``UpdateArchive`` [bug]);
* ``"drop"``: every copy goes (the bug itself, for bug-compatibility only);

and on top of ``"keep"`` the clean variants of the Yarpiz family drop a row that lies within a
tolerance of an earlier kept row in every objective (:func:`dedupe`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

DUPLICATES = ("keep", "first", "drop")  # a rule's position is its code in the kernels
KEEP_EVERY_COPY = -1.0  # the tolerance that means "no tolerance rule" in the kernels


@njit(cache=True, inline="always")
def dominates(a, b):
    """``a`` dominates ``b``: no worse in every objective, better in one (minimisation)."""
    le = True
    lt = False
    for k in range(len(a)):
        if a[k] > b[k]:
            le = False
            break
        if a[k] < b[k]:
            lt = True
    return le and lt


@njit(cache=True)
def nondominated(F, mode):
    """Mask of the non-dominated rows of F (float64, (n, m)), in F's order.

    ``mode`` is the position of the duplicate rule in :data:`DUPLICATES`.  Two objectives use
    a lexicographic sweep, O(n log n) (two stable argsorts stand in for ``lexsort``); any other
    m the O(n^2) pairwise test.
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


def nondominated_mask(F: np.ndarray, duplicates: str = "keep") -> np.ndarray:
    """:func:`nondominated` for any array-like, with the duplicate rule by name."""
    F = np.ascontiguousarray(np.atleast_2d(F), dtype=np.float64)
    return nondominated(F, DUPLICATES.index(duplicates))


@njit(cache=True)
def dedupe(F, tol):
    """Mask keeping the first of rows that agree within ``tol`` in every objective: a row goes
    iff an earlier *kept* row is that close.  Candidates come from a window of the f1-sorted
    order, so this is about O(n log n) instead of O(n^2)."""
    n, m = F.shape
    keep = np.ones(n, dtype=np.bool_)
    if n < 2:
        return keep
    o = np.argsort(F[:, 0], kind="mergesort")
    where = np.empty(n, dtype=np.int64)
    for p in range(n):
        where[o[p]] = p
    for j in range(n):
        p = where[j]
        for step in (-1, 1):
            q = p + step
            while 0 <= q < n and abs(F[o[q], 0] - F[j, 0]) <= tol:
                i = o[q]
                if i < j and keep[i]:
                    close = True
                    for k in range(1, m):
                        if abs(F[i, k] - F[j, k]) > tol:
                            close = False
                            break
                    if close:
                        keep[j] = False
                        break
                q += step
            if not keep[j]:
                break
    return keep


@njit(cache=True)
def merge(XA, FA, X, F, mode, tol):
    """The archive after offering it ``(X, F)``: the non-dominated rows of ``[FA; F]`` under
    the duplicate rule ``mode``, then, when ``tol >= 0``, without rows within ``tol`` of an
    earlier kept one.  Rows keep their order, archive rows first, so existing members win.

    An archive is always free of such near copies, so the tolerance rule only ever removes
    new points (the reference codes' order of checks).
    """
    Xc = np.concatenate((XA, X))
    Fc = np.concatenate((FA, F))
    sel = np.flatnonzero(nondominated(Fc, mode))
    if tol >= 0.0:
        sel = sel[dedupe(Fc[sel], tol)]
    return Xc[sel], Fc[sel]
