"""Newton-Euler model of Eq. 25 with ZYX Euler kinematics, and the fixed-step integrators.

State X = [x, y, z, vx, vy, vz, phi, theta, psi, p, q, r] in SI, earth frame z up (z'' contains
-g), ZYX Euler angles, (p, q, r) body rates.  Rotor speeds W[0..3] are algebraic and held over a
step (zero-order hold): the paper has no motor lag.

The paper gives no relation between the Euler rates and (p, q, r).  ``zyx`` uses the full one,
    phi'   = p + (q sin(phi) + r cos(phi)) tan(theta)
    theta' = q cos(phi) - r sin(phi)
    psi'   = (q sin(phi) + r cos(phi)) / cos(theta),
``small_angle`` sets eta' = (p, q, r) as the Bouabdallah-style sources do.
"""

from __future__ import annotations

from planner import fpmath  # CPU-independent sin, cos, atan2... (libm's are per CPU)

from .jit import maybe_njit
from .mixer import forces_from_omega
from .params import (
    Q_G,
    Q_GYRO,
    Q_IX,
    Q_IY,
    Q_IZ,
    Q_JR,
    Q_K1_M,
    Q_K2_M,
    Q_K3_M,
    Q_K4,
    Q_K5,
    Q_K6,
    Q_M,
    Q_SMALL_ANGLE,
)

N_STATE = 12
RK4, RK2, EULER = range(3)  # the codes of params.INTEGRATORS


@maybe_njit
def deriv(X, W, P, out):
    """Eq. 25 (+ Eq. 26 for the inputs, + kinematics): writes dX/dt into ``out``."""
    u1, u2, u3, u4 = forces_from_omega(W, P)
    wr = (W[0] - W[1] + W[2] - W[3]) * P[Q_GYRO]  # residual rotor speed omega_r
    _deriv(X, u1, u2, u3, u4, wr, P, out)


@maybe_njit(inline="always")
def _deriv(X, u1, u2, u3, u4, wr, P, out):
    """:func:`deriv` with the rotor forces and omega_r given: W is held over a step, so the
    integrators compute them once per step rather than once per stage."""
    _deriv_trig(X, attitude_trig(X), u1, u2, u3, u4, wr, P, out)


@maybe_njit(inline="always")
def attitude_trig(X):
    """(sin, cos) of phi, theta and psi (X[6:9]) as one tuple of six: the first stage of a
    step needs them, and the kernel computes them once for the controller, the tilt metric
    and that stage."""
    sp, cp = fpmath.sincos_inline(X[6])
    st, ct = fpmath.sincos_inline(X[7])
    ss, cs = fpmath.sincos_inline(X[8])
    return sp, cp, st, ct, ss, cs


@maybe_njit(inline="always")
def _deriv_trig(X, trig, u1, u2, u3, u4, wr, P, out):
    """:func:`_deriv` with ``trig``, the :func:`attitude_trig` of X, given."""
    m, g = P[Q_M], P[Q_G]
    ix, iy, iz, jr = P[Q_IX], P[Q_IY], P[Q_IZ], P[Q_JR]
    p, q, r = X[9], X[10], X[11]
    sf, cf, st, ct, sp, cp = trig
    out[0] = X[3]
    out[1] = X[4]
    out[2] = X[5]
    # third column of R = Rz(psi) Ry(theta) Rx(phi) times the collective thrust
    out[3] = (cf * cp * st + sf * sp) * u1 / m - P[Q_K1_M] * X[3]  # K1_M: kappa_1 / m
    out[4] = (cf * sp * st - sf * cp) * u1 / m - P[Q_K2_M] * X[4]
    out[5] = cf * ct * u1 / m - g - P[Q_K3_M] * X[5]
    _euler_rates(P, sf, cf, st, ct, p, q, r, out)
    out[9] = ((iy - iz) * q * r - jr * wr * q - P[Q_K4] * p + u2) / ix
    out[10] = ((iz - ix) * p * r + jr * wr * p - P[Q_K5] * q + u3) / iy
    out[11] = ((ix - iy) * p * q - P[Q_K6] * r + u4) / iz


