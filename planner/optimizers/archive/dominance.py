"""Pareto dominance and who may join an archive (docs/optimizers.md section 2.1).

An archive is the non-dominated set of itself and the new points, archive rows first.  What
happens to identical objective vectors is the one thing the reference codes disagree on:

* ``"keep"``: every copy stays (Yarpiz ``DetermineDomination``: copies do not dominate each
  other) [quirk];
* ``"first"``: the first copy stays (the fix of Mirjalili's ``UpdateArchive`` [bug]);
* ``"drop"``: every copy goes (the bug itself, for bug-compatibility only);

and on top of ``"keep"`` the clean variants of the Yarpiz family drop a row that lies within a
tolerance of an earlier kept row in every objective (:func:`dedupe`).

Every row also carries its total constraint violation ``cv >= 0`` (0: feasible).  Under
constraint domination (Deb 2000, section 2.5; the clean variants) less violation wins and equal
violation falls back to Pareto dominance, so an archive is feasible as soon as any feasible
point was offered to it.  Without it the optimizer passes ``cv = 0`` for every row, and every
function here reduces to plain Pareto dominance, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from configmodel import Validated, param


@dataclass(frozen=True)
class ConstraintParams(Validated):
    """The dominance rule, part of every optimizer's parameters."""

    constraint_domination: bool = param(
        False, doc="Deb's constraint domination in every archive and selection (section 2.5): "
        "less total violation wins, equal violation falls back to Pareto dominance; off, the "
        "optimizer sees the penalised objectives only, as the paper's codes do")


class Archive(NamedTuple):
    """An archive's parallel arrays, one row a member, as every kernel takes and gives them."""

    X: np.ndarray  # (n, d) positions
    F: np.ndarray  # (n, m) objectives
    C: np.ndarray  # (n,) total violations (0 without constraint domination)
    order: np.ndarray  # the members in f1 order (:func:`merge`); any other length: unknown


def empty(d: int) -> Archive:
    """The archive before the first merge: no member, and no objective column yet (the first
    :func:`merge` takes the number of objectives from the points it is offered)."""
    return Archive(np.empty((0, d)), np.empty((0, 0)), np.empty(0), np.empty(0, dtype=np.int64))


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


@njit(cache=True, inline="always")
def constrained_dominates(a, ca, b, cb):
    """``a`` (violation ``ca``) constraint-dominates ``b`` (``cb``): a feasible point beats an
    infeasible one and of two infeasible ones the less violating wins (Deb 2000); equal
    violation, both feasible in particular, is decided by Pareto dominance."""
    if ca != cb:
        return ca < cb
    return dominates(a, b)


@njit(cache=True)
def lex_order(F):
    """Row order by (f1, f2), ties by index: a stable sort by f1, then each run of equal f1
    (short: copies, mostly) re-sorted stably by f2.  (A NaN f1 equals nothing, so NaN
    rows stay in index order at the end instead of in f2 order.)"""
    n = F.shape[0]
    o = np.argsort(F[:, 0], kind="mergesort")
    p = 0
    while p < n:
        q = p + 1
        while q < n and F[o[q], 0] == F[o[p], 0]:
            q += 1
        for r in range(p + 1, q):  # a stable insertion sort by f2 (NaN last), in place
            v = o[r]
            f2 = F[v, 1]
            k = r
            while k > p and (f2 < F[o[k - 1], 1] or (np.isnan(F[o[k - 1], 1])
                                                     and not np.isnan(f2))):
                o[k] = o[k - 1]
                k -= 1
            o[k] = v
        p = q
    return o


@njit(cache=True)
def one_violation(C):
    """Every row has the same violation (all feasible, in particular): constraint domination
    is then Pareto dominance."""
    for i in range(1, C.shape[0]):
        if C[i] != C[0]:
            return False
    return True


@njit(cache=True)
def suborder(order, keep):
    """``order`` (a permutation of a table's rows) restricted to the rows ``keep`` marks and
    renumbered as rows of the kept table ``T[keep]``: the kept rows, in the same order."""
    row = np.cumsum(keep) - 1  # each kept row's place in the kept table
    out = np.empty(order.shape[0], dtype=np.int64)
    k = 0
    for p in range(order.shape[0]):
        if keep[order[p]]:
            out[k] = row[order[p]]
            k += 1
    return out[:k]


@njit(cache=True)
def select(A, keep):
    """The members ``keep`` marks, their f1 order carried along (:func:`suborder`)."""
    return Archive(A.X[keep], A.F[keep], A.C[keep], suborder(A.order, keep))


@njit(cache=True)
def nondominated(F, mode):
    """Mask of the non-dominated rows of F (float64, (n, m)), in F's order.

    ``mode`` is the position of the duplicate rule in :data:`DUPLICATES`.  Two objectives use
    a lexicographic sweep, O(n log n) (:func:`lex_order` stands in for ``lexsort``); any other
    m the O(n^2) pairwise test.
    """
    n, m = F.shape
    if n == 0:
        return np.zeros(0, dtype=np.bool_)
    if m == 2:
        return _sweep(F, _sweep_order(F), mode)
    return _pairwise(F, mode)


@njit(cache=True)
def _sweep_order(F):
    """Two objectives: the rows by (f1, f2), ties by index (numpy's lexsort order)."""
    if np.isnan(F[:, 0]).any():  # NaN f1 last, by f2
        o = np.argsort(F[:, 1], kind="mergesort")
        return o[np.argsort(F[o, 0], kind="mergesort")]
    return lex_order(F)  # the same order for one sort instead of two


