"""The mixer of Eq. 26 and its inverse with priority saturation.

"+" configuration: motors 1 and 3 lie on the x-axis and make pitch, u3 = l b (w3^2 - w1^2);
motors 2 and 4 lie on the y-axis and make roll, u2 = l b (w4^2 - w2^2); yaw is the rotor drag
imbalance u4 = d (w1^2 - w2^2 + w3^2 - w4^2).

Yaw authority is tiny (d/b ~ 0.011), so a naive per-motor clip of w^2 zeroes a motor pair, loses
the yaw balance and flips the vehicle (docs/dynamics.md section 3.3).  The inverse therefore
saturates by priority: roll/pitch first, then collective thrust, then yaw, then a final clip.
"""

from __future__ import annotations

import math

from .jit import maybe_njit
from .params import Q_B, Q_D, Q_L, Q_WMAX, Q_WMIN


@maybe_njit(inline="always")
def forces_from_omega(W, P):
    """Eq. 26: rotor speeds W[0..3] (rad/s) -> (u1, u2, u3, u4) in N and N m."""
    b, d, lb = P[Q_B], P[Q_D], P[Q_L] * P[Q_B]
    s1, s2, s3, s4 = W[0] * W[0], W[1] * W[1], W[2] * W[2], W[3] * W[3]
    return b * (s1 + s2 + s3 + s4), lb * (s4 - s2), lb * (s3 - s1), d * (s1 - s2 + s3 - s4)


@maybe_njit(inline="always")
def omega_from_forces(u1, u2, u3, u4, P, W):
    """Inverse of Eq. 26 with priority saturation; writes W[0..3] and returns 1 if it saturated.

    Unsaturated this is the exact inverse
        w1^2 = u1/(4b) - u3/(2lb) + u4/(4d)     w3^2 = u1/(4b) + u3/(2lb) + u4/(4d)
        w2^2 = u1/(4b) - u2/(2lb) - u4/(4d)     w4^2 = u1/(4b) + u2/(2lb) - u4/(4d).
    When that does not fit in [w_min^2, w_max^2]: (1) the roll/pitch differentials are scaled
    together (keeping the torque's direction) to fit the span; (2) the collective is shifted so
    they fit, so thrust yields before attitude; (3) yaw gets whatever headroom is left; (4) clip.
    """
    b, d, lb = P[Q_B], P[Q_D], P[Q_L] * P[Q_B]
    lo, hi = P[Q_WMIN] * P[Q_WMIN], P[Q_WMAX] * P[Q_WMAX]
    span = hi - lo
    s = u1 / (4.0 * b)  # collective w^2 per motor
    a2 = u2 / (2.0 * lb)  # roll half-differential: w4^2 = s + a2, w2^2 = s - a2
    a3 = u3 / (2.0 * lb)  # pitch half-differential: w3^2 = s + a3, w1^2 = s - a3
    y = u4 / (4.0 * d)  # yaw: +y on motors 1, 3 and -y on 2, 4
    w1s = s - a3 + y
    w2s = s - a2 - y
    w3s = s + a3 + y
    w4s = s + a2 - y
    if (lo <= min(min(w1s, w2s), min(w3s, w4s))) and (max(max(w1s, w2s), max(w3s, w4s)) <= hi):
        # the exact inverse fits: nothing to give up (yaw may be what keeps a motor in range,
        # which the priority steps below would not see)
        W[0] = math.sqrt(w1s)
        W[1] = math.sqrt(w2s)
        W[2] = math.sqrt(w3s)
        W[3] = math.sqrt(w4s)
        return 0
    # (1) roll/pitch must fit the span on their own
    need = 2.0 * max(abs(a2), abs(a3))
    if need > span:
        k = span / need
        a2 *= k
        a3 *= k
    m2, m3 = abs(a2), abs(a3)
    mrp = max(m2, m3)
    # (2) collective within [lo + mrp, hi - mrp]
    s = min(max(s, lo + mrp), hi - mrp)
    # (3) yaw headroom: motors 1, 3 hold s -+ a3 + y, motors 2, 4 hold s -+ a2 - y
    ylo = max(lo - (s - m3), (s + m2) - hi)
    yhi = min(hi - (s + m3), (s - m2) - lo)
    y = min(max(y, ylo), yhi)
    w1s = s - a3 + y
    w2s = s - a2 - y
    w3s = s + a3 + y
    w4s = s + a2 - y
    # (4) final clip only guards rounding; by construction every w^2 is inside the span
    W[0] = math.sqrt(min(max(w1s, lo), hi))
    W[1] = math.sqrt(min(max(w2s, lo), hi))
    W[2] = math.sqrt(min(max(w3s, lo), hi))
    W[3] = math.sqrt(min(max(w4s, lo), hi))
    return 1
