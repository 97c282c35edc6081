"""The hypercube grid archive of MOPSO and MOGWO (docs/optimizers.md section 2.3).

Per objective, ``n_edges`` edges are spaced equally on the archive's range inflated by
``alpha`` on both sides; with the two open cells below the first and above the last edge that
makes ``n_edges + 1`` cells per objective, numbered in mixed radix (first objective most
significant).  MOPSO's ``nGrid`` means ``nGrid + 1`` edges, MOGWO's ``nGrid - 1``.

Leaders come from sparse cells and deletions from crowded ones: a cell is drawn by Yarpiz's
wheel over the occupied cells with a weight of its occupancy ``n`` (:func:`weights`: MOPSO
``exp(-beta n)`` and ``exp(gamma n)``, MOGWO ``n^-beta`` and ``n^gamma``), then a member of it
uniformly (MATLAB's ``randi``: the ``floor(u n)``-th, in archive order).

When the grid is rebuilt differs between the codes (``regrid`` and ``reindex`` of
:func:`merge` and :func:`shrink`).  Every random number is passed in: spins in [0, 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from configmodel import param
from planner import fpmath
from planner.optimizers.archive import dominance, wheels


@dataclass(frozen=True)
class GridParams(dominance.ConstraintParams):
    """The grid archive's parameters, part of MOPSO's and MOGWO's (``nGrid``, which counts
    edges differently in the two, is each algorithm's own)."""

    alpha: float = param(0.1, range=(0.0, 10.0), doc="grid inflation (Table 2)")
    beta: float = param(2.0, range=(0.0, 20.0),
                        doc="leader selection pressure (Table 2): a cell of n members weighs "
                        "exp(-beta n) in MOPSO, n^-beta in MOGWO")
    gamma: float = param(2.0, range=(0.0, 20.0),
                         doc="deletion selection pressure: a cell of n members weighs "
                         "exp(gamma n) in MOPSO, n^gamma in MOGWO")
    dedupe_tol: float | None = param(None, range=(0.0, 1.0),
                                     doc="objective vectors within this of an earlier member "
                                     "are dropped (section 2.1); none: every copy stays [quirk]")

EXP, POWER = 0, 1  # weight forms: exp(pressure n), n^pressure


@njit(cache=True)
def edges(F, n_edges, alpha):
    """Edges per objective, shape (m, n_edges), as ``numpy.linspace`` spaces them on
    ``[min - alpha range, max + alpha range]``."""
    m = F.shape[1]
    out = np.empty((m, n_edges))
    for k in range(m):
        lo = np.inf
        hi = -np.inf
        for i in range(F.shape[0]):
            lo = min(lo, F[i, k])
            hi = max(hi, F[i, k])
        span = hi - lo
        start = lo - alpha * span
        stop = hi + alpha * span
        if n_edges == 1:
            out[k, 0] = start
            continue
        div = n_edges - 1
        delta = stop - start
        step = delta / div
        for q in range(n_edges):
            # numpy: q * step + start, or (q / div) * delta + start when the step is zero
            out[k, q] = (q * step if step != 0 else (q / div) * delta) + start
        out[k, n_edges - 1] = stop
    return out


@njit(cache=True)
def index(F, grid):
    """Cell id per row: per objective the number of edges <= value (``searchsorted`` right;
    NaN after everything, as numpy sorts it), mixed radix with ``n_edges + 1`` cells each."""
    n, m = F.shape
    n_edges = grid.shape[1]
    cells = np.zeros(n, dtype=np.int64)
    for k in range(m):
        for i in range(n):
            v = F[i, k]
            if np.isnan(v):
                sub = n_edges
            else:
                lo, hi = 0, n_edges
                while lo < hi:
                    mid = (lo + hi) // 2
                    if grid[k, mid] <= v:
                        lo = mid + 1
                    else:
                        hi = mid
                sub = lo
            cells[i] = cells[i] * (n_edges + 1) + sub
    return cells


@njit(cache=True)
def slots(cells):
    """Occupied cells as slots 0..K-1 in ascending cell id (MATLAB ``unique``): each member's
    slot, the occupancy per slot, and the members grouped by slot in archive order (MATLAB
    ``find``), ``by_slot[start[k]:start[k + 1]]``.

    A counting sort over the cell ids when that table is small (it is 81 or 100 cells here),
    several times faster than ``np.unique``.
    """
    n = cells.shape[0]
    top = 0
    for i in range(n):
        top = max(top, cells[i] + 1)
    if top > 1 << 16:  # a fine grid in many objectives: sort instead of a table
        occupied = np.unique(cells)
        slot = np.searchsorted(occupied, cells)
        K = occupied.shape[0]
    else:
        slot_of_cell = np.full(top, -1, dtype=np.int64)
        for i in range(n):
            slot_of_cell[cells[i]] = 0
        K = 0
        for c in range(top):
            if slot_of_cell[c] == 0:
                slot_of_cell[c] = K
                K += 1
        slot = np.empty(n, dtype=np.int64)
        for i in range(n):
            slot[i] = slot_of_cell[cells[i]]
    counts = np.zeros(K)
    for i in range(n):
        counts[slot[i]] += 1.0
    start = np.zeros(K + 1, dtype=np.int64)
    for k in range(K):
        start[k + 1] = start[k] + int(counts[k])
    by_slot = np.empty(n, dtype=np.int64)
    fill = start[:K].copy()
    for i in range(n):  # stable: archive order within each slot
        by_slot[fill[slot[i]]] = i
        fill[slot[i]] += 1
    return slot, counts, start, by_slot