@maybe_njit(inline="always")
def _euler_rates(P, sf, cf, st, ct, p, q, r, out):
    """The Euler-angle rates ``out[6:9]`` of the body rates (p, q, r) at the roll and pitch
    whose sines and cosines are given (``zyx``), or (p, q, r) themselves (``small_angle``)."""
    if P[Q_SMALL_ANGLE] > 0.5:
        out[6] = p
        out[7] = q
        out[8] = r
    else:
        # keep 1/cos(theta) finite at the +-90 deg singularity; a flight there is diverging
        # anyway and the kernel stops it, but the step must not produce inf first
        if abs(ct) < 1e-9:
            ct = 1e-9 if ct >= 0.0 else -1e-9
        qr = q * sf + r * cf
        out[6] = p + qr * st / ct
        out[7] = q * cf - r * sf
        out[8] = qr / ct


@maybe_njit(inline="always")
def rk4_step(X, W, P, dt, work):
    """Advance X in place by one classic RK4 step of ``dt`` with W held; ``work`` is (5, 12)."""
    _rk4(X, W, P, dt, work, attitude_trig(X))


@maybe_njit(inline="always")
def _rk4(X, W, P, dt, work, trig):
    """:func:`rk4_step` with the :func:`attitude_trig` of X given."""
    k1, k2, k3, k4, tmp = work[0], work[1], work[2], work[3], work[4]
    n = X.shape[0]
    u1, u2, u3, u4 = forces_from_omega(W, P)
    wr = (W[0] - W[1] + W[2] - W[3]) * P[Q_GYRO]
    _deriv_trig(X, trig, u1, u2, u3, u4, wr, P, k1)
    for i in range(n):
        tmp[i] = X[i] + 0.5 * dt * k1[i]
    _deriv(tmp, u1, u2, u3, u4, wr, P, k2)
    for i in range(n):
        tmp[i] = X[i] + 0.5 * dt * k2[i]
    _deriv(tmp, u1, u2, u3, u4, wr, P, k3)
    for i in range(n):
        tmp[i] = X[i] + dt * k3[i]
    _deriv(tmp, u1, u2, u3, u4, wr, P, k4)
    h6 = dt / 6.0
    for i in range(n):
        X[i] += h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@maybe_njit(inline="always")
def _rk2(X, W, P, dt, work, trig):
    """Advance X in place by one explicit midpoint step (second order, two stages); ``trig``
    is the :func:`attitude_trig` of X."""
    k, tmp = work[0], work[4]
    n = X.shape[0]
    u1, u2, u3, u4 = forces_from_omega(W, P)
    wr = (W[0] - W[1] + W[2] - W[3]) * P[Q_GYRO]
    _deriv_trig(X, trig, u1, u2, u3, u4, wr, P, k)
    for i in range(n):
        tmp[i] = X[i] + 0.5 * dt * k[i]
    _deriv(tmp, u1, u2, u3, u4, wr, P, k)
    for i in range(n):
        X[i] += dt * k[i]


@maybe_njit(inline="always")
def _euler(X, W, P, dt, work, trig):
    """Advance X in place by one semi-implicit (symplectic) Euler step, first order and one
    evaluation of Eq. 25: the velocities and body rates first, then the positions and the
    angles with the new ones; ``trig`` is the :func:`attitude_trig` of X."""
    k = work[0]
    u1, u2, u3, u4 = forces_from_omega(W, P)
    wr = (W[0] - W[1] + W[2] - W[3]) * P[Q_GYRO]
    _deriv_trig(X, trig, u1, u2, u3, u4, wr, P, k)
    for i in (3, 4, 5, 9, 10, 11):
        X[i] += dt * k[i]
    sp, cp = fpmath.sincos(X[6])
    st, ct = fpmath.sincos(X[7])
    _euler_rates(P, sp, cp, st, ct, X[9], X[10], X[11], k)
    for i in range(3):
        X[i] += dt * X[3 + i]
        X[6 + i] += dt * k[6 + i]


@maybe_njit(inline="always")
def integrate(scheme, X, W, P, dt, work, trig):
    """One step of the integrator ``scheme`` (RK4, RK2 or EULER); ``trig`` is the
    :func:`attitude_trig` of X."""
    if scheme == RK4:
        _rk4(X, W, P, dt, work, trig)
    elif scheme == RK2:
        _rk2(X, W, P, dt, work, trig)
    else:
        _euler(X, W, P, dt, work, trig)
