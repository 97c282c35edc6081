"""Compiled closest approach to an accelerating sphere over one segment (Eq. 7-13, swept mode).

The drone flies ``w_i -> w_{i+1}`` uniformly over ``[t_i, t_{i+1}]``; the sphere moves as
``c0 + v t + a t^2 / 2``.  Relative to the sphere the drone is at ``r(s) = r0 + w s + q s^2``
for ``s`` in ``[0, 1]`` (docs/design.md section 2), and the squared distance ``D(s) = |r(s)|^2``
is a quartic whose minimum over ``[0, 1]`` lies at an end point or at a root of

    D'(s) / 2 = h(s) = 2 qq s^3 + 3 wq s^2 + (ww + 2 r0q) s + rw.

The cubic ``h`` is monotone between the roots of its derivative (a quadratic, solved in closed
form), so ``[0, 1]`` splits into at most three pieces on each of which ``h`` has at most one
root; a piece where ``h`` rises through zero holds a local minimum of ``D``, found by Newton's
method kept inside the piece's bracket (bisection when a step would leave it).  ``D`` is then
evaluated from the vectors at the end points, the pieces' ends and those roots.  Exact to root
precision, like the companion-matrix path of :func:`planner.collision.closest_approach` that
``tests/test_swept_kernel.py`` checks it against (and both against dense sampling).
"""

from __future__ import annotations

import math

from numba import njit

# Newton steps per root at most; the bracket halves at least every other step, so 200 reach
# the spacing of doubles on [0, 1] from any start.
MAX_STEPS = 200


@njit(cache=True, error_model="numpy")
def _dist2(r0x, r0y, r0z, wx, wy, wz, qx, qy, qz, s):
    """``|r0 + w s + q s^2|^2``, from the vectors (not the quartic's coefficients, which
    cancel near the minimum)."""
    dx = r0x + s * (wx + s * qx)
    dy = r0y + s * (wy + s * qy)
    dz = r0z + s * (wz + s * qz)
    return dx * dx + dy * dy + dz * dz


@njit(cache=True, error_model="numpy")
def _rising_root(c3, c2, c1, c0, lo, hi):
    """The root of ``h = ((c3 s + c2) s + c1) s + c0`` in ``(lo, hi)``, where ``h`` rises and
    ``h(lo) < 0 < h(hi)``."""
    s = 0.5 * (lo + hi)
    for _ in range(MAX_STEPS):
        h = ((c3 * s + c2) * s + c1) * s + c0
        if h == 0.0:
            return s
        if h < 0.0:
            lo = s
        else:
            hi = s
        dh = (3.0 * c3 * s + 2.0 * c2) * s + c1
        nxt = s - h / dh if dh > 0.0 else 0.5 * (lo + hi)
        if not lo < nxt < hi:  # (also catches a NaN step)
            nxt = 0.5 * (lo + hi)
        if nxt == s:
            return s
        s = nxt
    return s


@njit(cache=True, error_model="numpy")
def min_dist2_accelerating(r0x, r0y, r0z, wx, wy, wz, qx, qy, qz):
    """Squared minimum of ``|r0 + w s + q s^2|`` over ``s`` in ``[0, 1]``."""
    qq = qx * qx + qy * qy + qz * qz
    ww = wx * wx + wy * wy + wz * wz
    rw = r0x * wx + r0y * wy + r0z * wz
    if not qq > 0.0:  # no curvature left (a zero-length interval): the linear minimiser
        s = min(max(-rw / ww, 0.0), 1.0) if ww > 0.0 else 0.0
        return _dist2(r0x, r0y, r0z, wx, wy, wz, qx, qy, qz, s)
    c3 = 2.0 * qq
    c2 = 3.0 * (wx * qx + wy * qy + wz * qz)
    c1 = ww + 2.0 * (r0x * qx + r0y * qy + r0z * qz)
    c0 = rw
    # the pieces [0, e1], [e1, e2], [e2, 1]: e1 <= e2 are the roots of h' = 3 c3 s^2 + 2 c2 s
    # + c1 inside (0, 1), else 0 and 1 (an empty piece holds no root)
    e1, e2 = 0.0, 1.0
    a2, b2 = 3.0 * c3, 2.0 * c2
    disc = b2 * b2 - 4.0 * a2 * c1
    if disc > 0.0:
        big = -0.5 * (b2 + math.copysign(math.sqrt(disc), b2))  # no cancellation
        x1, x2 = min(big / a2, c1 / big), max(big / a2, c1 / big)
        if 0.0 < x1 < 1.0:
            e1 = x1
        if 0.0 < x2 < 1.0:
            e2 = x2
    h0 = c0
    h1 = ((c3 * e1 + c2) * e1 + c1) * e1 + c0
    h2 = ((c3 * e2 + c2) * e2 + c1) * e2 + c0
    h3 = c3 + c2 + c1 + c0
    # the pieces' ends too: a root that rounding puts a hair past one is not lost
    best = min(min(_dist2(r0x, r0y, r0z, wx, wy, wz, qx, qy, qz, 0.0),
                   _dist2(r0x, r0y, r0z, wx, wy, wz, qx, qy, qz, 1.0)),
               min(_dist2(r0x, r0y, r0z, wx, wy, wz, qx, qy, qz, e1),
                   _dist2(r0x, r0y, r0z, wx, wy, wz, qx, qy, qz, e2)))
    for lo, hi, h_lo, h_hi in ((0.0, e1, h0, h1), (e1, e2, h1, h2), (e2, 1.0, h2, h3)):
        if h_lo <= 0.0 <= h_hi:  # h rises through zero here (or touches it at an end)
            s = lo if h_lo == 0.0 else hi if h_hi == 0.0 else _rising_root(c3, c2, c1, c0,
                                                                          lo, hi)
            best = min(best, _dist2(r0x, r0y, r0z, wx, wy, wz, qx, qy, qz, s))
    return best
