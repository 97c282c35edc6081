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
        b = -(r0x * wx + r0y * wy + r0z * wz)
        # the clamp decided before dividing (b / ww <= 0 iff b <= 0, >= 1 iff b >= ww): most
        # obstacles lie behind or beyond the leg, and the division is the step's dearest part
        if b >= ww:
            s = 1.0
        elif b > 0.0 or b != b:  # (NaN keeps the division and the clamp's answer)
            s = min(max(b / ww, 0.0), 1.0)
    dx, dy, dz = r0x + wx * s, r0y + wy * s, r0z + wz * s
    return dx * dx + dy * dy + dz * dz


@njit(cache=True)
def _leg_constraints(p0, p1, t0, t1, c0, v, safe, frozen, g, row, col0, positive):
    """g_j = (safe_j^2 - d_min^2) / safe_j^2 for the leg p0 -> p1 over [t0, t1]; with
    ``positive``, max(0, g_j): g_j is positive exactly when d_min^2 < safe_j^2, so only those
    obstacles need the division."""
    dt = t1 - t0
    lx, ly, lz = p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]
    for j in range(c0.shape[0]):
        cx = c0[j, 0] + v[j, 0] * t0
        cy = c0[j, 1] + v[j, 1] * t0
        cz = c0[j, 2] + v[j, 2] * t0
        wx, wy, wz = lx, ly, lz
        if not frozen:
            wx -= v[j, 0] * dt
            wy -= v[j, 1] * dt
            wz -= v[j, 2] * dt
        d2 = _segment_min_dist2(p0[0] - cx, p0[1] - cy, p0[2] - cz, wx, wy, wz)
        s2 = safe[j] * safe[j]
        if positive and d2 >= s2:  # (a NaN distance keeps its NaN, as np.maximum would)
            g[row, col0 + j] = 0.0
        else:
            g[row, col0 + j] = (s2 - d2) / s2


@njit(cache=True)
def _interp(x, xp, fp):
    """``np.interp(x, xp, fp)`` for one x and increasing ``xp``, to the last bit (numpy's and
    numba's formula), without the arrays numba's version allocates for a scalar."""
    n = xp.shape[0]
    if n == 1:
        return fp[0]
    if math.isnan(x):
        return x
    if x < xp[0]:
        return fp[0]
    if x > xp[n - 1]:
        return fp[n - 1]
    lo, hi = 0, n - 1  # bisect for the largest j with xp[j] <= x
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xp[mid] <= x:
            lo = mid
        else:
            hi = mid
    j = hi if xp[hi] <= x else lo
    if j == n - 1 or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    y = slope * (x - xp[j]) + fp[j]
    if math.isnan(y):  # numpy then tries the other end, then a flat segment
        y = slope * (x - xp[j + 1]) + fp[j + 1]
        if math.isnan(y) and fp[j] == fp[j + 1]:
            y = fp[j]
    return y


@njit(cache=True)
def _leg_speed(dz, length, env_sine, env_speed):
    """Speed along a leg from the envelope, by its climb (``SpeedEnvelope.leg_speed_kmps``)."""
    sine = dz / length if length > 0.0 else 0.0
    return _interp(sine, env_sine, env_speed)


