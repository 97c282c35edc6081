"""The compiled closest approach to an accelerating sphere against dense sampling, the numpy
companion-matrix path and curves whose minima are known in closed form."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar
from test_collision import oracle, random_case

from planner.collision import closest_approach
from planner.kernel import _segment_min_dist2
from planner.swept_kernel import min_dist2_accelerating


def sampled_min2(r0, w, q, samples=20001):
    """min over [0, 1] of |r0 + w s + q s^2|^2: the best of a dense sampling, refined by a
    bounded scalar search around it (an independent oracle: no polynomial, no roots)."""
    s = np.linspace(0.0, 1.0, samples)
    r = r0 + np.outer(s, w) + np.outer(s * s, q)
    d2 = np.einsum("ij,ij->i", r, r)
    k = int(np.argmin(d2))
    lo, hi = s[max(k - 1, 0)], s[min(k + 1, samples - 1)]
    refined = minimize_scalar(lambda x: float(np.sum((r0 + w * x + q * x * x) ** 2)),
                              bounds=(lo, hi), method="bounded", options={"xatol": 1e-14}).fun
    return min(d2[k], refined)


def vec(scale):
    return st.tuples(*[st.floats(-1.0, 1.0) for _ in range(3)]).map(
        lambda t: np.array(t) * scale)


@settings(max_examples=300, deadline=None)
@given(st.floats(-3, 1), st.floats(-3, 1), st.floats(-3, 1), st.data())
def test_kernel_is_the_sampled_minimum(log_r, log_w, log_q, data):
    """Exact to root precision: never above the oracle (which samples the same curve), never
    below it by more than rounding, over curvatures from negligible to dominant."""
    r0, w, q = (data.draw(vec(10.0 ** e)) for e in (log_r, log_w, log_q))
    got, ref = min_dist2_accelerating(*r0, *w, *q), sampled_min2(r0, w, q)
    scale = (np.abs(r0).sum() + np.abs(w).sum() + np.abs(q).sum()) ** 2
    assert got <= ref + 1e-13 * scale
    assert got >= ref - 1e-9 * ref - 1e-13 * scale


def test_two_minima_of_a_parabola():
    """r(s) traces y = x^2 - c from x = -1 to 1 about the origin: for c > 1/2 the distance has
    two minima at x^2 = c - 1/2, of squared distance c - 1/4, and a local maximum between."""
    for c, z in ((1.0, 0.0), (0.8, 0.3), (0.6, -0.1)):
        r0, w, q = np.array([-1.0, 1.0 - c, z]), np.array([2.0, -4.0, 0.0]), np.array([0, 4.0, 0])
        assert np.isclose(min_dist2_accelerating(*r0, *w, *q), c - 0.25 + z * z,
                          rtol=1e-14, atol=0)
        # skewed: the curve starts further along, so only the second minimum is inside
        r0s = r0 + w * 0.5 + q * 0.25
        ws = (w + 2 * q * 0.5) * 0.5
        qs = q * 0.25
        assert np.isclose(min_dist2_accelerating(*r0s, *ws, *qs), c - 0.25 + z * z,
                          rtol=1e-14, atol=0)


def test_end_points_and_the_linear_limit():
    # moving away from the start, curving further away: the start is the minimum
    assert min_dist2_accelerating(1.0, 0, 0, 1.0, 0, 0, 0.5, 0, 0) == 1.0
    # approaching all the way: the end
    assert np.isclose(min_dist2_accelerating(3.0, 0, 0, -1.0, 0, 0, -0.5, 0, 0), 1.5**2)
    # no curvature: the linear minimiser, the uniform kernel's bits
    rng = np.random.default_rng(4)
    for _ in range(50):
        r0, w = rng.normal(size=3), rng.normal(size=3)
        assert min_dist2_accelerating(*r0, *w, 0.0, 0.0, 0.0) == _segment_min_dist2(*r0, *w)
        tiny = min_dist2_accelerating(*r0, *w, 1e-200, 0.0, -1e-200)
        assert np.isclose(tiny, _segment_min_dist2(*r0, *w), rtol=1e-14, atol=1e-300)


def relative_motion(p0, p1, t0, t1, c0, v, a):
    """r0, w, q of docs/design.md section 2 for one obstacle."""
    dt = t1 - t0
    r0 = p0 - (c0 + v * t0 + 0.5 * a * t0**2)
    return r0, (p1 - p0) - (v + a * t0) * dt, -0.5 * a * dt**2


def test_kernel_matches_the_numpy_path_and_the_oracle():
    """On planning-sized segments (test_collision's cases, and ten times their acceleration):
    the compiled quartic, the numpy companion-matrix path and time-domain dense sampling."""
    rng = np.random.default_rng(12)
    for boost in (1.0, 10.0):
        for _ in range(30):
            p0, p1, t0, t1, c0, v, a = random_case(rng, accel=True)
            a = a * boost
            numpy_d = closest_approach(p0, p1[None], t0, t1, c0, v, a)[0]
            for j in range(len(c0)):
                d = np.sqrt(min_dist2_accelerating(*np.concatenate(
                    relative_motion(p0, p1, t0, t1, c0[j], v[j], a[j]))))
                assert abs(d - numpy_d[j]) < 1e-9
                ref = oracle(p0, p1, t0, t1, c0[j], v[j], a[j])
                assert d <= ref + 1e-9 and d > ref - 1e-8
