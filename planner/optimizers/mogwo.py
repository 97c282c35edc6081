"""MOGWO: the multi-objective grey wolf optimizer (docs/optimizers.md section 5).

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

Variants (:data:`PRESETS`):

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
  exactly ``pop_size * iterations`` evaluations are spent (5000, section 8).  The archive
  compares by constraint domination (2.5).

Both variants fix the [bug] of an empty ``rep2`` or ``rep3`` (an archive of positional
duplicates): the draw falls back to the full archive.  Both trim the initial archive when
``pop_size`` exceeds the capacity (the reference code never overflows there with N <= 100).

Leaders, moves and the archive update run in numba kernels, with the random numbers drawn from
the caller's ``rng``, one batch per iteration (sections 12.1 and 13): in numpy by the driver's
Python loop, in numba by the compiled one, the same stream.  Wolves are evaluated together
after the sweep: the archive does not change during a sweep, so this is the reference's
one-by-one evaluation reordered.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from configmodel import like, param
from planner.optimizers import compiled
from planner.optimizers.archive import dominance, grid, wheels
from planner.optimizers.archive.dominance import KEEP_EVERY_COPY, Archive
from planner.optimizers.archive.grid import GridParams
from planner.optimizers.driver import Algorithm, Budget, Run, schedule


@dataclass(frozen=True)
class MogwoParams(GridParams):
    n_grid: int = param(10, range=(2, 100),
                        doc="grids per dimension (Table 2): nGrid - 1 edges, nGrid cells per "
                        "objective including the two open ones")
    beta: float = like(GridParams, "beta", 4.0)  # Table 2
    archive_size: int = param(100, range=(1, 100_000), doc="archive capacity (code default)")
    # variant behaviours, set by the presets only
    initial_iteration: bool = False  # the initial evaluation is iteration 1: T - 1 updates
    scalar_A: bool = True  # the beta and alpha wolves share one scalar A (10.10) [quirk]
    current_grid: bool = False  # rebuild and re-index on every update (no lag, 10.9)


PRESETS = {
    "reference": MogwoParams(),
    "clean": MogwoParams(dedupe_tol=1e-12, initial_iteration=True, scalar_A=False,
                         current_grid=True, constraint_domination=True),
}

N_SPINS = 6  # per wolf: cell and member spins for the delta, beta and alpha wolves


def a_schedule(t: int, T: int) -> float:
    """``a = 2 - t (2 / T)``, from 2 - 2/T at t = 1 down to 0 at t = T (section 5)."""
    return 2.0 - t * (2.0 / T)


def steps(p: MogwoParams, pop_size: int, iterations: int) -> int:
    """Grid update iterations after the initial evaluation: ``iterations``, or one fewer when
    the initial evaluation counts as the first, so that N + N T = N * iterations (section 8)."""
    return iterations - 1 if p.initial_iteration else iterations


def budget(p: MogwoParams, pop_size: int, iterations: int) -> Budget:
    """The initial wolves, then one sweep per update: 5050 (reference) or 5000 at 50 x 100."""
    return Budget(pop_size * (1 + steps(p, pop_size, iterations)))


# ------------------------------------------------------------------------------------------
# leaders


@njit(cache=True)
def _position_groups(XA, FA, order):
    """Group id per member: members at identical positions share one, plus the members of
    each group (``members[gstart[g]:gstart[g+1]]``).  Members at one position have the same
    objectives ``FA``, so each group lies in a run of equal f1 (NaN counting as equal) of the
    archive's f1 ``order`` (dominance.merge), and only runs of two or more (copies, rare) are
    split by position: no sort of the positions."""
    n, D = XA.shape
    group = np.full(n, -1, dtype=np.int64)
    gstart = np.zeros(n + 1, dtype=np.int64)
    members = np.empty(n, dtype=np.int64)
    g = 0
    filled = 0
    s = 0
    while s < n:
        f = FA[order[s], 0]
        e = s + 1
        while e < n and (FA[order[e], 0] == f or (np.isnan(f) and np.isnan(FA[order[e], 0]))):
            e += 1
        for p in range(s, e):  # each member not yet placed opens a group of its copies
            i = order[p]
            if group[i] >= 0:
                continue
            gstart[g] = filled
            for q in range(p, e):
                j = order[q]
                if group[j] < 0:
                    same = True
                    for k in range(D):
                        if XA[j, k] != XA[i, k]:
                            same = False
                            break
                    if same:
                        group[j] = g
                        members[filled] = j
                        filled += 1
            g += 1
        s = e
    gstart[g] = n
    return group, gstart[:g + 1], members


@njit(cache=True)
def select_leaders(XA, FA, order, cells, u, beta):
    """Delta, beta and alpha wolf (archive rows) for each row of spins ``u`` (n_wolves, 6).

    Delta from the full archive; beta from rep2 (without delta's position) when the archive
    has more than one member; alpha from rep3 (rep2 without beta's position) when it has more
    than two.  Otherwise the draw is an independent one from the full archive (section 5).
    A cell is chosen by ``occupancy^(-beta)`` over the cells occupied by the candidates, then a
    candidate of it uniformly.  An empty rep2 or rep3 (only positional duplicates left) falls
    back to the full archive: the reference indexes an empty ``rep`` there [bug].  ``FA`` and
    ``order``: the archive's objectives and f1 order, which find its positional copies.
    """
    n = XA.shape[0]
    slot, counts, start, by_slot = grid.slots(cells)
    K = counts.shape[0]
    table = grid.weights(int(counts.max()), grid.POWER, -beta)
    w_all = grid.cell_weights(counts, table, np.empty(K))
    group, gstart, members = _position_groups(XA, FA, order)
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
def _hunt(X, XA, FA, order, cells, u, beta, a, lower, upper, scalar_A):
    """Every wolf's three leaders and its move, from the iteration's batch of uniforms
    ``u``: leader spins (6 per wolf), then C and A (3 D each per wolf)."""
    N, D = X.shape
    n_sel, n_move = N_SPINS * N, 3 * N * D
    leaders = select_leaders(XA, FA, order, cells, u[:n_sel].reshape((N, N_SPINS)), beta)
    uC = u[n_sel:n_sel + n_move].reshape((N, 3, D))
    uA = u[n_sel + n_move:n_sel + 2 * n_move].reshape((N, 3, D))
    return move_wolves(X, XA, leaders, uC, uA, a, lower, upper, scalar_A)


@njit(cache=True)
def update_archive(A, edges, X, F, C, u, capacity, alpha, gamma, tol, current):
    """Archive step after a sweep (section 5): merge, index, delete on overflow, rebuild.

    Non-dominated merge of the archive ``A`` and the wolves (violations ``C``; section 2.5),
    archive rows first (``DetermineDomination``: copies do not dominate each other); with
    ``tol >= 0`` copies within ``tol`` go (clean).
    With ``current`` (clean, and the initial archive) the grid is rebuilt from the merged
    archive before indexing; otherwise the current grid indexes it [quirk].  On overflow,
    ``DeleteFromRep`` and a rebuilt grid; with ``current`` the survivors are re-indexed on it,
    otherwise they keep their old indices until the next iteration's end, so leader selection
    lags [quirk].  Returns the archive, its cells and the grid.
    """
    A, cells, edges = grid.merge(A, edges, X, F, C, tol, alpha, current)
    n = A.F.shape[0]
    if n > capacity:
        A, cells, edges = grid.shrink(A, cells, edges, n - capacity, grid.POWER, gamma, u,
                                      alpha, current)
    return A, cells, edges


# ------------------------------------------------------------------------------------------


class State(NamedTuple):
    X: np.ndarray  # the pack as last evaluated
    A: Archive
    cells: np.ndarray  # each member's grid cell, as leader selection sees it
    edges: np.ndarray  # the grid, (m, nGrid - 1)
    u: np.ndarray  # the deletion spins of the next archive update
    a: np.ndarray  # a(t) for the updates t = 1, 2, ...
    fixed: tuple  # update_archive's arguments that stay fixed for the run
    hunt: tuple  # _hunt's: beta, lower, upper, scalar_A, current grid


def start(run: Run, X: np.ndarray) -> tuple[State, np.ndarray]:
    """The state before the initial evaluation (step 0), with the spins its archive update
    may delete by: the initial archive is trimmed if N > capacity."""
    p = run.params
    tol = KEEP_EVERY_COPY if p.dedupe_tol is None else p.dedupe_tol
    updates = steps(p, run.pop_size, run.iterations)
    a = schedule(a_schedule, updates)
    return State(X, dominance.empty(X.shape[1]), np.empty(0, dtype=np.int64),
                 np.empty((0, p.n_grid - 1)), run.rng.random(2 * run.pop_size), a,
                 (p.archive_size, p.alpha, p.gamma, tol),
                 (p.beta, run.lower, run.upper, p.scalar_A, p.current_grid)), X


@njit(cache=True)
def spins(N, D):
    """The uniforms of one update: leaders (N_SPINS per wolf), C and A (3 D each per wolf), then
    at most N deletions, two spins each (the archive holds <= capacity before the merge, so at
    most N can overflow); the first ``hunt`` of them go to :func:`_hunt`."""
    hunt = N_SPINS * N + 2 * 3 * N * D
    return hunt, hunt + 2 * N


@njit(cache=True)
def solve(state, X, t0, t1, rng, args, violation, cap):  # the driver's loop, compiled
    return compiled.loop(tell, ask, state, X, t0, t1, rng, args, violation, cap)


@njit(cache=True, inline="always")
def tell(s, t, X, F, C):
    """The archive update of sweep t (step 0: the initial archive, on a current grid); update
    t + 1 then draws its uniforms, unless t was the last."""
    current = t == 0 or s.hunt[4]
    A, cells, edges = update_archive(s.A, s.edges, X, F, C, s.u, *s.fixed, current)
    n = spins(X.shape[0], X.shape[1])[1] if t < s.a.shape[0] else 0
    return State(X, A, cells, edges, s.u, s.a, s.fixed, s.hunt), n, 0


@njit(cache=True, inline="always")
def ask(s, t, u, z):
    """Update t + 1's leaders and moves (section 5): the pack to evaluate; nothing after the
    last update."""
    if t == s.a.shape[0]:
        return s, s.X[:0]
    n_hunt = spins(s.X.shape[0], s.X.shape[1])[0]
    beta, lower, upper, scalar_A, _ = s.hunt
    X = _hunt(s.X, s.A.X, s.A.F, s.A.order, s.cells, u[:n_hunt], beta, s.a[t], lower, upper,
              scalar_A)
    return State(X, s.A, s.cells, s.edges, u[n_hunt:], s.a, s.fixed, s.hunt), X


ALGORITHM = Algorithm("mogwo", "MOGWO", MogwoParams, PRESETS, start, tell, ask, solve,
                      capacity="archive_size", steps=steps, budget=budget, initial_evaluation=True)
