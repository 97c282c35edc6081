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

from dataclasses import dataclass

import numpy as np
from numba import njit

from configmodel import param
from planner.optimizers.archive import DUPLICATES, dominance, niche, wheels
from planner.optimizers.archive.niche import NicheParams
from planner.optimizers.driver import Algorithm, Run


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
    return 1.0 - t ** (1.0 / p) / T ** (1.0 / p)


def normalized_inflation(I: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted inflation rates and NI as the reference computes them [quirk] (3.3, step 2).

    Each column is sorted on its own, and ``NI_k`` is the k-th smallest f1 divided by the norm
    of (k-th smallest f1, k-th smallest f2, ...): MATLAB's ``normr`` plus linear indexing.
    """
    I_sorted = np.sort(I, axis=0)
    norms = np.sqrt(np.einsum("ij,ij->i", I_sorted, I_sorted))
    with np.errstate(invalid="ignore", divide="ignore"):
        NI = np.where(norms > 0, I_sorted[:, 0] / norms, 0.0)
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


@dataclass(slots=True)
class State:
    U: np.ndarray  # the universes, about to be evaluated
    XA: np.ndarray  # the archive
    FA: np.ndarray | None  # its inflation rates (None until the first evaluation)
    CA: np.ndarray  # its violations (0 without constraint domination)


def start(run: Run, U: np.ndarray) -> State:
    return State(U, np.empty((0, len(run.lower))), None, np.empty(0))


def step(run: Run, s: State, t: int) -> None:
    """Iteration t (section 3.3): evaluate, archive, leader, then move universes 2..N."""
    p, rng, lower, upper = run.params, run.rng, run.lower, run.upper
    N, D, T = run.pop_size, len(lower), run.iterations
    U = np.clip(s.U, lower, upper)
    I, C = run.evaluate(U)
    FA = np.empty((0, I.shape[1])) if s.FA is None else s.FA
    WEP = wep(t, T, p.wep_min, p.wep_max)
    TDR = tdr(t, T, p.p)
    sigma = np.argsort(I[:, 0], kind="stable")
    S = U[sigma]
    I_sorted, NI = normalized_inflation(I)
    # Elitism: universe 1 becomes the minimum-f1 universe and stays put this iteration; under
    # constraint domination the least violating one, then the minimum f1 (section 2.5).
    # Its inflation row moves with it (the reference's X/F mismatch is a [bug], fixed).
    elite = np.lexsort((I[:, 0], C))[0] if p.constraint_domination else sigma[0]
    U[0] = U[elite]
    I[0] = I[elite]
    C[0] = C[elite]
    XA, FA, CA = dominance.merge(s.XA, FA, s.CA, U, I, C, DUPLICATES.index(p.duplicates),
                                 dominance.KEEP_EVERY_COPY)
    extra = len(FA) - p.archive_size
    if extra > 0:
        if p.refresh_counts:  # one spin per removal
            alive = niche.delete_by_spins(FA, extra, rng.random(extra), p.niche_divisor, True)
        else:  # one key per member
            with np.errstate(divide="ignore"):
                log_u = np.log(rng.random(len(FA)))
            alive = niche.delete_by_keys(FA, extra, log_u, p.niche_divisor)
        XA, FA, CA = XA[alive], FA[alive], CA[alive]
    best = XA[niche.leader(FA, p.niche_divisor, p.refresh_counts, rng.random())]
    # Hole step then wormhole step, per component of universes 2..N (3.2, 3.3 step 6).
    r = rng.random((5, N - 1, D))  # r1 (hole), r2, r3, r4 (wormhole), white-hole spin
    k = white_holes(-I_sorted[:, 0], r[4])
    moved = U[1:].copy()
    hole = r[0] < NI[1:, None]  # NI_i is the i-th *sorted* value [quirk]
    moved[hole] = S[k, np.broadcast_to(np.arange(D), k.shape)][hole]
    span = upper - lower
    base = span * r[3] + lower if p.step_form == "canonical" else span * r[3]
    plus = best + TDR * base
    minus = best - TDR * base
    worm = r[1] < WEP
    moved = np.where(worm & (r[2] < 0.5), plus, moved)
    second = r[2] >= 0.5 if p.minus_at_half else r[2] > 0.5  # the reference tests r3 > 0.5
    moved = np.where(worm & second, minus, moved)
    U[1:] = moved
    s.U, s.XA, s.FA, s.CA = U, XA, FA, CA


def output(run: Run, s: State) -> tuple[np.ndarray, np.ndarray]:
    return s.XA, s.FA


ALGORITHM = Algorithm("momvo", MomvoParams, PRESETS, start, step, output)
