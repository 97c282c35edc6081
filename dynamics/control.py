"""Cascade PID of Eqs. 27-31: position loop, desired attitude, attitude loop.

All functions take and return plain floats or write into small arrays, so that numba compiles
them and the same source runs as Python.  Gains come from ``Gains.as_array()`` (``G_*``).
"""

from __future__ import annotations

import math

from planner import fpmath  # CPU-independent sin, cos, atan2... (libm's are per CPU)

from .jit import maybe_njit
from .params import (
    G_ATT_INT_CLAMP,
    G_FZ_MIN,
    G_INT_CLAMP,
    G_KD_ATT,
    G_KD_XY,
    G_KD_YAW,
    G_KD_Z,
    G_KI_ATT,
    G_KI_XY,
    G_KI_YAW,
    G_KI_Z,
    G_KP_ATT,
    G_KP_KD_ATT,
    G_KP_KD_XY,
    G_KP_KD_YAW,
    G_KP_KD_Z,
    G_KP_YAW,
    G_RATE_LIMITED,
    G_RATE_MAX,
    G_TAN_TILT_MAX,
    G_THRUST_FRAC,
    Q_B,
    Q_G,
    Q_IX,
    Q_IY,
    Q_IZ,
    Q_K1_M,
    Q_K2_M,
    Q_K3_M,
    Q_M,
    Q_WMAX,
)

FF_NONE, FF_REFERENCE, FF_SETPOINT = 0, 1, 2


@maybe_njit(inline="always")
def position_loop(X, ref, integ, G, P, vmax, ff_mode, freeze, dt):
    """Eq. 27 on x, y, z in the P -> clipped V -> PI-D form; returns (ax, ay, az, clipped).

    ``ref`` holds the reference position, velocity and acceleration (9 values).  The velocity
    setpoint is v_sp = v_ref + (Kp/Kd) e, so Kd (v_sp - v) + Ki int(e) is exactly
    Kp e + Ki int(e) + Kd de/dt with de/dt = v_ref - v: D acts on the measured velocity, never on
    a differenced error (no derivative kick at waypoint steps).  |v_sp| <= vmax; the integrator
    is frozen while the setpoint clips or ``freeze`` (the thrust was limited last tick) is set,
    and clamped, because waypoint steps are hundreds of metres (windup).
    Feed-forward: FF_REFERENCE adds a_ref + kappa/m v_ref, FF_SETPOINT adds kappa/m v_sp (the
    waypoint_step mode, where the reference has no velocity).
    """
    ex, ey, ez = ref[0] - X[0], ref[1] - X[1], ref[2] - X[2]
    kdx, kdz = G[G_KD_XY], G[G_KD_Z]
    vsx = ref[3] + G[G_KP_KD_XY] * ex  # Kp / Kd e
    vsy = ref[4] + G[G_KP_KD_XY] * ey
    vsz = ref[5] + G[G_KP_KD_Z] * ez
    vn2 = vsx * vsx + vsy * vsy + vsz * vsz
    # |v_sp| itself only near or beyond the clip: a square 1e-9 below vmax^2 has a root below
    # vmax whatever the rounding (the same test as comparing the root)
    clipped = vn2 > vmax * vmax * (1.0 - 1e-9) and math.sqrt(vn2) > vmax
    if clipped:
        k = vmax / math.sqrt(vn2)
        vsx *= k
        vsy *= k
        vsz *= k
    if not clipped and not freeze:
        c = G[G_INT_CLAMP]
        integ[0] = min(max(integ[0] + ex * dt, -c), c)
        integ[1] = min(max(integ[1] + ey * dt, -c), c)
        integ[2] = min(max(integ[2] + ez * dt, -c), c)
    ax = kdx * (vsx - X[3]) + G[G_KI_XY] * integ[0]
    ay = kdx * (vsy - X[4]) + G[G_KI_XY] * integ[1]
    az = kdz * (vsz - X[5]) + G[G_KI_Z] * integ[2]
    if ff_mode == FF_REFERENCE:
        ax += ref[6] + P[Q_K1_M] * ref[3]  # kappa / m v_ref
        ay += ref[7] + P[Q_K2_M] * ref[4]
        az += ref[8] + P[Q_K3_M] * ref[5]
    elif ff_mode == FF_SETPOINT:
        ax += P[Q_K1_M] * vsx
        ay += P[Q_K2_M] * vsy
        az += P[Q_K3_M] * vsz
    return ax, ay, az, clipped