@njit(cache=True)
def _sweep(F, order, mode):
    """:func:`nondominated` of two objectives, along their lexicographic ``order``: a row is
    kept when its f2 is below every f2 of the earlier distinct (f1, f2) groups."""
    n = F.shape[0]
    mask = np.zeros(n, dtype=np.bool_)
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


@njit(cache=True)
def _pairwise(F, mode):
    """:func:`nondominated` for any number of objectives: the O(n^2) pairwise test."""
    n, m = F.shape
    mask = np.zeros(n, dtype=np.bool_)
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


@njit(cache=True)
def constrained_nondominated(F, cv, mode):
    """Mask of the rows no other row constraint-dominates: the non-dominated rows (duplicate
    rule ``mode``) among those of the least violation, which are the feasible rows whenever
    there is one.  When every row has the same violation (all feasible) this is
    :func:`nondominated` of F itself."""
    n = F.shape[0]
    least = np.inf
    for i in range(n):
        least = min(least, cv[i])
    sel = np.flatnonzero(cv == least)
    if sel.shape[0] == n:
        return nondominated(F, mode)
    mask = np.zeros(n, dtype=np.bool_)
    mask[sel[nondominated(F[sel], mode)]] = True
    return mask


def nondominated_mask(F: np.ndarray, duplicates: str = "keep",
                      cv: np.ndarray | None = None) -> np.ndarray:
    """:func:`nondominated` for any array-like, with the duplicate rule by name; with ``cv``,
    under constraint domination (:func:`constrained_nondominated`)."""
    F = np.ascontiguousarray(np.atleast_2d(F), dtype=np.float64)
    if cv is None:
        return nondominated(F, DUPLICATES.index(duplicates))
    cv = np.ascontiguousarray(cv, dtype=np.float64)
    return constrained_nondominated(F, cv, DUPLICATES.index(duplicates))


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
def merge(A, X, F, C, mode, tol):
    """The archive ``A`` after offering it ``(X, F)`` of violations ``C``: the rows of
    ``[A.F; F]`` no other row constraint-dominates, under the duplicate rule ``mode``, then,
    when ``tol >= 0``, without rows within ``tol`` of an earlier kept one.  Rows keep their
    order, archive rows first, so existing members win; each keeps its violation for the next
    merge.

    The merged archive's ``order`` lists its rows in f1 order (for two objectives
    :func:`lex_order`'s order: by f1, f2, then row), which the niche counts use and the next
    merge takes back: what this function returned, carried past deletions by :func:`select`.
    With it only the new rows are sorted and the two orders merged, in O(n); an ``order`` of
    another length than the archive (unknown) is sorted here.  Either way the result is the
    same.  (Rows of different violations, or NaN objectives, take the general path, which
    sorts the merged archive instead.)

    An archive is always free of near copies, so the tolerance rule only ever removes new
    points (the reference codes' order of checks).
    """
    FA = A.F if A.F.shape[1] == F.shape[1] else np.empty((0, F.shape[1]))  # (dominance.empty)
    Xc = np.concatenate((A.X, X))
    Fc = np.concatenate((FA, F))
    Cc = np.concatenate((A.C, C))
    if Fc.shape[1] == 2 and one_violation(Cc) and not _any_nan(Fc):  # the sweep, in O(n)
        nA = FA.shape[0]
        order = A.order if A.order.shape[0] == nA else lex_order(FA)
        lex = _merged_order(Fc, order, lex_order(F) + nA)
        mask = _sweep(Fc, lex, mode)
        if tol >= 0.0:
            sel = np.flatnonzero(mask)
            mask[sel[~dedupe(Fc[sel], tol)]] = False
        sel = np.flatnonzero(mask)
        return Archive(Xc[sel], Fc[sel], Cc[sel], suborder(lex, mask))
    sel = np.flatnonzero(constrained_nondominated(Fc, Cc, mode))
    if tol >= 0.0:
        sel = sel[dedupe(Fc[sel], tol)]
    Fs = Fc[sel]
    by_f1 = lex_order(Fs) if Fs.shape[1] == 2 else np.argsort(Fs[:, 0], kind="mergesort")
    return Archive(Xc[sel], Fs, Cc[sel], by_f1)


@njit(cache=True)
def _any_nan(F):
    for i in range(F.shape[0]):
        for k in range(F.shape[1]):
            if np.isnan(F[i, k]):
                return True
    return False


@njit(cache=True)
def _merged_order(F, first, second):
    """:func:`lex_order` of F (no NaN) from that of its rows ``first`` (the rows before
    ``second``'s) and of ``second``, both already in that order: one pass of a merge, a row of
    ``first`` going first when (f1, f2) ties, as its index is smaller."""
    a, b = first.shape[0], second.shape[0]
    out = np.empty(a + b, dtype=np.int64)
    i = j = 0
    for k in range(a + b):
        if j == b:
            out[k] = first[i]
            i += 1
        elif i == a:
            out[k] = second[j]
            j += 1
        else:
            p, q = first[i], second[j]
            if F[q, 0] < F[p, 0] or (F[q, 0] == F[p, 0] and F[q, 1] < F[p, 1]):
                out[k] = q
                j += 1
            else:
                out[k] = p
                i += 1
    return out
