"""The per-waypoint problem: Eq. 1, the turning angle, g, Eq. 15, and kernel == numpy path."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.kernel import _interp
from planner.problem import WaypointProblem
from planner.world import find_scenario

# s5 moves uniformly; dyn3d-medium-02 has accelerating spheres (gently: a few metres of
# curvature a leg); "s5-accel" is s5 with strong accelerations on all but its first sphere
# (hundreds of metres a leg, quartics with two minima), for the kernel's quartic path
SCENARIOS = ["s5", "dyn3d-medium-02", "s5-accel"]


def scenario(sid, **world):
    if sid != "s5-accel":
        return find_scenario(sid, world)
    sc = find_scenario("s5", world)
    a = np.random.default_rng(11).uniform(-2e-4, 2e-4, sc.center_km.shape)  # km/s^2
    a[0] = 0.0
    return replace(sc, accel_kmps2=a)


def problem(sid="s5", constraint="swept", t_s=0.0, goal_leg=False, **world):
    sc = scenario(sid, constraint=constraint, **world)
    x = sc.waypoint_x()
    return WaypointProblem(sc, np.array(sc.start_km), sc.initial_heading(),
                           float(x[1]), t_s, check_goal_leg=goal_leg)


@pytest.mark.parametrize("sid", SCENARIOS)
@pytest.mark.parametrize("constraint", ["swept", "segment", "paper"])
@pytest.mark.parametrize("goal_leg", [False, True])
def test_kernel_matches_numpy_path(sid, constraint, goal_leg):
    pb = problem(sid, constraint=constraint, t_s=123.0, goal_leg=goal_leg)
    U = np.random.default_rng(0).uniform(-0.2, 1.2, (64, 2))  # some outside the box
    a, b = pb.evaluate(U), pb.evaluate_numpy(U)
    lo, hi = pb.scenario.box_km()
    assert np.all((a.points_km[:, 1:] >= lo) & (a.points_km[:, 1:] <= hi))
    for name in ("points_km", "t_next_s", "f", "g", "phi"):
        x, y = getattr(a, name), getattr(b, name)
        # The printed discriminant B^2 - 4AC cancels (its terms run to 1e5 km^4 here): the
        # kernel's and numpy's rounding (einsum's fused products) differ at its terms' scale.
        scale = np.abs(y).max() if constraint == "paper" and name in ("g", "phi") else 1.0
        assert np.allclose(x, y, rtol=1e-12, atol=1e-12 * scale), name


def test_objectives_by_hand():
    pb = problem()
    sc = pb.scenario
    U = np.array([[0.25, 0.5]])
    ev = pb.evaluate(U)
    lo, hi = sc.box_km()
    w1 = np.array([pb.x_next_km, lo[0] + 0.25 * (hi[0] - lo[0]), lo[1] + 0.5 * (hi[1] - lo[1])])
    assert np.allclose(ev.points_km[0], w1)
    f1 = np.linalg.norm(w1 - sc.start_km) + np.linalg.norm(sc.goal_km - w1)  # Eq. 1
    step = w1 - sc.start_km
    f2 = np.arccos(step[0] / np.linalg.norm(step))  # heading [1, 0, 0]
    assert np.allclose(ev.f[0], [f1, f2])
    assert ev.t_next_s[0] == pytest.approx(np.linalg.norm(step) / 0.02)
    penalty = sc.world.penalty_mu * np.sum(np.maximum(ev.g[0], 0) ** 2)  # Eq. 15
    assert np.allclose(ev.phi[0], ev.f[0] + penalty)


def test_straight_continuation_has_zero_turn():
    sc = find_scenario("s1")
    pb = WaypointProblem(sc, np.array([1.0, 1.0, 1.0]), np.array([1.0, 0.0, 0.0]), 2.0, 0.0)
    lo, hi = sc.box_km()
    U = pb.to_unit(np.array([[2.0, 1.0, 1.0]]))
    assert pb.evaluate(U).f[0, 1] == pytest.approx(0.0, abs=1e-7)
    assert np.allclose(pb.to_physical(U), [[2.0, 1.0, 1.0]])


def test_constraint_normalisation_and_feasibility():
    pb = problem()
    sc = pb.scenario
    U = np.random.default_rng(1).random((200, 2))
    ev = pb.evaluate(U)
    assert ev.g.shape == (200, sc.n_obstacles) and np.all(ev.g <= 1.0)
    assert np.array_equal(ev.feasible, np.all(ev.g <= 0, axis=1))
    assert np.all(ev.phi[ev.feasible] == ev.f[ev.feasible])
    assert np.all(ev.phi[~ev.feasible] > ev.f[~ev.feasible])
    assert problem(goal_leg=True).evaluate(U).g.shape == (200, 2 * sc.n_obstacles)


@pytest.mark.parametrize("constraint", ["swept", "paper"])
def test_the_optimizer_sees_phi_and_the_total_violation(constraint):
    """``problem(U)`` is the objective protocol of planner.optimizers.minimize: (phi, cv), cv
    the sum of the positive g, 0 exactly where the point is feasible (docs/optimizers.md 2.5)."""
    pb = problem(constraint=constraint, goal_leg=True)
    U = np.random.default_rng(2).random((300, 2))
    ev = pb.evaluate(U)
    phi, cv = pb(U)
    np.testing.assert_array_equal(phi, ev.phi)
    np.testing.assert_allclose(cv, [sum(max(0.0, g) for g in row) for row in ev.g], rtol=1e-15)
    np.testing.assert_array_equal(cv == 0, ev.feasible)
    assert ev.feasible.any() and not ev.feasible.all()


@pytest.mark.parametrize("sid", SCENARIOS)
@pytest.mark.parametrize("constraint", ["swept", "segment", "paper"])
@pytest.mark.parametrize("goal_leg", [False, True])
def test_the_optimizer_view_is_evaluate_to_the_bit(sid, constraint, goal_leg):
    """``problem(U)`` computes only phi and cv in the kernel (and skips an accelerating
    sphere's quartic where a bound clears it); they are the bits of :meth:`evaluate`'s phi and
    ``violation`` (numpy's max(0, g) and row sum)."""
    pb = problem(sid, constraint=constraint, t_s=40.0, goal_leg=goal_leg)
    U = np.random.default_rng(3).uniform(-0.1, 1.1, (257, 2))
    ev = pb.evaluate(U)
    phi, cv = pb(U)
    assert np.array_equal(phi, ev.phi) and np.array_equal(cv, ev.violation)


@pytest.mark.parametrize("n", [0, 1, 7, 8, 9, 15, 16, 17, 127, 128, 129, 136, 255, 300, 1031])
def test_row_sum_adds_as_numpy_does(n):
    """The kernel's row sum against numpy's pairwise sum, to the last bit, across its block
    sizes (8, 128) and the halving above 128, on values spread over 16 decades."""
    from planner.kernel import _pairwise_sum

    rng = np.random.default_rng(n)
    a = rng.standard_normal((3, n + 4)) * 10.0 ** rng.uniform(-8, 8, (3, n + 4))
    for lo in (0, 3):
        assert _pairwise_sum(a[1], lo, n) == np.ascontiguousarray(a[:, lo:lo + n]).sum(axis=1)[1]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=2, max_size=90, unique=True),
       st.lists(st.floats(-1.5, 1.5), min_size=1, max_size=20), st.integers(0, 2**32 - 1))
def test_the_kernels_interp_is_numpys_to_the_bit(knots, xs, seed):
    """The leg speed's interpolation (a guessed index walked to numpy's bisection answer)
    gives np.interp's bits for any increasing grid, evenly spaced or not, at the knots too."""
    xp = np.sort(np.array(knots))
    fp = np.random.default_rng(seed).uniform(5.0, 20.0, len(xp))
    x = np.concatenate([np.array(xs), xp, [xp[0], xp[-1]]])
    got = np.array([_interp(v, xp, fp) for v in x])
    assert np.array_equal(got, np.interp(x, xp, fp))
