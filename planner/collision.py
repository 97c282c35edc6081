"""Collision geometry between the drone's straight segments and moving spheres (Eq. 7-13).

Three modes (docs/design.md section 2):

* ``swept`` (default): the closest approach between the drone moving uniformly along the segment
  ``w_i -> w_{i+1}`` during ``[t_i, t_{i+1}]`` and each sphere moving as ``c0 + v t + a t^2 / 2``.
  Exact: with ``a = 0`` the relative motion is linear and the minimiser is the clamped root of a
  linear equation; with ``a != 0`` the squared distance is a quartic in the segment parameter
  whose minimum over ``[0, 1]`` comes from the compiled root bracketing of
  :func:`planner.swept_kernel.min_dist2_accelerating`, exact to root precision (not LAPACK's
  eigenvalues of a companion matrix, whose last bits depend on the BLAS kernels the CPU gets).
* ``segment``: the obstacle frozen at ``t_i``, distance from its centre to the segment.
* ``paper``: Eq. 13 as printed, the discriminant ``B^2 - 4AC`` of the infinite line through the
  segment against the sphere at ``t_i`` (positive means the line meets the sphere).

All functions are vectorised over a population of ``n`` candidate segments and ``m`` obstacles.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from planner.swept_kernel import min_dist2_accelerating


def closest_approach(p0: np.ndarray, p1: np.ndarray, t0: float | np.ndarray,
                     t1: float | np.ndarray, center_km: np.ndarray, velocity_kmps: np.ndarray,
                     accel_kmps2: np.ndarray | None = None, *, frozen: bool = False) -> np.ndarray:
    """Minimum centre distance (km) between drone segments and moving spheres, shape (n, m).

    ``p0`` (3,) or (n, 3) and ``p1`` (n, 3) are the segment ends, reached at times ``t0`` and
    ``t1`` (s; scalars or (n,)).  Obstacle j is at ``center_km[j] + v t + a t^2 / 2``.
    ``frozen=True`` holds each obstacle where it is at ``t0`` (the ``segment`` mode).
    """
    p1 = np.atleast_2d(np.asarray(p1, dtype=np.float64))
    n = p1.shape[0]
    p0 = np.broadcast_to(np.asarray(p0, dtype=np.float64), (n, 3))
    t0 = np.broadcast_to(np.asarray(t0, dtype=np.float64), (n,))
    t1 = np.broadcast_to(np.asarray(t1, dtype=np.float64), (n,))
    c0 = np.asarray(center_km, dtype=np.float64)
    v = np.asarray(velocity_kmps, dtype=np.float64)
    a = np.zeros_like(c0) if accel_kmps2 is None else np.asarray(accel_kmps2, dtype=np.float64)
    dt = (t1 - t0)[:, None, None]  # (n, 1, 1)
    tt = t0[:, None, None]
    # Relative position drone - obstacle as r(s) = r0 + w s + q s^2 for s in [0, 1].
    c_start = c0[None] + v[None] * tt + 0.5 * a[None] * tt**2
    v_start = v[None] + a[None] * tt
    r0 = p0[:, None, :] - c_start
    w = (p1 - p0)[:, None, :] - v_start * dt
    ww = np.einsum("nmk,nmk->nm", w, w)
    rw = np.einsum("nmk,nmk->nm", r0, w)
    if frozen:
        w = np.broadcast_to((p1 - p0)[:, None, :], r0.shape)
        ww = np.einsum("nmk,nmk->nm", w, w)
        rw = np.einsum("nmk,nmk->nm", r0, w)
    with np.errstate(invalid="ignore", divide="ignore"):
        s_lin = np.where(ww > 0, np.clip(-rw / ww, 0.0, 1.0), 0.0)
    if frozen or not np.any(a):
        r = r0 + w * s_lin[..., None]
        return np.sqrt(np.einsum("nmk,nmk->nm", r, r))
    q = -0.5 * a[None] * dt**2
    return np.sqrt(_min_dist2_pairs(np.ascontiguousarray(r0), np.ascontiguousarray(w),
                                    np.ascontiguousarray(np.broadcast_to(q, r0.shape))))


@njit(cache=True)
def _min_dist2_pairs(r0, w, q):
    """:func:`planner.swept_kernel.min_dist2_accelerating` for every (segment, sphere) pair of
    the (n, m, 3) relative motions ``r0 + w s + q s^2``, shape (n, m)."""
    n, m = r0.shape[0], r0.shape[1]
    out = np.empty((n, m))
    for i in range(n):
        for j in range(m):
            out[i, j] = min_dist2_accelerating(r0[i, j, 0], r0[i, j, 1], r0[i, j, 2],
                                               w[i, j, 0], w[i, j, 1], w[i, j, 2],
                                               q[i, j, 0], q[i, j, 1], q[i, j, 2])
    return out


def paper_discriminant(p0: np.ndarray, p1: np.ndarray, centers_km: np.ndarray,
                       radius_km: np.ndarray) -> np.ndarray:
    """Eq. 9-13 as printed: ``D_j = B^2 - 4AC`` of the infinite line against sphere j, (n, m).

    ``centers_km`` is (m, 3), or (n, m, 3) when each candidate sees the obstacles at its own time.

    ``D_j = 4A (R^2 - d_perp^2)`` where ``d_perp`` is the distance to the infinite line, so it
    also flags spheres beyond the segment's ends (docs/design.md section 5, erratum 4).
    """
    p1 = np.atleast_2d(np.asarray(p1, dtype=np.float64))
    p0 = np.broadcast_to(np.asarray(p0, dtype=np.float64), p1.shape)
    delta = p1 - p0  # Eq. 7 with the index slip read as w_i -> w_{i+1} (erratum 3)
    rel = p0[:, None, :] - np.asarray(centers_km)
    A = np.einsum("nk,nk->n", delta, delta)[:, None]  # Eq. 10
    B = 2.0 * np.einsum("nk,nmk->nm", delta, rel)  # Eq. 11
    C = np.einsum("nmk,nmk->nm", rel, rel) - np.asarray(radius_km)[None] ** 2  # Eq. 12
    return B**2 - 4.0 * A * C  # Eq. 13


def polyline_clearance(waypoints_km: np.ndarray, times_s: np.ndarray, center_km: np.ndarray,
                       velocity_kmps: np.ndarray, accel_kmps2: np.ndarray,
                       radius_km: np.ndarray) -> np.ndarray:
    """Swept clearance (centre distance minus radius, km) of each segment to each sphere, (k, m).

    ``waypoints_km`` (k + 1, 3) are flown in order, reached at ``times_s`` (k + 1,).
    """
    w = np.asarray(waypoints_km, dtype=np.float64)
    t = np.asarray(times_s, dtype=np.float64)
    rows = [
        closest_approach(w[i], w[i + 1][None], t[i], t[i + 1], center_km, velocity_kmps,
                         accel_kmps2)[0]
        for i in range(len(w) - 1)
    ]
    return np.array(rows) - np.asarray(radius_km)[None]