@maybe_njit(inline="always")
def thrust_vector(ax, ay, az, G, P):
    """Desired force F = m (a + g e_z) within the limits; returns (fx, fy, fz, u1, limited).

    Vertical first: F_z >= fz_min m g (rotors cannot pull down), then the horizontal part is
    shortened to the tilt limit, then |F| <= thrust_frac 4 b w_max^2 again by shortening the
    horizontal part, so altitude is the last thing given up.
    """
    m, g = P[Q_M], P[Q_G]
    fx, fy, fz = m * ax, m * ay, m * (az + g)
    limited = False
    fz_min = G[G_FZ_MIN] * m * g
    if fz < fz_min:
        fz = fz_min
        limited = True
    u1_max = G[G_THRUST_FRAC] * 4.0 * P[Q_B] * P[Q_WMAX] * P[Q_WMAX]
    if fz > u1_max:
        fz = u1_max
        limited = True
    fh2 = fx * fx + fy * fy
    tilt_cap = fz * G[G_TAN_TILT_MAX]
    total_cap2 = max(u1_max * u1_max - fz * fz, 0.0)
    # the roots only when a limit may bind: below both squares (the tilt's by 1e-9, far above
    # the rounding of its square; the root is monotone) the horizontal part is within both
    within = tilt_cap >= 0.0 and fh2 <= tilt_cap * tilt_cap * (1.0 - 1e-9) and fh2 <= total_cap2
    if not within:
        fh = math.sqrt(fh2)
        fh_max = min(tilt_cap, math.sqrt(total_cap2))
        if fh > fh_max:
            k = fh_max / fh
            fx *= k
            fy *= k
            limited = True
    u1 = math.sqrt(fx * fx + fy * fy + fz * fz)
    return fx, fy, fz, u1, limited


@maybe_njit(inline="always")
def desired_attitude(fx, fy, fz, psi):
    """Eqs. 28-31 in the atan2 form: the roll and pitch that point body z along F at yaw psi.

    With u = F/|F| (Eqs. 28-29 are the x and y components of the unit body z axis), the square
    root of Eqs. 30-31 is cos(phi_d), so
        phi_d   = atan2(ux sin psi - uy cos psi, sqrt((ux cos psi + uy sin psi)^2 + uz^2))
        theta_d = atan2(ux cos psi + uy sin psi, uz),
    free of the square root of a possibly negative number and of the division by cos(phi_d).
    """
    sp, cp = fpmath.sincos(psi)
    return desired_attitude_sc(fx, fy, fz, sp, cp)


@maybe_njit(inline="always")
def desired_attitude_sc(fx, fy, fz, sp, cp):
    """:func:`desired_attitude` with the sine ``sp`` and cosine ``cp`` of psi given."""
    n = math.sqrt(fx * fx + fy * fy + fz * fz)
    if n <= 0.0:
        return 0.0, 0.0
    ux, uy, uz = fx / n, fy / n, fz / n
    a = ux * sp - uy * cp
    b = ux * cp + uy * sp
    return (fpmath.atan2_inline(a, math.sqrt(b * b + uz * uz)),
            fpmath.atan2_inline(b, uz))


@maybe_njit(inline="always")
def wrap_angle(a):
    """Angle in [-pi, pi): used on the yaw *error* only (phi, theta, psi are never wrapped)."""
    return a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))


@maybe_njit(inline="always")
def _axis(e, rate, kp, ki, kd, kp_kd, integ, rate_max, limited):
    """One attitude axis of Eq. 27 as an angular acceleration, D on the measured body rate;
    ``kp_kd`` is kp / kd."""
    if limited:
        # angle P -> rate setpoint clipped to +-rate_max -> rate P (PX4-style); equal to the
        # plain PD while the clip is inactive, but a 60-deg setpoint jump cannot spin it up
        rsp = min(max(kp_kd * e, -rate_max), rate_max)
        return kd * (rsp - rate) + ki * integ
    return kp * e - kd * rate + ki * integ


@maybe_njit(inline="always")
def attitude_loop(phi_d, theta_d, psi_d, X, aint, G, P, dt):
    """Inner loop of Eq. 27 on (phi, theta, psi): returns the torques (u2, u3, u4)."""
    e_phi = phi_d - X[6]
    e_theta = theta_d - X[7]
    e_psi = wrap_angle(psi_d - X[8])
    c = G[G_ATT_INT_CLAMP]
    if G[G_KI_ATT] != 0.0:
        aint[0] = min(max(aint[0] + e_phi * dt, -c), c)
        aint[1] = min(max(aint[1] + e_theta * dt, -c), c)
    if G[G_KI_YAW] != 0.0:
        aint[2] = min(max(aint[2] + e_psi * dt, -c), c)
    lim = G[G_RATE_LIMITED] > 0.5
    rmax = G[G_RATE_MAX]
    kp, ki, kd, kp_kd = G[G_KP_ATT], G[G_KI_ATT], G[G_KD_ATT], G[G_KP_KD_ATT]
    alpha_p = _axis(e_phi, X[9], kp, ki, kd, kp_kd, aint[0], rmax, lim)
    alpha_q = _axis(e_theta, X[10], kp, ki, kd, kp_kd, aint[1], rmax, lim)
    alpha_r = _axis(e_psi, X[11], G[G_KP_YAW], G[G_KI_YAW], G[G_KD_YAW], G[G_KP_KD_YAW],
                    aint[2], rmax, lim)
    return P[Q_IX] * alpha_p, P[Q_IY] * alpha_q, P[Q_IZ] * alpha_r