@njit(cache=True)
def weights(n_max, form, pressure):
    """The weight of a cell of occupancy n = 0..n_max: 0 for an empty cell, else
    ``exp(pressure n)`` (``form == EXP``) or ``n ** pressure`` (``form == POWER``)."""
    table = np.zeros(n_max + 1)
    for n in range(1, n_max + 1):
        # libm's exp and pow are per CPU
        table[n] = fpmath.exp(pressure * n) if form == EXP else fpmath.pow(float(n), pressure)
    return table


@njit(cache=True)
def cell_weights(counts, table, out):
    """``out[k] = table[counts[k]]``: the wheel's weights for the current occupancy."""
    for k in range(counts.shape[0]):
        out[k] = table[int(counts[k])]
    return out


@njit(cache=True)
def member(start, by_slot, out, stamp, chosen, n_in_cell, u):
    """The ``floor(u n)``-th member of slot ``chosen`` not marked ``out[i] == stamp``."""
    j = min(int(u * n_in_cell), int(n_in_cell) - 1)
    seen = 0
    for q in range(start[chosen], start[chosen + 1]):
        i = by_slot[q]
        if out[i] != stamp:
            if seen == j:
                return i
            seen += 1
    return -1


@njit(cache=True)
def leaders(cells, form, pressure, u):
    """One leader per pair of spins ``(u[2p], u[2p + 1])``: a cell by the wheel over the
    occupied cells, then a member of it."""
    _, counts, start, by_slot = slots(cells)
    w = cell_weights(counts, weights(int(counts.max()), form, pressure),
                     np.empty(counts.shape[0]))
    none = np.zeros(cells.shape[0], dtype=np.int64)  # nobody is excluded
    out = np.empty(u.shape[0] // 2, dtype=np.int64)
    for p in range(out.shape[0]):
        c = wheels.yarpiz(w, u[2 * p])
        out[p] = member(start, by_slot, none, 1, c, counts[c], u[2 * p + 1])
    return out


@njit(cache=True)
def delete(cells, n_remove, form, pressure, u):
    """Survivor mask after ``n_remove`` removals, one at a time with spins ``u[2s]`` (the cell,
    by the wheel over the occupancy as it is now) and ``u[2s + 1]`` (a member of it).  Cells
    are not recomputed between removals (both codes grid before they delete)."""
    n = cells.shape[0]
    _, counts, start, by_slot = slots(cells)
    table = weights(int(counts.max()), form, pressure)
    w = cell_weights(counts, table, np.empty(counts.shape[0]))
    dead = np.zeros(n, dtype=np.int64)  # 1: removed (the stamp member() skips)
    alive = np.ones(n, dtype=np.bool_)
    for s in range(n_remove):
        c = wheels.yarpiz(w, u[2 * s])
        victim = member(start, by_slot, dead, 1, c, counts[c], u[2 * s + 1])
        dead[victim] = 1
        alive[victim] = False
        counts[c] -= 1.0
        w[c] = table[int(counts[c])]
    return alive


@njit(cache=True)
def merge(A, grid, X, F, C, tol, alpha, regrid):
    """The archive ``A`` (:class:`~.dominance.Archive`) and new points (violations ``C``)
    merged (copies kept, or dropped within ``tol >= 0``; :func:`dominance.merge`) and indexed:
    on a grid rebuilt from the merged archive when ``regrid``, else on ``grid`` as it is.
    Returns the archive, its cells and the grid."""
    A = dominance.merge(A, X, F, C, 0, tol)
    if regrid:
        grid = edges(A.F, grid.shape[1], alpha)
    return A, index(A.F, grid), grid


@njit(cache=True)
def shrink(A, cells, grid, n_remove, form, pressure, u, alpha, reindex):
    """The archive after ``n_remove`` grid deletions (:func:`delete`, two spins each), with a
    grid rebuilt from the survivors; with ``reindex`` their cells are recomputed on it,
    otherwise they keep the old ones.  Returns the archive, its cells and the grid."""
    alive = delete(cells, n_remove, form, pressure, u)
    A = dominance.select(A, alive)
    cells = cells[alive]
    grid = edges(A.F, grid.shape[1], alpha)
    if reindex:
        cells = index(A.F, grid)
    return A, cells, grid
