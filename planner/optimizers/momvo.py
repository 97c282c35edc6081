"""MOMVO: the multi-objective multi-verse optimizer (specs/optimizers.md section 3).

Universes ``U`` carry inflation rates ``I = phi(U)``.  Each iteration the universes are sorted by
the first inflation rate, white holes pass components of the sorted universes on to the others
with probability ``NI`` (black/white-hole exchange), and wormholes throw components around the
archive leader ``Best`` with probability WEP over a travelling distance TDR (Eq. 16-18 as
corrected in the spec, 3.2).  The archive is Mirjalili's: niche counts pick the leader (1/count)
and delete members when it overflows (count, Eq. 19).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from planner.optimizers.archive import dominance, niche, wheels
from planner.optimizers.base import (
    Evaluator,
    OptimizeResult,
    budget_cap,
    check_params,
    initial_population,
)

DEFAULTS = {
    "wep_min": 0.2,  # rho_min, Table 2
    "wep_max": 1.0,  # rho_max, Table 2
    "p": 6.0,  # exploitation accuracy (the paper's gamma in Eq. 18)
    "archive_size": 100,
    "niche_divisor": 20.0,
    "step_form": "canonical",  # "canonical": TDR*((ub-lb) r4 + lb); "range": TDR*(ub-lb) r4
    "duplicates": "first",  # Mirjalili's merge drops all copies [bug]; "drop" restores that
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


def run(fun, lower: np.ndarray, upper: np.ndarray, *, pop_size: int, iterations: int,
        rng: np.random.Generator, variant: str = "reference", x0=None,
        **params) -> OptimizeResult:
    """One MOMVO run; the output is the archive (3.3).  Exactly ``pop_size * iterations`` evals."""
    prm = check_params("momvo", params, DEFAULTS)
    clean = variant == "clean"
    N, D, T = pop_size, len(lower), iterations
    span = upper - lower
    evaluate = Evaluator(fun, budget_cap(variant, N, T))
    U = initial_population(rng, lower, upper, N, x0)
    XA = FA = None
    for t in range(1, T + 1):
        U = np.clip(U, lower, upper)
        I = evaluate(U)
        if FA is None:
            XA, FA = np.empty((0, D)), np.empty((0, I.shape[1]))
        WEP = wep(t, T, prm["wep_min"], prm["wep_max"])
        TDR = tdr(t, T, prm["p"])
        sigma = np.argsort(I[:, 0], kind="stable")
        S = U[sigma]
        I_sorted, NI = normalized_inflation(I)
        # Elitism: universe 1 becomes the minimum-f1 universe and stays put this iteration.
        # Its inflation row moves with it (the reference's X/F mismatch is a [bug], fixed).
        U[0] = S[0]
        I[0] = I[sigma[0]]
        XA, FA = dominance.merge(XA, FA, U, np.ascontiguousarray(I),
                                 dominance.DUPLICATES.index(prm["duplicates"]),
                                 dominance.KEEP_EVERY_COPY)
        extra = len(FA) - prm["archive_size"]
        divisor = float(prm["niche_divisor"])
        if extra > 0:
            if clean:
                alive = niche.delete_by_spins(FA, extra, rng.random(extra), divisor, True)
            else:
                with np.errstate(divide="ignore"):
                    log_u = np.log(rng.random(len(FA)))
                alive = niche.delete_by_keys(FA, extra, log_u, divisor)
            XA, FA = XA[alive], FA[alive]
        best = XA[niche.leader(FA, divisor, clean, rng.random())]
        # Hole step then wormhole step, per component of universes 2..N (3.2, 3.3 step 6).
        r = rng.random((5, N - 1, D))  # r1 (hole), r2, r3, r4 (wormhole), white-hole spin
        k = white_holes(-I_sorted[:, 0], r[4])
        moved = U[1:].copy()
        hole = r[0] < NI[1:, None]  # NI_i is the i-th *sorted* value [quirk]
        moved[hole] = S[k, np.broadcast_to(np.arange(D), k.shape)][hole]
        base = span * r[3] + lower if prm["step_form"] == "canonical" else span * r[3]
        plus = best + TDR * base
        minus = best - TDR * base
        worm = r[1] < WEP
        moved = np.where(worm & (r[2] < 0.5), plus, moved)
        second = r[2] >= 0.5 if clean else r[2] > 0.5  # the reference tests r3 > 0.5
        moved = np.where(worm & second, minus, moved)
        U[1:] = moved
    if clean and evaluate.n_evals != N * T:
        raise AssertionError(f"momvo clean spent {evaluate.n_evals} evaluations, not {N * T}")
    return OptimizeResult(XA, FA, evaluate.n_evals, "momvo", variant, prm)
