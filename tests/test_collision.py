"""Collision modes against a brute-force dense-sampling oracle (and the Eq. 13 identity)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from planner.collision import closest_approach, paper_discriminant, polyline_clearance


def segment_distance(p0, p1, centers_km):
    """Distance (km) from fixed centres (m, 3) to segments ``p0 -> p1`` (n, m): the frozen
    mode of closest_approach with the spheres at rest (a test-only helper, moved here)."""
    zero = np.zeros_like(np.asarray(centers_km, dtype=np.float64))
    return closest_approach(p0, p1, 0.0, 0.0, centers_km, zero, frozen=True)


def oracle(p0, p1, t0, t1, c0, v, a, frozen=False, samples=20001):
    """Dense sampling of the whole segment, then a bounded local refinement of the best sample."""
    p0, p1, c0, v, a = map(np.asarray, (p0, p1, c0, v, a))

    def dist(s):
        t = t0 + s * (t1 - t0)
        tc = t0 if frozen else t
        c = c0 + v * tc + 0.5 * a * tc**2
        return np.linalg.norm(p0 + s * (p1 - p0) - c)

    s = np.linspace(0.0, 1.0, samples)
    t = t0 + s * (t1 - t0)
    tc = np.full_like(t, t0) if frozen else t
    c = c0 + np.outer(tc, v) + 0.5 * np.outer(tc**2, a)
    d = np.linalg.norm(p0 + np.outer(s, p1 - p0) - c, axis=1)
    k = int(np.argmin(d))
    lo, hi = s[max(k - 1, 0)], s[min(k + 1, samples - 1)]
    ref = minimize_scalar(dist, bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-13}).fun if hi > lo else d[k]
    return min(d[k], ref, d[0], d[-1])


def random_case(rng, accel):
    p0 = rng.uniform(-3, 3, 3)
    p1 = p0 + rng.uniform(-2, 2, 3)
    c0 = rng.uniform(-3, 3, (4, 3))
    v = rng.uniform(-0.02, 0.02, (4, 3))
    a = rng.uniform(-1e-4, 1e-4, (4, 3)) if accel else np.zeros((4, 3))
    t0 = rng.uniform(0, 200)
    t1 = t0 + rng.uniform(1, 300)
    return p0, p1, t0, t1, c0, v, a


def test_swept_matches_oracle_without_acceleration():
    rng = np.random.default_rng(1)
    for _ in range(40):
        p0, p1, t0, t1, c0, v, a = random_case(rng, accel=False)
        d = closest_approach(p0, p1[None], t0, t1, c0, v, a)[0]
        ref = [oracle(p0, p1, t0, t1, c0[j], v[j], a[j]) for j in range(4)]
        assert np.allclose(d, ref, atol=1e-9, rtol=0)


def test_swept_matches_oracle_with_acceleration():
    rng = np.random.default_rng(2)
    for _ in range(40):
        p0, p1, t0, t1, c0, v, a = random_case(rng, accel=True)
        d = closest_approach(p0, p1[None], t0, t1, c0, v, a)[0]
        ref = [oracle(p0, p1, t0, t1, c0[j], v[j], a[j]) for j in range(4)]
        # exact: never above the oracle (it is a sample of the same curve), never far below
        assert np.all(d <= np.array(ref) + 1e-9)
        assert np.allclose(d, ref, atol=1e-8, rtol=0)


def test_segment_mode_freezes_the_obstacle_at_t0():
    rng = np.random.default_rng(3)
    for _ in range(30):
        p0, p1, t0, t1, c0, v, a = random_case(rng, accel=False)
        d = closest_approach(p0, p1[None], t0, t1, c0, v, a, frozen=True)[0]
        ref = [oracle(p0, p1, t0, t1, c0[j], v[j], a[j], frozen=True) for j in range(4)]
        assert np.allclose(d, ref, atol=1e-9, rtol=0)
        c_t0 = c0 + v * t0
        assert np.allclose(segment_distance(p0, p1[None], c_t0)[0], d, atol=1e-12)


def test_end_point_and_tangent_cases():
    # closest point beyond the end: the distance is to the end point
    d = segment_distance([0, 0, 0], np.array([[1.0, 0, 0]]), np.array([[3.0, 1.0, 0]]))
    assert d[0, 0] == np.hypot(2.0, 1.0)
    # before the start
    d = segment_distance([0, 0, 0], np.array([[1.0, 0, 0]]), np.array([[-2.0, 0, 0]]))
    assert d[0, 0] == 2.0
    # tangent: the segment passes at exactly the radius through its middle
    d = segment_distance([-1, 1.25, 0], np.array([[1.0, 1.25, 0]]), np.array([[0.0, 0, 0]]))
    assert abs(d[0, 0] - 1.25) < 1e-15
    # a moving sphere that the drone meets head-on at the middle of the leg
    d = closest_approach([0, 0, 0], np.array([[1.0, 0, 0]]), 0.0, 100.0,
                         np.array([[2.0, 0, 0]]), np.array([[-0.015, 0, 0]]))
    assert d[0, 0] < 1e-12
    # a zero-length leg (hover) against a passing sphere
    d = closest_approach([0, 0, 0], np.array([[0.0, 0, 0]]), 0.0, 10.0,
                         np.array([[-1.0, 0.5, 0]]), np.array([[0.1, 0, 0]]))
    assert abs(d[0, 0] - 0.5) < 1e-12


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.booleans())
def test_swept_never_exceeds_any_sample(seed, accel):
    """Property: the swept minimum is a lower envelope of every sampled instant."""
    rng = np.random.default_rng(seed)
    p0, p1, t0, t1, c0, v, a = random_case(rng, accel)
    d = closest_approach(p0, p1[None], t0, t1, c0, v, a)[0]
    s = np.linspace(0, 1, 257)
    t = t0 + s * (t1 - t0)
    for j in range(4):
        c = c0[j] + np.outer(t, v[j]) + 0.5 * np.outer(t**2, a[j])
        sampled = np.linalg.norm(p0 + np.outer(s, p1 - p0) - c, axis=1)
        assert d[j] <= sampled.min() + 1e-9


def test_paper_discriminant_is_eq13_and_the_line_identity():
    rng = np.random.default_rng(4)
    p0 = rng.uniform(-2, 2, 3)
    p1 = rng.uniform(-2, 2, (6, 3))
    c = rng.uniform(-2, 2, (3, 3))
    R = np.array([0.5, 1.0, 1.5])
    D = paper_discriminant(p0, p1, c, R)
    for i in range(6):
        delta = p1[i] - p0
        A = delta @ delta
        for j in range(3):
            B = 2 * delta @ (p0 - c[j])
            C = (p0 - c[j]) @ (p0 - c[j]) - R[j] ** 2
            assert np.isclose(D[i, j], B**2 - 4 * A * C)
            # D = 4A (R^2 - d_perp^2), d_perp the distance to the infinite line
            cross = np.cross(delta, c[j] - p0)
            d_perp2 = cross @ cross / A
            assert np.isclose(D[i, j], 4 * A * (R[j] ** 2 - d_perp2))


def test_polyline_clearance_per_segment():
    w = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]])
    t = np.array([0.0, 50.0, 100.0])
    c = np.array([[1.0, 2.0, 0]])
    out = polyline_clearance(w, t, c, np.zeros((1, 3)), np.zeros((1, 3)), np.array([0.5]))
    assert out.shape == (2, 1) and np.allclose(out[:, 0], [1.5, 1.5])
