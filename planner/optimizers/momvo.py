"""MOMVO: the multi-objective multi-verse optimizer (docs/optimizers.md section 3).

Universes ``U`` carry inflation rates ``I = phi(U)``.  Each iteration the universes are sorted by
the first inflation rate, white holes pass components of the sorted universes on to the others
with probability ``NI`` (black/white-hole exchange), and wormholes throw components around the
archive leader ``Best`` with probability WEP over a travelling distance TDR (Eq. 16-18 as
corrected in docs/optimizers.md section 3.2).  The archive is Mirjalili's niche archive: niche
counts pick the leader (1/count) and delete members when it overflows (count, Eq. 19).

Variants (section 1): ``reference`` is the MATLAB loop with its [quirk]s (counts computed once
per overflow, a wormhole spin of exactly 0.5 moves nowhere); ``clean`` refreshes the counts,
takes the minus branch at 0.5, and compares by constraint domination in the archive and the
elitism (section 2.5).  Both spend exactly ``N T`` evaluations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from configmodel import param
from planner import fpmath
from planner.optimizers import compiled
from planner.optimizers.archive import DUPLICATES, dominance, niche, wheels
from planner.optimizers.archive.dominance import KEEP_EVERY_COPY, Archive
from planner.optimizers.archive.niche import NicheParams
from planner.optimizers.driver import Algorithm, Run, schedule


@dataclass(frozen=True)
class MomvoParams(NicheParams):
    wep_min: float = param(0.2, range=(0.0, 1.0), doc="rho_min of Eq. 17 (Table 2)")
    wep_max: float = param(1.0, range=(0.0, 1.0), doc="rho_max of Eq. 17 (Table 2)")
    p: float = param(6.0, positive=True, range=(0.0, 100.0),
                     doc="exploitation accuracy of Eq. 18 (the paper's gamma, Table 2)")
    step_form: str = param("canonical", choices=("canonical", "range"),
                           doc="wormhole step: TDR ((ub - lb) r4 + lb) as the code has it "
                           "[quirk], or TDR (ub - lb) r4")
    # variant behaviour, set by the presets only (and refresh_counts of the niche archive)
    minus_at_half: bool = False  # a wormhole spin r3 = 0.5 takes the minus branch (r3 >= 0.5)


PRESETS = {
    "reference": MomvoParams(),
    "clean": MomvoParams(refresh_counts=True, minus_at_half=True, constraint_domination=True),
}


def wep(t: int, T: int, wep_min: float = 0.2, wep_max: float = 1.0) -> float:
    """Wormhole existence probability, Eq. 17 (t is 1-based)."""
    return wep_min + t * (wep_max - wep_min) / T


def tdr(t: int, T: int, p: float = 6.0) -> float:
    """Travelling distance rate, Eq. 18 as corrected: ``1 - t^(1/p) / T^(1/p)``."""
    return 1.0 - fpmath.pow(t, 1.0 / p) / fpmath.pow(T, 1.0 / p)  # (libm's pow is per CPU)


@njit(cache=True)
def normalized_inflation(I, by_f1=None):
    """Sorted inflation rates and NI as the reference computes them [quirk] (3.3, step 2).

    Each column is sorted on its own, and ``NI_k`` is the k-th smallest f1 divided by the norm
    of (k-th smallest f1, k-th smallest f2, ...): MATLAB's ``normr`` plus linear indexing.
    ``by_f1``: the rows in f1 order, when the caller has them, which sorts the first column.
    (Sorted values are the same whichever sort made them; only zeros of either sign may trade
    places, and a signed zero changes neither NI's comparisons nor the white-hole wheel.)
    """
    n, m = I.shape
    I_sorted = np.empty((n, m))
    for k in range(m):
        if k == 0 and by_f1 is not None:
            for i in range(n):
                I_sorted[i, 0] = I[by_f1[i], 0]
        else:
            I_sorted[:, k] = np.sort(I[:, k])
    NI = np.zeros(n)
    for i in range(n):
        sq = 0.0
        for k in range(m):
            sq += I_sorted[i, k] * I_sorted[i, k]
        norm = math.sqrt(sq)
        if norm > 0:
            NI[i] = I_sorted[i, 0] / norm
    return I_sorted, NI


@njit(cache=True)
def white_holes(weights, u):
    """The white hole of every spin in ``u`` (any shape, values in [0, 1)): Mirjalili's wheel
    over the sorted universes, falling back to 0 (the reference's universe 1).

    With all-positive objectives every weight ``-I`` is negative and the answer is always 0:
    the minimum-f1 universe (3.3, white-hole degeneracy), found here without the wheel.
    """
    out = np.zeros(u.size, dtype=np.int64)
    if np.all(weights <= 0):
        return out.reshape(u.shape)
    w_total = wheels.total(weights)
    spins = u.ravel()
    for i in range(spins.size):
        out[i] = max(wheels.mirjalili(weights, w_total, spins[i]), 0)
    return out.reshape(u.shape)


@njit(cache=True, inline="always")
def _before(a, ca, b, cb, by_violation):
    """Row ``a`` comes before row ``b`` in the elitism's order: less violation (when
    ``by_violation``), then smaller f1, NaN last (numpy's sort order)."""
    if by_violation and ca != cb:
        return ca < cb
    return a < b or (math.isnan(b) and not math.isnan(a))


@njit(cache=True)
def _archive(U, I, C, A, dup_mode, by_violation):
    """Section 3.3 steps 2-3 after the evaluation: the universes sorted by f1 (``S``), the
    white-hole weights ``-I_1`` and NI of the sorted rates, the elite universe moved to row 0 of
    ``U``, ``I`` and ``C`` (in place), and the archive ``A`` merged with the universes
    (:func:`dominance.merge`, its members in f1 order for the niche counts and the next merge).

    Elitism: universe 1 becomes the minimum-f1 universe (the first of equals); under constraint
    domination the least violating one, then the minimum f1 (section 2.5).  Its inflation row
    moves with it (the reference's X/F mismatch is a [bug], fixed).
    """
    by_f1 = np.argsort(I[:, 0], kind="mergesort")
    S = U[by_f1]
    I_sorted, NI = normalized_inflation(I, by_f1)
    elite = 0
    for i in range(1, U.shape[0]):
        if _before(I[i, 0], C[i], I[elite, 0], C[elite], by_violation):
            elite = i
    U[0] = U[elite]
    I[0] = I[elite]
    C[0] = C[elite]
    return S, -I_sorted[:, 0], NI, dominance.merge(A, U, I, C, dup_mode, KEEP_EVERY_COPY)


@njit(cache=True)
def spins(n_archive, capacity, refresh, N, D):
    """The uniforms iteration t draws once the archive holds ``n_archive`` members: one per
    removal (refreshed counts) or one per member (counts once; their logs are the keys), the
    leader's spin, and 5 (N - 1) D for the moves."""
    extra = n_archive - capacity
    n_delete = 0 if extra <= 0 else extra if refresh else n_archive
    return n_delete + 1 + 5 * (N - 1) * D


@njit(cache=True)
def _move(U, S, weights, NI, A, u, capacity, refresh, divisor, WEP, TDR, lower, upper,
          canonical, minus_at_half):
    """Section 3.3 steps 4-6: the deletions on overflow, the leader ``Best``, then the hole and
    wormhole steps of universes 2..N, clamped to the box for the next evaluation; returns them
    and the archive.

    ``u``: the iteration's uniforms (:func:`spins`): the deletions' spins, the leader's spin,
    then r1 (hole), r2, r3, r4 (wormhole) and the white-hole spin, (N - 1, D) each.  The keys'
    logs are planner.fpmath's: the same bits on every CPU, which neither numpy's vectorised log
    nor the C library's gives.
    """
    extra = A.F.shape[0] - capacity
    if extra > 0:
        used = extra if refresh else A.F.shape[0]
        A = niche.shrink(A, extra, u[:used], divisor, refresh, not refresh)
        u = u[used:]
    best = A.X[niche.leader(A.F, divisor, refresh, u[0], A.order)]
    N, D = U.shape
    r = u[1:].reshape((5, N - 1, D))
    k = white_holes(weights, r[4])
    Un = np.empty((N, D))
    for j in range(D):
        Un[0, j] = min(max(U[0, j], lower[j]), upper[j])
    for i in range(1, N):
        for j in range(D):
            x = U[i, j]
            if r[0, i - 1, j] < NI[i]:  # NI_i is the i-th *sorted* value [quirk]
                x = S[k[i - 1, j], j]
            if r[1, i - 1, j] < WEP:
                span = upper[j] - lower[j]
                base = span * r[3, i - 1, j] + lower[j] if canonical else span * r[3, i - 1, j]
                r3 = r[2, i - 1, j]
                if r3 < 0.5:
                    x = best[j] + TDR * base
                elif r3 > 0.5 or (minus_at_half and r3 == 0.5):  # the reference: r3 > 0.5
                    x = best[j] - TDR * base
            Un[i, j] = min(max(x, lower[j]), upper[j])
    return Un, A


class State(NamedTuple):
    U: np.ndarray  # the universes as last evaluated, the elite in row 0
    S: np.ndarray  # ... sorted by f1
    weights: np.ndarray  # the white-hole weights -I_1, sorted
    NI: np.ndarray  # the normalised inflation rates, sorted [quirk]
    A: Archive
    WEP: np.ndarray  # Eq. 17 for t = 1..T
    TDR: np.ndarray  # Eq. 18 for t = 1..T
    archiving: tuple  # _archive's fixed arguments: the duplicate rule, constraint domination
    moving: tuple  # _move's: capacity, refresh, divisor, lower, upper, canonical, minus_at_half


def start(run: Run, U: np.ndarray) -> tuple[State, np.ndarray]:
    """The state before the first evaluation, and the universes: U in the box."""
    p, T = run.params, run.iterations
    U = np.clip(U, run.lower, run.upper)
    archiving = (DUPLICATES.index(p.duplicates), p.constraint_domination)
    moving = (p.archive_size, p.refresh_counts, p.niche_divisor, run.lower, run.upper,
              p.step_form == "canonical", p.minus_at_half)
    none = np.empty(0)
    return State(U, U, none, none, dominance.empty(len(run.lower)),
                 schedule(wep, T, p.wep_min, p.wep_max), schedule(tdr, T, p.p), archiving,
                 moving), U


@njit(cache=True)
def solve(state, X, t0, t1, rng, args, violation, cap):  # the driver's loop, compiled
    return compiled.loop(tell, ask, state, X, t0, t1, rng, args, violation, cap)


@njit(cache=True, inline="always")
def tell(s, t, U, I, C):
    """Iteration t's evaluation (section 3.3 steps 2-3): elitism and the archive; the iteration
    then draws :func:`spins` uniforms."""
    S, weights, NI, A = _archive(U, I, C, s.A, *s.archiving)
    capacity, refresh = s.moving[0], s.moving[1]
    n = spins(A.F.shape[0], capacity, refresh, U.shape[0], U.shape[1])
    return State(U, S, weights, NI, A, s.WEP, s.TDR, s.archiving, s.moving), n, 0


@njit(cache=True, inline="always")
def ask(s, t, u, z):
    """Iteration t's deletions, leader and moves (steps 4-6): the universes of iteration t + 1
    (the last iteration's go unevaluated, as in the reference loop)."""
    U, A = _move(s.U, s.S, s.weights, s.NI, s.A, u, s.moving[0], s.moving[1], s.moving[2],
                 s.WEP[t - 1], s.TDR[t - 1], *s.moving[3:])
    return State(U, s.S, s.weights, s.NI, A, s.WEP, s.TDR, s.archiving, s.moving), U


ALGORITHM = Algorithm("momvo", "MOMVO", MomvoParams, PRESETS, start, tell, ask, solve,
                      capacity="archive_size")
