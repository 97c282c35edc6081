"""MOGWO: the multi-objective grey wolf optimizer (specs/optimizers.md section 5).

Every wolf draws its own three leaders from the archive by hypercube-grid roulette (2.3, MOGWO
column: ``n^(-beta)`` per occupied cell, then a uniform member): the delta wolf from the whole
archive, the beta wolf from the archive without the delta wolf's position (``rep2``), the alpha
wolf from ``rep2`` without the beta wolf's position (``rep3``).  The wolf then moves to the
mean of ``L - A * |C * L - X|`` over the three leaders, is clamped and evaluated.  After the
sweep the archive takes the non-dominated wolves; on overflow it deletes members by grid
roulette (``n^gamma`` per cell, occupancy recomputed after each removal) and rebuilds the grid.

The grid has ``nGrid - 1 = 9`` inner edges per objective over the inflated archive range, so
``nGrid = 10`` cells per objective including the two open ones (2.3).  Both roulettes are
``RouletteWheelSelection`` of the MOGWO code: normalise, then the first cell with
``U(0,1) <= cumsum`` - the Yarpiz form of 2.4 (the weights are always positive and finite, so
its fallback, the first occupied cell, only catches rounding).

Variants:

* ``"reference"`` - MOGWO v1.0 with its [quirk]s: the archive keeps identical objective vectors
  (``DetermineDomination`` lets copies stand, 2.1), the beta and alpha wolves use one scalar
  ``A`` (10.10), the grid is rebuilt only after an overflow deletion and the archive is
  re-indexed only at the next iteration's end, so leader selection lags (10.9).  N + N T
  evaluations: 5050 for 50 x 100 (cap 6000, section 8).
* ``"clean"`` - the archive de-duplicates objective vectors within ``dedupe_tol`` = 1e-12 (2.1;
  after the non-dominated filter, keeping the earliest copy, archive members before new wolves),
  ``A`` is a vector for all three leaders, the grid is rebuilt from the merged archive before an
  overflow deletion and again from the survivors, which are re-indexed, so selection always
  sees a current grid; and T - 1 update iterations with ``a(t) = 2 - 2t/(T-1)``, so that
  exactly ``pop_size * iterations`` evaluations are spent (5000, section 8).

Both variants fix the [bug] of an empty ``rep2`` or ``rep3`` (an archive of positional
duplicates): the draw falls back to the full archive.  Both trim the initial archive when
``pop_size`` exceeds the capacity (the reference code never overflows there with N <= 100).

Leaders, moves and the archive update run in numba kernels with the random numbers drawn in
numpy from the caller's ``rng``, one batch per iteration (sections 12.1 and 13).  Wolves are
evaluated together after the sweep: the archive does not change during a sweep, so this is the
reference's one-by-one evaluation reordered.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from planner.optimizers.archive import grid, wheels
from planner.optimizers.archive.dominance import KEEP_EVERY_COPY
from planner.optimizers.base import (
    Evaluator,
    OptimizeResult,
    budget_cap,
    check_params,
    initial_population,
)

DEFAULTS = {
    "alpha": 0.1,  # grid inflation, Table 2
    "n_grid": 10,  # grids per dimension, Table 2: nGrid - 1 edges, nGrid cells incl. 2 open
    "beta": 4.0,  # leader selection pressure, Table 2
    "gamma": 2.0,  # repository member (deletion) selection pressure, Table 2
    "archive_size": 100,  # code default (section 9)
    "dedupe_tol": 1e-12,  # clean mode only (2.1)
}

N_SPINS = 6  # per wolf: cell and member spins for the delta, beta and alpha wolves


def a_schedule(t: int, T: int) -> float:
    """``a = 2 - t (2 / T)``, from 2 - 2/T at t = 1 down to 0 at t = T (section 5)."""
    return 2.0 - t * (2.0 / T)


def update_iterations(iterations: int, variant: str) -> int:
    """Grid update iterations T after the initial evaluation: ``iterations`` in reference,
    ``iterations - 1`` in clean, so that N + N T = N * iterations (section 8)."""
    return iterations - 1 if variant == "clean" else iterations


# ------------------------------------------------------------------------------------------
# leaders


@njit(cache=True)
def _position_groups(XA):
    """Group id per member: members at identical positions share one (rows sorted
    lexicographically), plus the members of each group (``members[gstart[g]:gstart[g+1]]``)."""
    n, D = XA.shape
    order = np.arange(n)
    for j in range(D - 1, -1, -1):
        order = order[np.argsort(XA[order, j], kind="mergesort")]
    group = np.empty(n, dtype=np.int64)
    gstart = np.zeros(n + 1, dtype=np.int64)
    g = -1
    for q in range(n):
        i = order[q]
        new = q == 0
        if not new:
            p = order[q - 1]
            for j in range(D):
                if XA[i, j] != XA[p, j]:
                    new = True
                    break
        if new:
            g += 1
            gstart[g] = q
        group[i] = g
    gstart[g + 1] = n
    return group, gstart[:g + 2], order


@njit(cache=True)
def select_leaders(XA, cells, u, beta):
    """Delta, beta and alpha wolf (archive rows) for each row of spins ``u`` (n_wolves, 6).

    Delta from the full archive; beta from rep2 (without delta's position) when the archive
    has more than one member; alpha from rep3 (rep2 without beta's position) when it has more
    than two.  Otherwise the draw is an independent one from the full archive (section 5).
    A cell is chosen by ``occupancy^(-beta)`` over the cells occupied by the candidates, then a
    candidate of it uniformly.  An empty rep2 or rep3 (only positional duplicates left) falls
    back to the full archive: the reference indexes an empty ``rep`` there [bug].
    """
    n = XA.shape[0]
    slot, counts, start, by_slot = grid.slots(cells)
    K = counts.shape[0]
    table = grid.weights(int(counts.max()), grid.POWER, -beta)
    w_all = grid.cell_weights(counts, table, np.empty(K))
    group, gstart, members = _position_groups(XA)
    # out[i] == stamp: member i is not a candidate for the current draw.  Stamps are fresh per
    # wolf and per draw (2v for rep2, 2v + 1 for rep3), so nothing needs resetting; NONE is
    # never written and stands for the full archive.
    NONE = -2
    out = np.full(n, -1, dtype=np.int64)
    cnt = np.empty(K)
    w = np.empty(K)
    picks = np.empty((u.shape[0], 3), dtype=np.int64)
    for v in range(u.shape[0]):
        c = wheels.yarpiz(w_all, u[v, 0])
        delta = grid.member(start, by_slot, out, NONE, c, counts[c], u[v, 1])
        if n > 1:  # beta from rep2: without delta's position
            stamp2 = 2 * v
            cnt[:] = counts
            g = group[delta]
            for q in range(gstart[g], gstart[g + 1]):
                out[members[q]] = stamp2
                cnt[slot[members[q]]] -= 1.0
            left = n - (gstart[g + 1] - gstart[g])
            if left == 0:  # rep2 empty: the full archive
                stamp2 = NONE
                cnt[:] = counts
                left = n
            c = wheels.yarpiz(grid.cell_weights(cnt, table, w), u[v, 2])
            beta_w = grid.member(start, by_slot, out, stamp2, c, cnt[c], u[v, 3])
        else:
            stamp2 = NONE
            left = n
            c = wheels.yarpiz(w_all, u[v, 2])
            beta_w = grid.member(start, by_slot, out, NONE, c, counts[c], u[v, 3])
        if n > 2:  # alpha from rep3: rep2 without beta's position
            stamp3 = 2 * v + 1
            if stamp2 != NONE:
                g = group[delta]
                for q in range(gstart[g], gstart[g + 1]):
                    out[members[q]] = stamp3
            g = group[beta_w]
            for q in range(gstart[g], gstart[g + 1]):
                if out[members[q]] != stamp3:
                    out[members[q]] = stamp3
                    cnt[slot[members[q]]] -= 1.0
                    left -= 1
            if left == 0:  # rep3 empty: the full archive
                stamp3 = NONE
                cnt[:] = counts
            c = wheels.yarpiz(grid.cell_weights(cnt, table, w), u[v, 4])
            alpha_w = grid.member(start, by_slot, out, stamp3, c, cnt[c], u[v, 5])
        else:
            c = wheels.yarpiz(w_all, u[v, 4])
            alpha_w = grid.member(start, by_slot, out, NONE, c, counts[c], u[v, 5])
        picks[v, 0] = delta
        picks[v, 1] = beta_w
        picks[v, 2] = alpha_w
    return picks


@njit(cache=True)
def move_wolves(X, XA, leaders, uC, uA, a, lower, upper, scalar_A):
    """``X_i := mean over L in (delta, beta, alpha) of L - A (.) |C (.) L - X_i|``, clamped.

    ``C = 2 r``, ``A = 2 a r' - a``; with ``scalar_A`` the beta and alpha wolves share one
    ``A`` over all dimensions (the first component of their ``r'``) [quirk].
    """
    N, D = X.shape
    Xn = np.empty((N, D))
    for w in range(N):
        for j in range(D):
            acc = 0.0
            for q in range(3):
                L = XA[leaders[w, q], j]
                dist = abs(2.0 * uC[w, q, j] * L - X[w, j])
                r = uA[w, q, 0] if (scalar_A and q > 0) else uA[w, q, j]
                acc += L - (2.0 * a * r - a) * dist
            Xn[w, j] = min(max(acc / 3.0, lower[j]), upper[j])
    return Xn


@njit(cache=True)
def update_archive(XA, FA, edges, X, F, u, capacity, alpha, gamma, tol, current):
    """Archive step after a sweep (section 5): merge, index, delete on overflow, rebuild.

    Non-dominated merge of archive and wolves, archive rows first (``DetermineDomination``:
    copies do not dominate each other); with ``tol >= 0`` copies within ``tol`` go (clean).
    With ``current`` (clean, and the initial archive) the grid is rebuilt from the merged
    archive before indexing; otherwise the current grid indexes it [quirk].  On overflow,
    ``DeleteFromRep`` and a rebuilt grid; with ``current`` the survivors are re-indexed on it,
    otherwise they keep their old indices until the next iteration's end, so leader selection
    lags [quirk].
    """
    XA, FA, cells, edges = grid.merge(XA, FA, edges, X, F, tol, alpha, current)
    n = FA.shape[0]
    if n > capacity:
        XA, FA, cells, edges = grid.shrink(XA, FA, cells, edges, n - capacity, grid.POWER,
                                           gamma, u, alpha, current)
    return XA, FA, cells, edges


# ------------------------------------------------------------------------------------------


def run(fun, lower: np.ndarray, upper: np.ndarray, *, pop_size: int, iterations: int,
        rng: np.random.Generator, variant: str = "reference", x0=None,
        **params) -> OptimizeResult:
    """One MOGWO run (section 5); the output is the archive.

    Reference: N + N * iterations evaluations; clean: exactly N * iterations (section 8).
    """
    prm = check_params("mogwo", params, DEFAULTS)
    n_grid = int(prm["n_grid"])
    if n_grid < 2:
        raise ValueError("mogwo: n_grid must be >= 2 (nGrid - 1 edges per objective)")
    capacity = int(prm["archive_size"])
    if capacity < 1:
        raise ValueError("mogwo: archive_size must be >= 1")
    clean = variant == "clean"
    N, D = pop_size, len(lower)
    T = update_iterations(iterations, variant)
    lower = np.ascontiguousarray(lower, dtype=np.float64)
    upper = np.ascontiguousarray(upper, dtype=np.float64)
    evaluate = Evaluator(fun, budget_cap(variant, N, iterations, N * (iterations + 1)))
    X = np.ascontiguousarray(initial_population(rng, lower, upper, N, x0))
    F = np.ascontiguousarray(evaluate(X))
    n_edges = n_grid - 1
    tol = float(prm["dedupe_tol"]) if clean else KEEP_EVERY_COPY
    settings = (capacity, float(prm["alpha"]), float(prm["gamma"]), tol)
    XA, FA, cells, edges = update_archive(np.empty((0, D)), np.empty((0, F.shape[1])),
                                          np.empty((F.shape[1], n_edges)), X, F,
                                          rng.random(2 * N), *settings, True)
    beta = float(prm["beta"])
    n_sel, n_move = N_SPINS * N, 3 * N * D
    for t in range(1, T + 1):
        a = a_schedule(t, T)
        # spins for this iteration: leaders, C, A, then at most N deletions (two spins each;
        # the archive holds <= capacity before the merge, so at most N can overflow)
        u = rng.random(n_sel + 2 * n_move + 2 * N)
        leaders = select_leaders(XA, cells, u[:n_sel].reshape((N, N_SPINS)), beta)
        uC = u[n_sel:n_sel + n_move].reshape((N, 3, D))
        uA = u[n_sel + n_move:n_sel + 2 * n_move].reshape((N, 3, D))
        X = move_wolves(X, XA, leaders, uC, uA, a, lower, upper, not clean)
        F = np.ascontiguousarray(evaluate(X))
        XA, FA, cells, edges = update_archive(XA, FA, edges, X, F, u[n_sel + 2 * n_move:],
                                              *settings, clean)
    if clean and evaluate.n_evals != N * iterations:
        raise AssertionError(f"mogwo clean spent {evaluate.n_evals} evaluations, "
                             f"not {N * iterations}")
    return OptimizeResult(XA, FA, evaluate.n_evals, "mogwo", variant, prm)
