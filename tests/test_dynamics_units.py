"""Unit tests of the dynamics building blocks: model (Eq. 25), mixer (Eq. 26), control (27-31)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from oracles.attitude import desired_attitude_literal

from dynamics import Gains, QuadParams
from dynamics.control import attitude_loop, desired_attitude, thrust_vector, wrap_angle
from dynamics.mixer import forces_from_omega, omega_from_forces
from dynamics.model import deriv, rk4_step
from dynamics.params import RefConfig
from dynamics.reference import segment_speed_limits, vertex_speed_limits

QUAD = QuadParams()
P = QUAD.as_array()
G = Gains().as_array()


def _deriv(X, W, p=P):
    out = np.empty(12)
    deriv(np.asarray(X, float), np.asarray(W, float), p, out)
    return out


# ---------------------------------------------------------------------------------------------
# model


def test_hover_omega_matches_appendix_a():
    assert QUAD.hover_omega_radps == pytest.approx(202.7, abs=0.05)


@pytest.mark.parametrize("psi", [0.0, 1.0, -2.5])
@pytest.mark.parametrize("kinematics", ["zyx", "small_angle"])
def test_hover_is_an_equilibrium(psi, kinematics):
    p = QuadParams(kinematics=kinematics).as_array()
    X = np.zeros(12)
    X[0:3] = (120.0, -40.0, 300.0)
    X[8] = psi
    W = np.full(4, QUAD.hover_omega_radps)
    assert np.max(np.abs(_deriv(X, W, p))) < 1e-12


def test_translational_eq25_signs():
    # pitch forward (theta > 0) with yaw 0 pushes +x; roll right (phi > 0) pushes -y (Eq. 25)
    W = np.full(4, QUAD.hover_omega_radps)
    Xt = np.zeros(12)
    Xt[7] = 0.2
    d = _deriv(Xt, W)
    assert d[3] > 0 and abs(d[4]) < 1e-12 and d[5] < 0
    Xf = np.zeros(12)
    Xf[6] = 0.2
    d = _deriv(Xf, W)
    assert d[4] < 0 and abs(d[3]) < 1e-12
    # drag: kappa_1..3 act on the translational velocity
    Xv = np.zeros(12)
    Xv[3] = 10.0
    assert _deriv(Xv, W)[3] == pytest.approx(-0.3729 / 0.5 * 10.0, rel=1e-12)


def test_mixer_torque_signs_drive_body_rates():
    h = QUAD.hover_omega_radps
    d = _deriv(np.zeros(12), [h, h - 5, h, h + 5])  # w4 > w2: +roll torque
    assert d[9] > 0 and abs(d[10]) < 1e-9
    d = _deriv(np.zeros(12), [h - 5, h, h + 5, h])  # w3 > w1: +pitch torque
    assert d[10] > 0 and abs(d[9]) < 1e-9
    d = _deriv(np.zeros(12), [h + 5, h - 5, h + 5, h - 5])  # 1, 3 faster: +yaw torque
    assert d[11] > 0


def test_full_kinematics_differs_from_small_angle_only_when_tilted():
    X = np.zeros(12)
    X[9:12] = (0.1, 0.2, 0.3)
    W = np.full(4, 210.0)
    small = QuadParams(kinematics="small_angle").as_array()
    assert np.allclose(_deriv(X, W)[6:9], _deriv(X, W, small)[6:9], atol=1e-15)
    X[6:8] = (0.5, 0.6)
    d = _deriv(X, W)
    phi, th = 0.5, 0.6
    qr = 0.2 * math.sin(phi) + 0.3 * math.cos(phi)
    assert d[6] == pytest.approx(0.1 + qr * math.tan(th), rel=1e-12)
    assert d[7] == pytest.approx(0.2 * math.cos(phi) - 0.3 * math.sin(phi), rel=1e-12)
    assert d[8] == pytest.approx(qr / math.cos(th), rel=1e-12)


def _open_loop(dt, T=1.0):
    X = np.zeros(12)
    X[3:6] = (5.0, -2.0, 1.0)
    X[6:9] = (0.1, -0.05, 0.3)
    X[9:12] = (0.4, -0.3, 0.2)
    W = np.array([215.0, 200.0, 205.0, 212.0])
    work = np.empty((5, 12))
    for _ in range(round(T / dt)):
        rk4_step(X, W, P, dt, work)
    return X


def test_rk4_is_fourth_order():
    ref = _open_loop(1.0 / 1280)
    e1 = np.max(np.abs(_open_loop(0.02) - ref))
    e2 = np.max(np.abs(_open_loop(0.01) - ref))
    assert e1 > 1e-9  # a non-trivial manoeuvre
    assert 12.0 < e1 / e2 < 20.0


# ---------------------------------------------------------------------------------------------
# mixer


def test_mixer_round_trip_is_exact_when_unsaturated():
    rng = np.random.default_rng(1)
    W = np.empty(4)
    for _ in range(300):
        w = rng.uniform(150.0, 450.0, 4)
        u = forces_from_omega(w, P)
        sat = omega_from_forces(*u, P, W)
        assert sat == 0
        np.testing.assert_allclose(W, w, rtol=1e-12)
        np.testing.assert_allclose(forces_from_omega(W, P), u, rtol=1e-10, atol=1e-15)


def test_mixer_gives_up_yaw_before_roll_and_pitch():
    u1 = QUAD.mass_kg * QUAD.g_mps2 * 2.0
    u2, u3 = 0.4, -0.3
    W = np.empty(4)
    sat = omega_from_forces(u1, u2, u3, 5.0, P, W)  # yaw demand far beyond authority
    assert sat == 1
    v1, v2, v3, v4 = forces_from_omega(W, P)
    assert v1 == pytest.approx(u1, rel=1e-12)
    assert v2 == pytest.approx(u2, rel=1e-12)
    assert v3 == pytest.approx(u3, rel=1e-12)
    assert 0.0 < v4 < 5.0  # as much yaw as fits, same sign
    assert np.all(W <= QUAD.omega_max_radps + 1e-9) and np.all(W >= 0.0)


def test_mixer_scales_roll_pitch_together_and_thrust_yields():
    W = np.empty(4)
    u1 = 4.0 * QUAD.b * 590.0**2  # near full collective
    u2, u3 = 2.0, 1.0  # differential beyond what fits on top of that collective
    sat = omega_from_forces(u1, u2, u3, 0.0, P, W)
    assert sat == 1
    v1, v2, v3, v4 = forces_from_omega(W, P)
    assert v1 < u1  # thrust yielded
    assert v2 / v3 == pytest.approx(u2 / u3, rel=1e-9)  # torque direction kept
    assert np.max(W) == pytest.approx(QUAD.omega_max_radps, rel=1e-12)
    assert abs(v4) < 1e-9


# ---------------------------------------------------------------------------------------------
# control


def test_eq30_31_literal_equals_atan2_form_and_reproduces_u():
    rng = np.random.default_rng(7)
    for _ in range(500):
        v = rng.normal(size=3)
        v[2] = abs(v[2]) + 0.05  # thrust points up (cos phi, cos theta > 0, the paper's range)
        u = v / np.linalg.norm(v)
        psi = rng.uniform(-math.pi, math.pi)
        phi, theta = desired_attitude(u[0] * 3.0, u[1] * 3.0, u[2] * 3.0, psi)
        phi_l, theta_l = desired_attitude_literal(u[0], u[1], psi)
        assert phi == pytest.approx(phi_l, abs=1e-9)
        assert theta == pytest.approx(theta_l, abs=1e-9)
        cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
        cp, sp = math.cos(psi), math.sin(psi)
        col = (cf * cp * st + sf * sp, cf * sp * st - sf * cp, cf * ct)  # Eqs. 28-29 and u_z
        np.testing.assert_allclose(col, u, atol=1e-12)


def test_thrust_vector_respects_tilt_floor_and_ceiling():
    m, g = QUAD.mass_kg, QUAD.g_mps2
    fx, fy, fz, u1, lim = thrust_vector(100.0, 50.0, 0.0, G, P)
    assert lim
    assert math.degrees(math.atan2(math.hypot(fx, fy), fz)) == pytest.approx(70.0, abs=1e-9)
    assert fz == pytest.approx(m * g, rel=1e-12)  # vertical kept
    fx, fy, fz, u1, lim = thrust_vector(0.0, 0.0, -50.0, G, P)
    assert lim and fz == pytest.approx(0.2 * m * g)  # rotors cannot pull down
    fx, fy, fz, u1, lim = thrust_vector(0.0, 0.0, 500.0, G, P)
    assert lim and u1 == pytest.approx(0.8 * 4 * QUAD.b * QUAD.omega_max_radps**2)
    _, _, _, u1, lim = thrust_vector(1.0, -1.0, 0.5, G, P)
    assert not lim and u1 == pytest.approx(m * math.sqrt(1 + 1 + (g + 0.5) ** 2))


def test_wrap_angle():
    for a in (0.0, 3.0, -3.0, 7.0, -7.0, 100.0):
        w = wrap_angle(a)
        assert -math.pi <= w < math.pi
        assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-12)
        assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-12)


@pytest.mark.parametrize("axis", [6, 7])
def test_attitude_step_20deg_settles_without_saturation(axis):
    g = Gains().as_array()
    X = np.zeros(12)
    W = np.empty(4)
    aint = np.zeros(3)
    work = np.empty((5, 12))
    dt = 0.005
    target = math.radians(20.0)
    u1 = QUAD.mass_kg * QUAD.g_mps2
    hist = []
    for _ in range(round(1.5 / dt)):
        sp = (target, 0.0) if axis == 6 else (0.0, target)
        u2, u3, u4 = attitude_loop(sp[0], sp[1], 0.0, X, aint, g, P, dt)
        assert omega_from_forces(u1, u2, u3, u4, P, W) == 0
        rk4_step(X, W, P, dt, work)
        hist.append(X[axis])
    hist = np.array(hist)
    other = 7 if axis == 6 else 6
    t_settle = round(0.6 / dt)
    assert np.max(hist) < target * 1.05  # overshoot below 5 %
    assert np.max(np.abs(hist[t_settle:] - target)) < math.radians(0.4)
    assert abs(X[other]) < math.radians(0.5) and abs(X[8]) < math.radians(0.5)


# ---------------------------------------------------------------------------------------------
# reference limits


def test_segment_limits_cap_descent_and_level_speed():
    dirs = np.array([[1.0, 0, 0], [0, 0, -1.0], [0.3, 0, -0.954], [0, 0, 1.0]])
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    v = segment_speed_limits(dirs, QUAD, Gains(), RefConfig())
    assert v[0] == pytest.approx(20.0)  # level: 0.85 * 70 deg allows ~22 m/s, cruise caps
    assert v[1] <= 13.2 and v[1] == pytest.approx(0.7 * 0.5 * 9.81 / 0.3729, rel=1e-9)
    assert v[2] <= 13.2
    assert v[3] == pytest.approx(20.0)  # climbing is thrust-limited far above cruise
    fast = segment_speed_limits(dirs[:1], QUAD, Gains(), RefConfig(cruise_mps=40.0))
    tan_b = math.tan(math.radians(0.85 * 70.0))
    assert fast[0] == pytest.approx(tan_b * 0.5 * 9.81 / 0.3729, rel=1e-9)


def test_vertex_limits_follow_the_corner_rule():
    d = np.array([[1.0, 0, 0], [0.0, 1, 0], [0.0, 1, 0]])
    vseg = np.full(3, 20.0)
    v = vertex_speed_limits(d, vseg, np.zeros(4), RefConfig())
    assert v[1] == pytest.approx(3.0 / (2 * math.sin(math.pi / 4)))  # 90 deg turn
    assert v[2] == pytest.approx(20.0)  # straight on
    assert v[3] == 0.0  # stop at the goal
    held = vertex_speed_limits(d, vseg, np.array([0, 0, 2.0, 0]), RefConfig())
    assert held[2] == 0.0
