"""Front-quality indicators for Tables 3-5 (docs/analysis.md section 1).

Every function takes fronts "as given": numpy-compatible arrays whose rows are points and whose
columns are objectives, all minimised, and returns a plain float. Preprocessing (feasible only,
raw objectives, no duplicates, non-dominated) is a separate step, `preprocess_front`, so that an
indicator never silently changes its input. An empty front is allowed everywhere; its shape may
be (0, m) or simply (0,).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

__all__ = [
    "ReferenceFront",
    "coverage",
    "epsilon_additive",
    "hypervolume",
    "igd",
    "igd_plus",
    "maximum_spread",
    "normalize",
    "normalized_hypervolume",
    "per_front_hypervolume",
    "preprocess_front",
    "reference_front",
]

MS_VARIANTS = ("diagonal", "zitzler", "normalized")


# --------------------------------------------------------------------------- input handling


def _as_front(F: ArrayLike, name: str = "F", *, check_finite: bool = True) -> np.ndarray:
    """Return F as a float (n, m) array; an empty input becomes (0, m) or (0, 0)."""
    arr = np.asarray(F, dtype=float)
    if arr.size == 0:
        m = arr.shape[-1] if arr.ndim == 2 else 0
        return np.empty((0, m))
    if arr.ndim != 2:
        raise ValueError(f"{name} must be 2-D (rows are points), got shape {arr.shape}")
    if check_finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf; indicators take raw, finite objectives")
    return arr


def _as_point(p: ArrayLike, name: str) -> np.ndarray:
    arr = np.asarray(p, dtype=float)
    if arr.ndim != 1 or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite 1-D vector, got {p!r}")
    return arr


def _check_same_m(A: np.ndarray, B: np.ndarray) -> None:
    # A (0, 0) empty front carries no dimension, so it matches anything.
    if A.shape[1] and B.shape[1] and A.shape[1] != B.shape[1]:
        raise ValueError(f"objective counts differ: {A.shape[1]} vs {B.shape[1]}")


# --------------------------------------------------------------------------- hypervolume (1.2)


def hypervolume(F: ArrayLike, ref: ArrayLike) -> float:
    """Exact 2-D hypervolume of F with reference point `ref` (spec 1.2, O(n log n) sweep).

    Only points strictly better than `ref` in both objectives count; dominated points and
    duplicates are harmless, so no filtering is needed beforehand. Empty front -> 0.0.
    """
    P = _as_front(F)
    r = _as_point(ref, "ref")
    if r.shape != (2,):
        raise ValueError("the exact sweep is 2-D: ref must have two components")
    if P.shape[0] == 0:
        return 0.0
    _check_same_m(P, r[None, :])
    P = P[np.all(P < r, axis=1)]  # step 1
    if P.shape[0] == 0:
        return 0.0
    P = P[np.lexsort((P[:, 1], P[:, 0]))]  # step 2: f1 ascending, ties by f2 ascending
    # Step 3, vectorised: the running level before point i is min(r2, f2 of points 0..i-1);
    # a point at or above that level adds nothing (the clip), otherwise a slab of that height.
    level = np.minimum.accumulate(np.concatenate(([r[1]], P[:-1, 1])))
    height = np.clip(level - P[:, 1], 0.0, None)
    return float(np.sum((r[0] - P[:, 0]) * height))


def normalize(F: ArrayLike, ideal: ArrayLike, nadir: ArrayLike) -> np.ndarray:
    """Min-max normalise F with f' = (f - ideal) / (nadir - ideal) (spec 1.2, candidate (a)).

    An objective whose range is 0 (or subnormal, which no division survives) is divided by 1
    instead, so it is only shifted.
    """
    P = _as_front(F)
    lo = np.asarray(ideal, dtype=float)
    hi = np.asarray(nadir, dtype=float)
    if lo.ndim != 1 or lo.shape != hi.shape:
        raise ValueError("ideal and nadir must be 1-D vectors of the same length")
    if P.shape[0] == 0:
        # Checked before finiteness: an all-empty scenario has NaN ideal/nadir (reference_front).
        return np.empty((0, lo.size))
    lo, hi = _as_point(lo, "ideal"), _as_point(hi, "nadir")
    if np.any(hi < lo):
        raise ValueError("nadir must be >= ideal componentwise")
    _check_same_m(P, lo[None, :])
    scale = hi - lo
    scale[scale < np.finfo(float).tiny] = 1.0
    return (P - lo) / scale


def normalized_hypervolume(
    F: ArrayLike, ideal: ArrayLike, nadir: ArrayLike, ref: ArrayLike = (1.1, 1.1)
) -> float:
    """HV of F after pooled normalisation with (ideal, nadir); the spec's default (1.2).

    With ref = (1.1, 1.1) the maximum is 1.21; ref = (1, 1) gives the paper's [0, 1] scale.
    """
    return hypervolume(normalize(F, ideal, nadir), ref)


def per_front_hypervolume(F: ArrayLike, ref: ArrayLike = (1.0, 1.0)) -> float:
    """Diagnostic, NOT Pareto compliant: HV of F scaled by its own min and max (spec 1.2 (b)).

    Exists only to test the hypothesis that the paper's Table 4 normalised each front by
    itself; values of different fronts cannot be compared with each other.
    """
    P = _as_front(F)
    if P.shape[0] == 0:
        return 0.0
    return hypervolume(normalize(P, P.min(axis=0), P.max(axis=0)), ref)


# --------------------------------------------------------------------------- maximum spread (1.1)


def maximum_spread(F: ArrayLike, variant: str = "diagonal", *, R: ArrayLike | None = None) -> float:
    """Maximum spread of F (spec 1.1, Table 3).

    variant:
      "diagonal"   MS_D = sqrt(sum_i range_i^2), the bounding-box diagonal (Table 3's MS);
      "zitzler"    MS_Z = sqrt(sum_i range_i), as Zitzler-Deb-Thiele (2000) print M3*;
      "normalized" MS_N = sqrt(mean_i [overlap_i / range_i(R)]^2) against the reference front R,
                   overlaps clamped at 0; objectives with a zero reference range are skipped
                   (the mean runs over the remaining ones, so MS_N stays in [0, 1]).
    An empty front or a single point gives 0 for every variant.
    """
    if variant not in MS_VARIANTS:
        raise ValueError(f"variant must be one of {MS_VARIANTS}, got {variant!r}")
    P = _as_front(F)
    if variant == "normalized" and R is None:
        raise ValueError("variant 'normalized' needs the reference front R=")
    if P.shape[0] < 2:
        return 0.0
    lo, hi = P.min(axis=0), P.max(axis=0)
    if variant == "diagonal":
        return float(np.sqrt(np.sum((hi - lo) ** 2)))
    if variant == "zitzler":
        return float(np.sqrt(np.sum(hi - lo)))
    Q = _as_front(R, "R")
    if Q.shape[0] < 2:
        return 0.0
    _check_same_m(P, Q)
    r_lo, r_hi = Q.min(axis=0), Q.max(axis=0)
    r_range = r_hi - r_lo
    used = r_range > 0
    if not np.any(used):
        return 0.0
    overlap = np.clip(np.minimum(hi, r_hi) - np.maximum(lo, r_lo), 0.0, None)
    ratio = overlap[used] / r_range[used]
    return float(np.sqrt(np.mean(ratio**2)))


# --------------------------------------------------------------------------- C-metric (1.3)


def coverage(A: ArrayLike, B: ArrayLike) -> float:
    """C(A, B): share of B weakly dominated by some member of A (Zitzler & Thiele 1999; 1.3).

    Weak dominance (a_i <= b_i for all i), so shared points count as covered and C(A, A) = 1.
    NaN if B is empty (nothing to cover); 0.0 if A is empty and B is not.
    """
    P = _as_front(A, "A")
    Q = _as_front(B, "B")
    if Q.shape[0] == 0:
        return float("nan")
    if P.shape[0] == 0:
        return 0.0
    _check_same_m(P, Q)
    covers = np.all(P[:, None, :] <= Q[None, :, :], axis=2)  # (|A|, |B|)
    return float(np.mean(np.any(covers, axis=0)))


# --------------------------------------------------------------------------- IGD, IGD+ (1.4)


def _mean_min_distance(F: ArrayLike, Z: ArrayLike, *, plus: bool) -> float:
    P = _as_front(F)
    Q = _as_front(Z, "Z")
    if Q.shape[0] == 0:
        raise ValueError("the reference set Z is empty")
    if P.shape[0] == 0:
        return float("inf")  # nothing approximates Z
    _check_same_m(P, Q)
    return float(np.mean(_min_distances(np.ascontiguousarray(P), np.ascontiguousarray(Q), plus)))


@njit(cache=True)
def _min_distances(P: np.ndarray, Q: np.ndarray, plus: bool) -> np.ndarray:
    """For each z in Q, min over a in P of ||a - z|| (with plus, of its part where a is worse).

    A loop, not a (|Z|, |F|, m) array: the pooled reference fronts hold thousands of points, and
    the report computes this for every mission. The squared distance is summed objective by
    objective and the square root taken of each minimum only (sqrt is monotone), which gives
    the same bits as numpy's sqrt(sum(d ** 2, axis=2)).min(axis=1) on finite input.
    """
    out = np.empty(Q.shape[0])
    for i in range(Q.shape[0]):
        best = np.inf
        for j in range(P.shape[0]):
            d2 = 0.0
            for k in range(P.shape[1]):
                diff = P[j, k] - Q[i, k]
                if plus and diff < 0.0:
                    diff = 0.0  # only the part where a is worse than z counts
                d2 += diff * diff
            best = min(best, d2)
        out[i] = np.sqrt(best)
    return out


def igd(F: ArrayLike, Z: ArrayLike) -> float:
    """IGD(F; Z) = mean over z in Z of min over a in F of ||a - z||_2 (spec 1.4).

    The arithmetic mean, as pymoo / moocore / DEAP; not Van Veldhuizen's sqrt(sum d^2)/|Z|.
    Empty F -> inf; empty Z -> ValueError.
    """
    return _mean_min_distance(F, Z, plus=False)


def igd_plus(F: ArrayLike, Z: ArrayLike) -> float:
    """IGD+(F; Z) with d+(z, a) = sqrt(sum_i max(a_i - z_i, 0)^2) (Ishibuchi et al. 2015; 1.4).

    Weakly Pareto compliant, and never larger than IGD. Empty F -> inf; empty Z -> ValueError.
    """
    return _mean_min_distance(F, Z, plus=True)


def epsilon_additive(F: ArrayLike, Z: ArrayLike) -> float:
    """Additive epsilon eps+(F; Z) = max_z min_a max_i (a_i - z_i) (spec 5, cross-check only).

    The smallest shift that makes F weakly dominate every z in Z. Empty F -> inf.
    """
    P = _as_front(F)
    Q = _as_front(Z, "Z")
    if Q.shape[0] == 0:
        raise ValueError("the reference set Z is empty")
    if P.shape[0] == 0:
        return float("inf")
    _check_same_m(P, Q)
    worst = np.max(P[None, :, :] - Q[:, None, :], axis=2)  # (|Z|, |F|)
    return float(np.max(np.min(worst, axis=1)))


# --------------------------------------------------------------------------- preprocessing


def _nondominated_rows(P: np.ndarray) -> np.ndarray:
    """Mask of the non-dominated rows of P, which must be unique and lexicographically sorted."""
    n, m = P.shape
    if n == 0:
        return np.zeros(0, dtype=bool)
    if m == 2:
        # Sorted by (f1, f2) and unique: every earlier row has f1 <= ours, so one of them
        # dominates us iff its f2 <= ours; later rows cannot. Keep rows below the running min.
        prev_min = np.minimum.accumulate(np.concatenate(([np.inf], P[:-1, 1])))
        return P[:, 1] < prev_min
    # General m, O(n^2 m): rows are unique, so weak dominance by another row is dominance.
    dominated = np.zeros(n, dtype=bool)
    for i in range(n):
        le = np.all(P[i] <= P, axis=1)
        le[i] = False
        dominated |= le
    return ~dominated


def preprocess_front(F: ArrayLike, feasible: ArrayLike | None = None) -> np.ndarray:
    """Apply the spec's conventions to a raw archive: the front every indicator expects.

    Keeps the rows where `feasible` is true (all rows if None), drops exact duplicates, keeps
    only the non-dominated rows, and returns them sorted by f1 (ties by f2, ...). Pass raw
    objectives, never the penalised phi_k of Eq. 15; infeasible rows may hold anything.
    """
    P = _as_front(F, check_finite=False)
    if feasible is not None:
        mask = np.asarray(feasible)
        if mask.dtype != bool or mask.shape != (P.shape[0],):
            raise ValueError("feasible must be a boolean vector with one entry per row of F")
        P = P[mask]
    if P.shape[0] == 0:
        return np.empty((0, P.shape[1]))
    if not np.all(np.isfinite(P)):
        raise ValueError("feasible rows of F contain NaN or inf")
    P = np.unique(P, axis=0)  # also sorts rows lexicographically
    return P[_nondominated_rows(P)]


@dataclass(frozen=True, eq=False)
class ReferenceFront:
    """Pooled reference front R_s of one scenario, with its ideal z* and nadir z^nad."""

    points: np.ndarray
    ideal: np.ndarray
    nadir: np.ndarray

    def normalize(self, F: ArrayLike) -> np.ndarray:
        """F normalised with this front's ideal and nadir (see `normalize`)."""
        return normalize(F, self.ideal, self.nadir)


def reference_front(fronts: Iterable[ArrayLike]) -> ReferenceFront:
    """Non-dominated subset of the union of `fronts`, plus its componentwise min and max.

    Feed it preprocessed fronts (5 algorithms x 10 runs of one scenario). If every front is
    empty, the points are empty and ideal/nadir are NaN (indicators of empty fronts still work).
    """
    arrays = [_as_front(f, "front") for f in fronts]
    dims = {a.shape[1] for a in arrays if a.shape[1]}
    if len(dims) > 1:
        raise ValueError(f"fronts have different objective counts: {sorted(dims)}")
    m = dims.pop() if dims else 2
    stacked = [a for a in arrays if a.shape[0]]
    union = np.concatenate(stacked) if stacked else np.empty((0, m))
    points = preprocess_front(union)
    if points.shape[0] == 0:
        nan = np.full(m, np.nan)
        return ReferenceFront(points, nan, nan.copy())
    return ReferenceFront(points, points.min(axis=0), points.max(axis=0))


HV_REF = (1.1, 1.1)  # the first-step HV's reference point, in the normalised objectives


def first_step_hv(front: np.ndarray, reference: np.ndarray) -> float:
    """HV of a first-step archive's feasible raw (f1, f2) against the reference front's box:
    both normalised by the reference's ideal and nadir, reference point (1.1, 1.1); 0 for an
    empty archive or reference.  (The sweep's and the convergence table's HV; here, not in
    analysis.sweep, so a worker computing the table does not import scipy.stats and pandas.)"""
    F = preprocess_front(front)
    if F.shape[0] == 0 or reference.shape[0] == 0:
        return 0.0
    ideal, nadir = reference.min(axis=0), reference.max(axis=0)
    return hypervolume(np.minimum(normalize(F, ideal, nadir), HV_REF), HV_REF)