@njit(cache=True)
def _block_sum(a, row, lo, n):
    """numpy's pairwise sum of ``a[row, lo:lo + n]`` for n <= 128: below 8 values one by one
    from 0, else eight running sums over blocks of 8, combined in pairs, then the rest."""
    if n < 8:
        total = 0.0
        for i in range(lo, lo + n):
            total += a[row, i]
        return total
    r0, r1, r2, r3 = a[row, lo], a[row, lo + 1], a[row, lo + 2], a[row, lo + 3]
    r4, r5, r6, r7 = a[row, lo + 4], a[row, lo + 5], a[row, lo + 6], a[row, lo + 7]
    i = lo + 8
    while i < lo + n - n % 8:
        r0 += a[row, i]
        r1 += a[row, i + 1]
        r2 += a[row, i + 2]
        r3 += a[row, i + 3]
        r4 += a[row, i + 4]
        r5 += a[row, i + 5]
        r6 += a[row, i + 6]
        r7 += a[row, i + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < lo + n:
        total += a[row, i]
        i += 1
    return total


@njit(cache=True)
def _pairwise_sum(a, row, lo, n):
    """``a[row, lo:lo + n].sum()`` as numpy adds it, to the last bit: blocks of at most 128
    (:func:`_block_sum`); above that the sum of the two halves, cut at a multiple of 8.

    The halving is walked with an explicit stack, not by recursion: numba cannot reload a
    recursive function from its cache ("Symbol not found").
    """
    if n <= 128:
        return _block_sum(a, row, lo, n)
    task_lo = np.empty(128, np.int64)  # depth <= 2 log2(n): ample for any row length
    task_n = np.empty(128, np.int64)
    task_join = np.empty(128, np.bool_)  # True: both halves are on the value stack, add them
    value = np.empty(128)
    tasks, values = 1, 0
    task_lo[0], task_n[0], task_join[0] = lo, n, False
    while tasks > 0:
        tasks -= 1
        t_lo, t_n, join = task_lo[tasks], task_n[tasks], task_join[tasks]
        if join:
            values -= 1
            value[values - 1] = value[values - 1] + value[values]
        elif t_n <= 128:
            value[values] = _block_sum(a, row, t_lo, t_n)
            values += 1
        else:
            half = t_n // 2 - (t_n // 2) % 8
            # popped in reverse: the first half is summed first, then the second, then joined
            task_lo[tasks:tasks + 3] = (t_lo, t_lo + half, t_lo)
            task_n[tasks:tasks + 3] = (t_n, t_n - half, half)
            task_join[tasks:tasks + 3] = (True, False, False)
            tasks += 3
    return value[0]


@njit(cache=True)
def _evaluate(U, lo, hi, x_next, current, heading, t_s, goal, c0, v, safe, env_sine, env_speed,
              mu, frozen, check_goal_leg, full):
    """The per-waypoint problem for every row of ``U``: (P, t_next, f, g, phi, cv).

    ``full``: every array filled (cv left empty; :class:`planner.problem.Evaluation` derives
    it).  Otherwise only what an optimizer reads, phi and the total violation cv, and the other
    arrays are empty but one row of g, the scratch of each candidate's max(0, g_j).
    """
    n = U.shape[0]
    m = c0.shape[0]
    cols = 2 * m if check_goal_leg else m
    kept = n if full else 0
    P = np.empty((kept, 3))
    t_next = np.empty(kept)
    f = np.empty((kept, 2))
    g = np.empty((kept if full else 1, cols))
    phi = np.empty((n, 2))
    cv = np.empty(0 if full else n)
    hn = math.sqrt(heading[0] ** 2 + heading[1] ** 2 + heading[2] ** 2)
    p1 = np.empty(3)
    for i in range(n):
        row = i if full else 0
        p1[0] = x_next
        # outside the unit box is clamped onto it, as in WaypointProblem.to_physical
        p1[1] = lo[0] + min(max(U[i, 0], 0.0), 1.0) * (hi[0] - lo[0])
        p1[2] = lo[1] + min(max(U[i, 1], 0.0), 1.0) * (hi[1] - lo[1])
        sx, sy, sz = p1[0] - current[0], p1[1] - current[1], p1[2] - current[2]
        leg1 = math.sqrt(sx * sx + sy * sy + sz * sz)
        gx, gy, gz = goal[0] - p1[0], goal[1] - p1[1], goal[2] - p1[2]
        leg2 = math.sqrt(gx * gx + gy * gy + gz * gz)
        f1 = leg1 + leg2  # Eq. 1
        cos = 1.0
        if leg1 > 0.0 and hn > 0.0:
            cos = (sx * heading[0] + sy * heading[1] + sz * heading[2]) / (leg1 * hn)
        f2 = math.acos(min(max(cos, -1.0), 1.0))  # turning angle
        t1 = t_s + leg1 / _leg_speed(sz, leg1, env_sine, env_speed)
        _leg_constraints(current, p1, t_s, t1, c0, v, safe, frozen, g, row, 0, not full)
        if check_goal_leg:
            t_goal = t1 + leg2 / _leg_speed(gz, leg2, env_sine, env_speed)
            _leg_constraints(p1, goal, t1, t_goal, c0, v, safe, frozen, g, row, m, not full)
        pen = 0.0
        for j in range(cols):
            if g[row, j] > 0.0:
                pen += g[row, j] * g[row, j]
        phi[i, 0] = f1 + mu * pen  # Eq. 15
        phi[i, 1] = f2 + mu * pen
        if full:
            P[i, 0], P[i, 1], P[i, 2] = p1[0], p1[1], p1[2]
            t_next[i] = t1
            f[i, 0], f[i, 1] = f1, f2
        else:  # np.maximum(g, 0).sum(axis=1), numpy's order of additions
            cv[i] = _pairwise_sum(g, 0, 0, cols)
    return P, t_next, f, g, phi, cv


@njit(cache=True)
def evaluate_waypoints(U, lo, hi, x_next, current, heading, t_s, goal, c0, v, safe,
                       env_sine, env_speed, mu, frozen, check_goal_leg):
    """Return (points (n,3), t_next (n,), f (n,2), g (n,c), phi (n,2)) for unit-box ``U``;
    leg speeds (km/s) come from the envelope ``env_speed`` over climb sines ``env_sine``."""
    P, t_next, f, g, phi, _ = _evaluate(U, lo, hi, x_next, current, heading, t_s, goal, c0, v,
                                        safe, env_sine, env_speed, mu, frozen, check_goal_leg,
                                        True)
    return P, t_next, f, g, phi


@njit(cache=True)
def objectives(U, lo, hi, x_next, current, heading, t_s, goal, c0, v, safe, env_sine,
               env_speed, mu, frozen, check_goal_leg):
    """What an optimizer sees of unit-box ``U``: phi (n, 2) and the total violation (n,), the
    same bits as :func:`evaluate_waypoints`' phi and ``np.maximum(g, 0).sum(axis=1)``."""
    _, _, _, _, phi, cv = _evaluate(U, lo, hi, x_next, current, heading, t_s, goal, c0, v,
                                    safe, env_sine, env_speed, mu, frozen, check_goal_leg,
                                    False)
    return phi, cv
