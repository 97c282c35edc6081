"""Compiled evaluation of the per-waypoint problem for obstacles without acceleration.

The same quantities as :meth:`planner.problem.WaypointProblem.evaluate` (Eq. 1, the turning
angle, the swept or segment constraint, Eq. 15), written as one loop so a population of 50 against
15 spheres costs microseconds instead of the ~200 µs of the numpy path.  ``tests/test_problem.py``
checks it against the numpy path, which in turn is checked against brute-force sampling.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _segment_min_dist2(r0x, r0y, r0z, wx, wy, wz):
    """Squared minimum of |r0 + w s| over s in [0, 1]."""
    ww = wx * wx + wy * wy + wz * wz
    s = 0.0
    if ww > 0.0:
        s = -(r0x * wx + r0y * wy + r0z * wz) / ww
        s = min(max(s, 0.0), 1.0)
    dx, dy, dz = r0x + wx * s, r0y + wy * s, r0z + wz * s
    return dx * dx + dy * dy + dz * dz


@njit(cache=True)
def _leg_constraints(p0, p1, t0, t1, c0, v, safe, frozen, g, row, col0):
    """g_j = (safe_j^2 - d_min^2) / safe_j^2 for the leg p0 -> p1 over [t0, t1]."""
    dt = t1 - t0
    for j in range(c0.shape[0]):
        cx = c0[j, 0] + v[j, 0] * t0
        cy = c0[j, 1] + v[j, 1] * t0
        cz = c0[j, 2] + v[j, 2] * t0
        wx, wy, wz = p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]
        if not frozen:
            wx -= v[j, 0] * dt
            wy -= v[j, 1] * dt
            wz -= v[j, 2] * dt
        d2 = _segment_min_dist2(p0[0] - cx, p0[1] - cy, p0[2] - cz, wx, wy, wz)
        s2 = safe[j] * safe[j]
        g[row, col0 + j] = (s2 - d2) / s2


@njit(cache=True)
def _leg_speed(dz, length, env_sine, env_speed):
    """Speed along a leg from the envelope, by its climb (``SpeedEnvelope.leg_speed_kmps``)."""
    sine = dz / length if length > 0.0 else 0.0
    return np.interp(sine, env_sine, env_speed)


@njit(cache=True)
def evaluate_waypoints(U, lo, hi, x_next, current, heading, t_s, goal, c0, v, safe,
                       env_sine, env_speed, mu, frozen, check_goal_leg):
    """Return (points (n,3), t_next (n,), f (n,2), g (n,c), phi (n,2)) for unit-box ``U``;
    leg speeds (km/s) come from the envelope ``env_speed`` over climb sines ``env_sine``."""
    n = U.shape[0]
    m = c0.shape[0]
    cols = 2 * m if check_goal_leg else m
    P = np.empty((n, 3))
    t_next = np.empty(n)
    f = np.empty((n, 2))
    g = np.empty((n, cols))
    phi = np.empty((n, 2))
    hn = math.sqrt(heading[0] ** 2 + heading[1] ** 2 + heading[2] ** 2)
    p1 = np.empty(3)
    for i in range(n):
        P[i, 0] = x_next
        # outside the unit box is clamped onto it, as in WaypointProblem.to_physical
        P[i, 1] = lo[0] + min(max(U[i, 0], 0.0), 1.0) * (hi[0] - lo[0])
        P[i, 2] = lo[1] + min(max(U[i, 1], 0.0), 1.0) * (hi[1] - lo[1])
        sx, sy, sz = P[i, 0] - current[0], P[i, 1] - current[1], P[i, 2] - current[2]
        leg1 = math.sqrt(sx * sx + sy * sy + sz * sz)
        gx, gy, gz = goal[0] - P[i, 0], goal[1] - P[i, 1], goal[2] - P[i, 2]
        leg2 = math.sqrt(gx * gx + gy * gy + gz * gz)
        f[i, 0] = leg1 + leg2  # Eq. 1
        cos = 1.0
        if leg1 > 0.0 and hn > 0.0:
            cos = (sx * heading[0] + sy * heading[1] + sz * heading[2]) / (leg1 * hn)
        f[i, 1] = math.acos(min(max(cos, -1.0), 1.0))  # turning angle
        t_next[i] = t_s + leg1 / _leg_speed(sz, leg1, env_sine, env_speed)
        p1[0], p1[1], p1[2] = P[i, 0], P[i, 1], P[i, 2]
        _leg_constraints(current, p1, t_s, t_next[i], c0, v, safe, frozen, g, i, 0)
        if check_goal_leg:
            t_goal = t_next[i] + leg2 / _leg_speed(gz, leg2, env_sine, env_speed)
            _leg_constraints(p1, goal, t_next[i], t_goal, c0, v, safe, frozen, g, i, m)
        pen = 0.0
        for j in range(cols):
            if g[i, j] > 0.0:
                pen += g[i, j] * g[i, j]
        phi[i, 0] = f[i, 0] + mu * pen  # Eq. 15
        phi[i, 1] = f[i, 1] + mu * pen
    return P, t_next, f, g, phi
