"""Eq. 30-31 of the paper exactly as printed: what the atan2 form of
``dynamics.control.desired_attitude`` is checked against (docs/dynamics.md section 2)."""

import math


def desired_attitude_literal(ux, uy, psi):
    """Eqs. 30-31 exactly as printed (the oracle of control.desired_attitude); (ux, uy) from a
    unit vector.

    The radicand is 1 - (ux sin psi - uy cos psi)^2 = cos^2(phi_d); it is clamped at a tiny
    positive value and the arcsin argument to [-1, 1] so rounding cannot make NaN.
    """
    sp, cp = math.sin(psi), math.cos(psi)
    rad = 1.0 - ux * ux * sp * sp + 2.0 * ux * uy * cp * sp + uy * uy * sp * sp - uy * uy
    den = math.sqrt(max(rad, 1e-300))
    phi_d = math.atan((ux * sp - uy * cp) / den)
    s = (ux * cp + uy * sp) / den
    theta_d = math.asin(min(max(s, -1.0), 1.0))
    return phi_d, theta_d
