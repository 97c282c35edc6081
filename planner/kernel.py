"""Compiled evaluation of the per-waypoint problem (swept, segment and printed modes).

The same quantities as :meth:`planner.problem.WaypointProblem.evaluate` (Eq. 1, the turning
angle, the swept or segment constraint or the printed discriminant, Eq. 15), compiled so a
population of 50 against 15 spheres costs microseconds instead of the ~200 µs of the numpy
path; the constraints run obstacle by obstacle over the whole population, in vector
instructions, and an accelerating obstacle's swept distance comes from the quartic of
:mod:`planner.swept_kernel`.
``tests/test_problem.py`` checks it against the numpy path, which in turn is checked against
brute-force sampling.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.fpmath import acos
from planner.swept_kernel import min_dist2_accelerating

# The constraint modes (``World.constraint``): the kernels take the mode as an integer, so the
# three share one compiled signature.
SWEPT, SEGMENT, PRINTED = 0, 1, 2
MODES = {"swept": SWEPT, "segment": SEGMENT, "paper": PRINTED}


# error_model="numpy": a float division by zero gives inf or NaN instead of raising, so the
# loops carry no check per division and compile to vector instructions (the divisions here
# never divide by zero; the answers are the same bits)
@njit(cache=True, error_model="numpy")
def _segment_min_dist2(r0x, r0y, r0z, wx, wy, wz):
    """Squared minimum of |r0 + w s| over s in [0, 1]."""
    ww = wx * wx + wy * wy + wz * wz
    s = min(max(-(r0x * wx + r0y * wy + r0z * wz) / ww, 0.0), 1.0) if ww > 0.0 else 0.0
    dx, dy, dz = r0x + wx * s, r0y + wy * s, r0z + wz * s
    return dx * dx + dy * dy + dz * dz


@njit(cache=True, error_model="numpy")
def _leg_constraints(A, B, T0, T1, c0, v, a, safe, mode, positive, gT, col0):
    """``gT[col0 + j, i] = (safe_j^2 - d_min^2) / safe_j^2`` for the leg ``A[:, i] -> B[:, i]``
    flown over ``[T0[i], T1[i]]`` against obstacle j; with ``positive``, ``max(0, g_j)``: g_j
    is positive exactly when ``d_min^2 < safe_j^2``, so only those need the division.  The
    segment mode freezes the obstacles at T0; the printed mode is :func:`_printed_leg`.

    Obstacle by obstacle, the legs in the inner loop: one stride-1 pass per obstacle that the
    compiler turns into vector instructions.  An obstacle that accelerates goes through
    :func:`_accelerating_leg` instead; ``a`` is None when none does, and numba then compiles
    this function without that branch (it prunes a test of an argument typed None), which
    keeps the uniform loop's vector code as fast as without acceleration support.
    """
    if mode == PRINTED:
        _printed_leg(A, B, T0, c0, v, a, safe, positive, gT, col0)
        return
    frozen = mode == SEGMENT
    for j in range(c0.shape[0]):
        if a is not None and (a[j, 0] != 0.0 or a[j, 1] != 0.0 or a[j, 2] != 0.0):
            _accelerating_leg(A, B, T0, T1, c0, v, a, safe, frozen, positive, gT, col0, j)
            continue
        s2 = safe[j] * safe[j]
        for i in range(T0.shape[0]):
            t0 = T0[i]
            dt = T1[i] - t0
            cx = c0[j, 0] + v[j, 0] * t0
            cy = c0[j, 1] + v[j, 1] * t0
            cz = c0[j, 2] + v[j, 2] * t0
            wx, wy, wz = B[0, i] - A[0, i], B[1, i] - A[1, i], B[2, i] - A[2, i]
            if not frozen:
                wx -= v[j, 0] * dt
                wy -= v[j, 1] * dt
                wz -= v[j, 2] * dt
            d2 = _segment_min_dist2(A[0, i] - cx, A[1, i] - cy, A[2, i] - cz, wx, wy, wz)
            if positive and d2 >= s2:  # (a NaN distance keeps its NaN, as np.maximum would)
                gT[col0 + j, i] = 0.0
            else:
                gT[col0 + j, i] = (s2 - d2) / s2


@njit(cache=True, error_model="numpy")
def _printed_leg(A, B, T0, c0, v, a, safe, positive, gT, col0):
    """Eq. 9-13 as printed: ``gT[col0 + j, i] = B^2 - 4AC`` of the infinite line through the
    leg ``A[:, i] -> B[:, i]`` against obstacle j where it is at ``T0[i]``; with ``positive``,
    ``max(0, D_j)``.  The formulas of :func:`planner.collision.paper_discriminant` and
    ``Scenario.centers_at``, the products summed in order: numpy's einsum may fuse them (FMA
    where the CPU has it), so the two agree to rounding, not to the bit."""
    for j in range(c0.shape[0]):
        r2 = safe[j] * safe[j]
        for i in range(T0.shape[0]):
            t0 = T0[i]
            cx = c0[j, 0] + v[j, 0] * t0
            cy = c0[j, 1] + v[j, 1] * t0
            cz = c0[j, 2] + v[j, 2] * t0
            if a is not None:
                cx += 0.5 * a[j, 0] * (t0 * t0)
                cy += 0.5 * a[j, 1] * (t0 * t0)
                cz += 0.5 * a[j, 2] * (t0 * t0)
            dx, dy, dz = B[0, i] - A[0, i], B[1, i] - A[1, i], B[2, i] - A[2, i]  # Eq. 7
            rx, ry, rz = A[0, i] - cx, A[1, i] - cy, A[2, i] - cz
            qa = dx * dx + dy * dy + dz * dz  # Eq. 10
            qb = 2.0 * (dx * rx + dy * ry + dz * rz)  # Eq. 11
            qc = (rx * rx + ry * ry + rz * rz) - r2  # Eq. 12
            d = qb * qb - 4.0 * qa * qc  # Eq. 13
            gT[col0 + j, i] = 0.0 if positive and d <= 0.0 else d


# A pair is cleared without the quartic when the linear part's minimum, less the most the
# curvature can bring it closer, is this far (relative) outside the safe radius: far above the
# rounding of either computation, so the quartic's own answer would have cleared it too.
CLEAR_MARGIN = 1e-9


@njit(cache=True, error_model="numpy")
def _accelerating_leg(A, B, T0, T1, c0, v, a, safe, frozen, positive, gT, col0, j):
    """:func:`_leg_constraints` for obstacle j, which accelerates: the swept distance over the
    quartic of :func:`planner.swept_kernel.min_dist2_accelerating` (the segment mode freezes
    the obstacle where it is at t_i, as the numpy path does).

    With ``positive`` the quartic is skipped where it cannot matter: ``|r0 + w s + q s^2| >=
    |r0 + w s| - |q|`` on ``[0, 1]``, so a leg whose straight-line bound clears ``safe_j`` by
    :data:`CLEAR_MARGIN` has g_j <= 0 whatever the curvature.
    """
    s2 = safe[j] * safe[j]
    clear = safe[j] * (1.0 + CLEAR_MARGIN)
    for i in range(T0.shape[0]):
        t0 = T0[i]
        dt = T1[i] - t0
        cx = c0[j, 0] + v[j, 0] * t0 + 0.5 * a[j, 0] * (t0 * t0)
        cy = c0[j, 1] + v[j, 1] * t0 + 0.5 * a[j, 1] * (t0 * t0)
        cz = c0[j, 2] + v[j, 2] * t0 + 0.5 * a[j, 2] * (t0 * t0)
        r0x, r0y, r0z = A[0, i] - cx, A[1, i] - cy, A[2, i] - cz
        wx, wy, wz = B[0, i] - A[0, i], B[1, i] - A[1, i], B[2, i] - A[2, i]
        if frozen:
            d2 = _segment_min_dist2(r0x, r0y, r0z, wx, wy, wz)
        else:
            # relative motion r(s) = r0 + w s + q s^2 over the leg, s = (t - t_i) / dt
            wx -= (v[j, 0] + a[j, 0] * t0) * dt
            wy -= (v[j, 1] + a[j, 1] * t0) * dt
            wz -= (v[j, 2] + a[j, 2] * t0) * dt
            dt2 = dt * dt
            qx, qy, qz = -0.5 * a[j, 0] * dt2, -0.5 * a[j, 1] * dt2, -0.5 * a[j, 2] * dt2
            if positive:
                bound = math.sqrt(_segment_min_dist2(r0x, r0y, r0z, wx, wy, wz))
                if bound - math.sqrt(qx * qx + qy * qy + qz * qz) > clear:
                    gT[col0 + j, i] = 0.0
                    continue
            d2 = min_dist2_accelerating(r0x, r0y, r0z, wx, wy, wz, qx, qy, qz)
        if positive and d2 >= s2:
            gT[col0 + j, i] = 0.0
        else:
            gT[col0 + j, i] = (s2 - d2) / s2


@njit(cache=True, error_model="numpy")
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
    # the largest j with xp[j] <= x, as numpy's bisection finds it: guessed as if xp were
    # evenly spaced (the envelopes are), then walked to the answer, exact for any increasing xp
    j = min(max(int((x - xp[0]) / (xp[n - 1] - xp[0]) * (n - 1)), 0), n - 1)
    while j < n - 1 and xp[j + 1] <= x:
        j += 1
    while j > 0 and xp[j] > x:
        j -= 1
    if j == n - 1 or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    y = slope * (x - xp[j]) + fp[j]
    if math.isnan(y):  # numpy then tries the other end, then a flat segment
        y = slope * (x - xp[j + 1]) + fp[j + 1]
        if math.isnan(y) and fp[j] == fp[j + 1]:
            y = fp[j]
    return y


@njit(cache=True, error_model="numpy")
def _leg_speed(dz, length, env_sine, env_speed):
    """Speed along a leg from the envelope, by its climb (``SpeedEnvelope.leg_speed_kmps``)."""
    sine = dz / length if length > 0.0 else 0.0
    return _interp(sine, env_sine, env_speed)


@njit(cache=True)
def _block_sum(a, lo, n):
    """numpy's pairwise sum of ``a[lo:lo + n]`` (1-D) for n <= 128: below 8 values one by one
    from 0, else eight running sums over blocks of 8, combined in pairs, then the rest."""
    if n < 8:
        total = 0.0
        for i in range(lo, lo + n):
            total += a[i]
        return total
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = lo + 8
    while i < lo + n - n % 8:
        r0 += a[i]
        r1 += a[i + 1]
        r2 += a[i + 2]
        r3 += a[i + 3]
        r4 += a[i + 4]
        r5 += a[i + 5]
        r6 += a[i + 6]
        r7 += a[i + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < lo + n:
        total += a[i]
        i += 1
    return total


@njit(cache=True)
def _pairwise_sum(a, lo, n):
    """``a[lo:lo + n].sum()`` (1-D) as numpy adds it, to the last bit: blocks of at most 128
    (:func:`_block_sum`); above that the sum of the two halves, cut at a multiple of 8.

    The halving is walked with an explicit stack, not by recursion: numba cannot reload a
    recursive function from its cache ("Symbol not found").
    """
    if n <= 128:
        return _block_sum(a, lo, n)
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
            value[values] = _block_sum(a, t_lo, t_n)
            values += 1
        else:
            half = t_n // 2 - (t_n // 2) % 8
            # popped in reverse: the first half is summed first, then the second, then joined
            task_lo[tasks:tasks + 3] = (t_lo, t_lo + half, t_lo)
            task_n[tasks:tasks + 3] = (t_n, t_n - half, half)
            task_join[tasks:tasks + 3] = (True, False, False)
            tasks += 3
    return value[0]


@njit(cache=True, error_model="numpy")
def _evaluate(U, lo, hi, x_next, current, heading, t_s, goal, c0, v, a, safe, env_sine,
              env_speed, mu, mode, check_goal_leg, full):
    """The per-waypoint problem for every row of ``U``: (P, t_next, f, g, phi, cv).

    ``full``: every array filled (cv left empty; :class:`planner.problem.Evaluation` derives
    it).  Otherwise only what an optimizer reads, phi and the total violation cv, and g is
    left empty.  Three passes: the points, legs and objectives candidate by candidate; the
    constraints obstacle by obstacle (:func:`_leg_constraints`); the penalty (Eq. 15) and
    the violation.
    """
    n = U.shape[0]
    m = c0.shape[0]
    cols = 2 * m if check_goal_leg else m
    P = np.empty((3, n))  # the waypoints, by coordinate
    start = np.empty((3, n))  # the first leg starts at the current point, the second at P
    t0 = np.full(n, t_s)
    t_next = np.empty(n)
    t_goal = np.empty(n)
    f = np.empty((n, 2))
    hn = math.sqrt(heading[0] ** 2 + heading[1] ** 2 + heading[2] ** 2)
    for i in range(n):
        px = x_next
        # outside the unit box is clamped onto it, as in WaypointProblem.to_physical
        py = lo[0] + min(max(U[i, 0], 0.0), 1.0) * (hi[0] - lo[0])
        pz = lo[1] + min(max(U[i, 1], 0.0), 1.0) * (hi[1] - lo[1])
        P[0, i], P[1, i], P[2, i] = px, py, pz
        start[0, i], start[1, i], start[2, i] = current[0], current[1], current[2]
        sx, sy, sz = px - current[0], py - current[1], pz - current[2]
        leg1 = math.sqrt(sx * sx + sy * sy + sz * sz)
        gx, gy, gz = goal[0] - px, goal[1] - py, goal[2] - pz
        leg2 = math.sqrt(gx * gx + gy * gy + gz * gz)
        f[i, 0] = leg1 + leg2  # Eq. 1
        cos = 1.0
        if leg1 > 0.0 and hn > 0.0:
            cos = (sx * heading[0] + sy * heading[1] + sz * heading[2]) / (leg1 * hn)
        f[i, 1] = acos(min(max(cos, -1.0), 1.0))  # turning angle (libm's acos is per CPU)
        t_next[i] = t_s + leg1 / _leg_speed(sz, leg1, env_sine, env_speed)
        if check_goal_leg:
            t_goal[i] = t_next[i] + leg2 / _leg_speed(gz, leg2, env_sine, env_speed)
    gT = np.empty((cols, n))
    _leg_constraints(start, P, t0, t_next, c0, v, a, safe, mode, not full, gT, 0)
    if check_goal_leg:
        G = np.empty((3, n))
        for i in range(n):
            G[0, i], G[1, i], G[2, i] = goal[0], goal[1], goal[2]
        _leg_constraints(P, G, t_next, t_goal, c0, v, a, safe, mode, not full, gT, m)
    pen = np.zeros(n)
    violated = np.zeros(n, dtype=np.int64)  # positive g_j per candidate
    last = np.zeros(n)  # the last positive g_j
    for j in range(cols):  # obstacle by obstacle: each candidate's sum in the order of j
        for i in range(n):
            if gT[j, i] > 0.0:
                pen[i] += gT[j, i] * gT[j, i]
                violated[i] += 1
                last[i] = gT[j, i]
    phi = np.empty((n, 2))
    for i in range(n):
        phi[i, 0] = f[i, 0] + mu * pen[i]  # Eq. 15
        phi[i, 1] = f[i, 1] + mu * pen[i]
    if not full:  # np.maximum(g, 0).sum(axis=1), numpy's order of additions
        cv = np.empty(n)
        for i in range(n):
            # adding +0.0 changes no value, so a sum with at most one positive term is that
            # term: only two or more need numpy's order
            if violated[i] <= 1:
                cv[i] = last[i]
            else:
                cv[i] = _pairwise_sum(gT[:, i], 0, cols)
        return np.empty((0, 3)), t_next, f, np.empty((0, cols)), phi, cv
    return np.ascontiguousarray(P.T), t_next, f, np.ascontiguousarray(gT.T), phi, np.empty(0)


@njit(cache=True)
def evaluate_waypoints(U, lo, hi, x_next, current, heading, t_s, goal, c0, v, a, safe,
                       env_sine, env_speed, mu, mode, check_goal_leg):
    """Return (points (n,3), t_next (n,), f (n,2), g (n,c), phi (n,2)) for unit-box ``U``;
    leg speeds (km/s) come from the envelope ``env_speed`` over climb sines ``env_sine``."""
    P, t_next, f, g, phi, _ = _evaluate(U, lo, hi, x_next, current, heading, t_s, goal, c0, v,
                                        a, safe, env_sine, env_speed, mu, mode, check_goal_leg,
                                        True)
    return P, t_next, f, g, phi


@njit(cache=True)
def objectives(U, lo, hi, x_next, current, heading, t_s, goal, c0, v, a, safe, env_sine,
               env_speed, mu, mode, check_goal_leg):
    """What an optimizer sees of unit-box ``U``: phi (n, 2), the total violation (n,), the
    same bits as :func:`evaluate_waypoints`' phi and ``np.maximum(g, 0).sum(axis=1)``, and
    whether every one of them is finite (checked here, where it costs a pass over values in
    cache rather than numpy calls)."""
    _, _, _, _, phi, cv = _evaluate(U, lo, hi, x_next, current, heading, t_s, goal, c0, v,
                                    a, safe, env_sine, env_speed, mu, mode, check_goal_leg,
                                    False)
    total = 0.0  # a sum is finite exactly when every term is
    for i in range(cv.shape[0]):
        total += phi[i, 0] + phi[i, 1] + cv[i]
    return phi, cv, math.isfinite(total)
