"""Missions flown end to end through ``dynamics.fly``: behaviour, verification, bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import dynamics
from dynamics import Gains, RefConfig, SimConfig, fly, simulate

LOG_KEYS = {
    "t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "phi_rad", "theta_rad", "psi_rad",
    "p_radps", "q_radps", "r_radps", "x_ref_m", "y_ref_m", "z_ref_m",
    "w1_radps", "w2_radps", "w3_radps", "w4_radps", "saturated",
}  # fmt: skip
METRIC_KEYS = {
    "status", "flight_time_s", "path_length_flown_km", "rms_x_m", "rms_y_m", "rms_z_m",
    "max_err_x_m", "max_err_y_m", "max_err_z_m", "xtrack_rms_m", "xtrack_max_m", "energy_J",
    "tilt_max_deg", "omega_peak_radps", "saturated_fraction", "flown_min_clearance_km",
    "collisions_flown",
}  # fmt: skip

# a short mission with a climb, two turns and a descent back to the ground (km)
SHORT = np.array([[0.0, 0.0, 0.0], [0.12, 0.03, 0.03], [0.2, -0.05, 0.04], [0.3, 0.0, 0.0]])

# scenario-5-like planner output, shared with benchmarks/bench_flight.py
GOLDEN = np.array(json.loads((Path(__file__).parent / "data" / "golden_path_km.json")
                             .read_text())["waypoints_km"])
# measured with this code at dt = 10 ms, midpoint rule (a change here is a change of behaviour:
# look before updating; RK4 at 5 ms flew 1357.06 s and 31036.5 J); the spec's scenario-1-like
# path flew 54 s/km, this one 59.6 s/km
GOLDEN_TIME_S = 1357.06
GOLDEN_ENERGY_J = 31037.2


@pytest.fixture(scope="module")
def short_flight():
    return fly(SHORT)


# ---------------------------------------------------------------------------------------------
# the result's shape


def test_log_and_metric_keys(short_flight):
    r = short_flight
    assert set(r.log) == LOG_KEYS
    assert METRIC_KEYS <= set(r.metrics)
    n = len(r.log["t_s"])
    assert all(v.ndim == 1 and len(v) == n for v in r.log.values())
    assert r.log["saturated"].dtype == bool
    t = r.log["t_s"]
    assert t[0] == 0.0
    # the default log rate, the last row the final state
    np.testing.assert_allclose(np.diff(t)[:-1], 1.0 / SimConfig().log_hz, atol=1e-9)
    assert t[-1] == pytest.approx(r.metrics["flight_time_s"])
    assert r.metrics["status"] == "done"
    assert math.isnan(r.metrics["flown_min_clearance_km"]) and r.metrics["collisions_flown"] == 0
    for k in METRIC_KEYS - {"status"}:
        assert isinstance(r.metrics[k], float | int), k


def test_short_mission_tracks_and_ends_at_goal(short_flight):
    r, m = short_flight, short_flight.metrics
    goal = SHORT[-1] * 1000.0 + [0, 0, 5.0]  # the goal is flown 5 m above the pad
    end = np.array([r.log["x_m"][-1], r.log["y_m"][-1], r.log["z_m"][-1]])
    assert np.linalg.norm(end - goal) < 1.0
    # 30 s of starting, two turns and stopping at the schedule's 4.5 m/s^2 (a paper mission's
    # RMS is 0.1 m per axis)
    assert max(m["rms_x_m"], m["rms_y_m"], m["rms_z_m"]) < 0.6
    assert max(m["max_err_x_m"], m["max_err_y_m"], m["max_err_z_m"]) < 2.0
    assert m["min_z_m"] > 0.0  # never below ground
    assert r.log["z_m"][0] == pytest.approx(5.0)
    assert m["waypoints_raised"] == 2 and m["max_raise_m"] == 5.0  # start and goal pads
    planned = m["path_length_planned_km"]
    assert planned == pytest.approx(np.linalg.norm(np.diff(r.waypoints_m, axis=0), axis=1).sum()
                                    / 1000.0)
    assert abs(m["path_length_flown_km"] - planned) < 0.01 * planned
    assert 0.0 < m["energy_J"] and m["mean_power_W"] > 11.0  # hover alone draws 11 W
    assert 0.0 <= m["saturated_fraction"] < 0.06  # the mixer clips in the hardest manoeuvres


def test_position_in_planner_frame():
    r = fly([[1.0, 2.0, 0.3], [1.05, 2.0, 0.3]])
    assert r.log["x_m"][0] == 1000.0 and r.log["y_m"][0] == 2000.0 and r.log["z_m"][0] == 300.0
    assert r.log["x_m"][-1] == pytest.approx(1050.0, abs=1.0)


# ---------------------------------------------------------------------------------------------
# the spec's section 4.9


@pytest.mark.parametrize("axis", [0, 2])
def test_position_step_10m(axis):
    wp = np.array([[0.0, 0.0, 50.0], [0.0, 0.0, 50.0]])
    wp[1, axis] += 10.0
    ref = RefConfig(mode="waypoint_step", done_pos_m=1e-9, done_vel_mps=1e-9)  # never "done"
    log, m, _, _ = simulate(wp, ref=ref, sim=SimConfig(t_max_s=45.0))
    e = log["xyz"[axis] + "_m"] - wp[1, axis]
    t = log["t_s"]
    assert m["status"] == "timeout"
    assert not log["saturated"].any()
    assert e.max() < 0.2 * 10.0  # overshoot below 20 %
    assert np.all(np.abs(e[t >= 25.0]) < 0.5)
    assert abs(e[-1]) < 0.1
    # the other axes move only through the attitude transient (a 55 deg pitch kick)
    other = [k for k in "xyz" if k != "xyz"[axis]]
    assert all(np.max(np.abs(log[k + "_m"] - wp[0, "xyz".index(k)])) < 0.6 for k in other)


def test_steep_descent_is_capped_and_tracked():
    r = fly([[0.0, 0.0, 0.4], [0.06, 0.0, 0.0]])  # 81 deg below the horizon
    m = r.metrics
    assert m["status"] == "done"
    assert r.log["vz_mps"].min() > -13.0  # cannot fall faster than ~m g / kappa_3
    assert -r.log["vz_mps"].min() > 8.0  # but it does descend at the feasible rate
    assert max(m["max_err_x_m"], m["max_err_y_m"], m["max_err_z_m"]) <= 3.0


def test_golden_mission_scenario5_like():
    r = fly(GOLDEN, reference="carrot")
    m = r.metrics
    assert m["status"] == "done"
    assert m["path_length_planned_km"] == pytest.approx(22.7596, abs=1e-3)
    assert m["flight_time_s"] == pytest.approx(GOLDEN_TIME_S, abs=1.0)
    assert max(m["rms_x_m"], m["rms_y_m"], m["rms_z_m"]) < 0.3
    assert max(m["max_err_x_m"], m["max_err_y_m"], m["max_err_z_m"]) < 2.0
    assert m["xtrack_rms_m"] < 0.3
    assert abs(m["path_length_flown_km"] / m["path_length_planned_km"] - 1.0) < 2e-3
    assert m["energy_J"] == pytest.approx(GOLDEN_ENERGY_J, rel=0.02)
    assert m["tilt_max_deg"] < 75.0 and m["omega_peak_radps"] < 450.0
    assert m["saturated_fraction"] < 0.02


def test_holds_add_the_delay_plus_braking():
    wp = np.array([[0, 0, 0], [0.06, 0, 0.02], [0.1, 0.04, 0.03], [0.16, 0.05, 0.03],
                   [0.2, 0.0, 0.02], [0.25, 0.0, 0.0]])
    hold, v, a = 3.0, 20.0, 3.0
    free, held = fly(wp, reference="carrot"), fly(wp, hold_s=hold, reference="carrot")
    assert free.metrics["status"] == held.metrics["status"] == "done"
    extra = held.metrics["flight_time_s"] - free.metrics["flight_time_s"]
    n_holds = len(wp) - 1  # the start and every waypoint but the goal
    assert n_holds * hold <= extra <= n_holds * (hold + v / a)
    assert held.metrics["hold_total_s"] == n_holds * hold
    # the drone waits at the start for the first hold
    t, x = held.log["t_s"], held.log["x_m"]
    assert np.all(np.abs(x[t < hold - 0.5]) < 0.01)
    # per-waypoint holds: only the third waypoint holds
    one = fly(wp, hold_s=[0, 0, 4.0, 0, 0], reference="carrot")
    extra1 = one.metrics["flight_time_s"] - free.metrics["flight_time_s"]
    assert 4.0 <= extra1 <= 4.0 + v / a


def _envelope_schedule(wp_km: np.ndarray, holds: np.ndarray | None = None) -> np.ndarray:
    """Arrivals at the speed the vehicle holds along each leg (as the planner times them)."""
    sine, speed = dynamics.speed_envelope()
    delta = np.diff(wp_km, axis=0)
    length = np.linalg.norm(delta, axis=1) * 1000.0
    v = np.interp(delta[:, 2] * 1000.0 / length, sine, speed)
    holds = np.zeros(len(wp_km)) if holds is None else holds
    return np.r_[0.0, np.cumsum(length / v + holds[:-1])]


def test_the_schedule_reference_keeps_the_planned_times():
    """The carrot is indexed by the planned times: the drone passes every waypoint within 2 s
    of its planned arrival, where a speed-keeping carrot falls ever further behind."""
    arrive = _envelope_schedule(GOLDEN)
    kept = fly(GOLDEN, schedule_s=arrive)
    drift = fly(GOLDEN, schedule_s=arrive, reference="carrot")
    assert kept.metrics["status"] == drift.metrics["status"] == "done"
    assert kept.metrics["schedule_lag_max_s"] < 2.0
    assert np.nanmax(np.abs(kept.passed_s - arrive)[1:-1]) == pytest.approx(
        kept.metrics["schedule_lag_max_s"])
    assert drift.metrics["schedule_lag_max_s"] > 5 * kept.metrics["schedule_lag_max_s"]
    # the goal's lag is the final stop: braking from the last leg's speed at 3 m/s^2, at most
    assert kept.metrics["goal_lag_s"] < 20.0 / 3.0
    assert kept.metrics["flight_time_s"] == pytest.approx(arrive[-1], abs=10.0)


def test_a_slow_schedule_is_followed_not_outrun():
    """Time, not speed, drives the reference: a schedule at half the planned speeds is flown
    at half those speeds, on time."""
    arrive = 2.0 * _envelope_schedule(GOLDEN)
    r = fly(GOLDEN, schedule_s=arrive)
    assert r.metrics["status"] == "done" and r.metrics["schedule_lag_max_s"] < 2.0
    assert r.metrics["flight_time_s"] == pytest.approx(arrive[-1], abs=10.0)
    speed = np.sqrt(r.log["vx_mps"] ** 2 + r.log["vy_mps"] ** 2 + r.log["vz_mps"] ** 2)
    assert np.median(speed) < 0.55 * 20.0


def test_the_schedule_holds_until_the_planned_departure():
    """A hold in the schedule keeps the drone at its waypoint until the planned departure,
    then the later waypoints are passed on time (the wait fallback's contract)."""
    holds = np.zeros(len(GOLDEN))
    holds[5] = 60.0
    arrive = _envelope_schedule(GOLDEN, holds)
    r = fly(GOLDEN, schedule_s=arrive, hold_s=holds)
    assert r.metrics["status"] == "done" and r.metrics["schedule_lag_max_s"] < 2.0
    t = r.log["t_s"]
    p = np.column_stack([r.log["x_m"], r.log["y_m"], r.log["z_m"]])
    at = np.linalg.norm(p - r.waypoints_m[5], axis=1)
    hovering = (t > arrive[5] + 2.0) & (t < arrive[5] + holds[5])
    assert hovering.sum() > 50 * SimConfig().log_hz and np.all(at[hovering] < 1.0)
    assert np.all(at[t > arrive[5] + holds[5] + 5.0] > 5.0)  # and then it leaves


def test_units_km_equal_metres():
    a = fly(SHORT, t_max_s=30.0)
    log, met, _, _ = simulate(SHORT * 1000.0, sim=SimConfig(t_max_s=30.0))
    for k in LOG_KEYS:
        np.testing.assert_array_equal(a.log[k], log[k], err_msg=k)
    for k, v in met.items():
        assert a.metrics[k] == v, k


# ---------------------------------------------------------------------------------------------
# controller and reference options


def test_paper_literal_lags_more_than_feedforward(short_flight):
    lit = fly(SHORT, paper_literal=True)
    assert lit.metrics["status"] == "done"
    ff = short_flight.metrics
    err = lambda m: max(m["max_err_x_m"], m["max_err_y_m"], m["max_err_z_m"])  # noqa: E731
    assert err(lit.metrics) > 3.0 * err(ff)
    assert lit.options["paper_literal"] is True


def test_waypoint_step_mode_flies_to_the_goal(short_flight):
    r = fly(SHORT, reference="waypoint_step")
    m = r.metrics
    assert m["status"] == "done"
    # the setpoint jumps: per-axis error is against the step, cross-track is what tells
    assert m["max_err_x_m"] > 20.0
    assert m["xtrack_max_m"] < 30.0
    assert m["flight_time_s"] < 2.0 * short_flight.metrics["flight_time_s"]
    speed = np.sqrt(r.log["vx_mps"] ** 2 + r.log["vy_mps"] ** 2 + r.log["vz_mps"] ** 2)
    assert speed.max() < 20.0 * 1.1  # the velocity clip is the speed cap


def test_small_angle_kinematics_changes_little(short_flight):
    r = fly(SHORT, kinematics="small_angle")
    n = min(len(r.log["t_s"]), len(short_flight.log["t_s"]))
    for k in ("x_m", "y_m", "z_m"):
        assert np.max(np.abs(r.log[k][:n] - short_flight.log[k][:n])) < 0.2


def test_default_step_agrees_with_rk4_at_5ms(short_flight):
    r = fly(SHORT, dt_s=0.005, integrator="rk4")
    assert r.metrics["status"] == "done"
    assert r.metrics["flight_time_s"] == pytest.approx(short_flight.metrics["flight_time_s"],
                                                       abs=0.5)
    assert len(r.log["t_s"]) == pytest.approx(len(short_flight.log["t_s"]), abs=5)


# ---------------------------------------------------------------------------------------------
# flight verification against moving obstacles

OBSTACLES = {
    # A crosses the path about when the drone passes x = 150 m: entered
    "center_km": np.array([[0.15, -0.02, 0.03], [0.10, 0.04, 0.05], [0.0, 0.0, 0.005],
                           [1.0, 1.0, 1.0]]),
    "velocity_kmps": np.array([[0.0, 0.002, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.05],
                               [0.0, 0.0, 0.0]]),
    # B accelerates upwards; C sits on the start at t = 0 and leaves fast; D is far away
    "accel_kmps2": np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1e-4], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]),
    "radius_km": np.array([0.01, 0.01, 0.003, 0.1]),
}
LINE = np.array([[0.0, 0.0, 0.05], [0.3, 0.0, 0.05]])
LINE[0, 2] = 0.005  # start 5 m up, at obstacle C's centre at t = 0


def _dense_clearance(log: dict, obstacles: dict) -> np.ndarray:
    """Independent re-check: clearance (km) of every logged state to every sphere."""
    t = log["t_s"][:, None]
    p = np.stack([log["x_m"], log["y_m"], log["z_m"]], axis=1)[:, None, :] / 1000.0
    c = (obstacles["center_km"][None] + obstacles["velocity_kmps"][None] * t[..., None]
         + 0.5 * obstacles["accel_kmps2"][None] * t[..., None] ** 2)
    return np.linalg.norm(p - c, axis=2) - obstacles["radius_km"][None]


def test_flown_clearance_matches_dense_recheck_at_sim_rate():
    r = fly(LINE, OBSTACLES, log_hz=100.0)  # a log row at every 10 ms step
    assert np.allclose(np.diff(r.log["t_s"])[:-1], 0.01)
    dense = _dense_clearance(r.log, OBSTACLES)
    np.testing.assert_allclose(r.clearance_km, dense.min(axis=0), rtol=0, atol=1e-12)
    assert r.metrics["flown_min_clearance_km"] == pytest.approx(dense.min(), abs=1e-12)
    entered = int(np.count_nonzero(dense.min(axis=0) < 0.0))
    assert r.metrics["collisions_flown"] == entered == 2  # A and C
    assert dense.min(axis=0)[1] > 0.0 and dense.min(axis=0)[3] > 0.5


def test_flown_clearance_is_at_sim_rate_not_log_rate():
    r = fly(LINE, OBSTACLES)
    dense = _dense_clearance(r.log, OBSTACLES).min(axis=0)
    # the kernel sees every 10 ms state, the log only every 1/log_hz: never larger, and close
    assert np.all(r.clearance_km <= dense + 1e-12)
    vmax_rel = (25.0 + 50.0) / 1000.0  # drone plus fastest obstacle, km/s
    assert np.all(r.clearance_km >= dense - vmax_rel * 0.5 / SimConfig().log_hz)
    fine = fly(LINE, OBSTACLES, log_hz=100.0)
    np.testing.assert_allclose(r.clearance_km, fine.clearance_km, rtol=0, atol=1e-12)


def test_obstacle_time_axis_starts_at_mission_start():
    # a sphere that only covers the start at t = 0 (it moves away at 1 km/s)
    obs = {"center_km": [[0.0, 0.0, 0.005]], "velocity_kmps": [[0.0, 0.0, 1.0]],
           "accel_kmps2": [[0.0, 0.0, 0.0]], "radius_km": [0.002]}
    r = fly(LINE, obs, t_max_s=5.0)
    assert r.metrics["collisions_flown"] == 1
    assert r.metrics["flown_min_clearance_km"] == pytest.approx(-0.002, abs=1e-9)


# ---------------------------------------------------------------------------------------------
# bad input and failing flights


@pytest.mark.parametrize(
    ("waypoints", "match"),
    [
        ([[0, 0, 0], [np.nan, 1, 0]], "NaN"),
        ([[0, 0, 0]], "at least two"),
        ([[1, 1, 1], [1, 1, 1]], "zero-length"),
        ([[1, 1, 0], [1, 1, 0.003]], "zero-length path once raised"),
        ([[0, 0], [1, 1]], r"shape \(n, 3\)"),
        ("abc", "waypoints_km"),
    ],
)
def test_bad_waypoints(waypoints, match):
    with pytest.raises(ValueError, match=match):
        fly(waypoints)


@pytest.mark.parametrize(
    ("options", "name"),
    [
        ({"cruise_speed_mps": -5.0}, "cruise_speed_mps"),
        ({"cruise_speed_mps": float("nan")}, "cruise_speed_mps"),
        ({"tilt_max_deg": 90.0}, "tilt_max_deg"),
        ({"tilt_max_deg": 120.0}, "tilt_max_deg"),
        ({"omega_max_radps": 220.0}, "omega_max_radps"),
        ({"reference": "spline"}, "reference"),
        ({"kinematics": "quaternion"}, "kinematics"),
        ({"dt_s": 0.0}, "dt_s"),
        ({"dt_s": 0.2}, "dt_s"),
        ({"t_max_s": -1.0}, "t_max_s"),
        ({"hold_s": -1.0}, "hold_s"),
        ({"hold_s": [1.0, 2.0]}, "hold_s"),
        ({"paper_literal": "yes"}, "paper_literal"),
        ({"log_hz": 7.0}, "log_hz"),
        ({"min_altitude_m": -1.0}, "min_altitude_m"),
    ],
)
def test_bad_options_name_the_argument(options, name):
    with pytest.raises(ValueError, match=name):
        fly(SHORT, **options)


def test_unknown_option_is_a_type_error():
    with pytest.raises(TypeError, match="cruise_speed"):
        fly(SHORT, cruise_speed=20.0)


def test_bad_obstacles():
    with pytest.raises(ValueError, match="radius_km"):
        fly(SHORT, {"center_km": [[0, 0, 0]]})
    with pytest.raises(ValueError, match="obstacles"):
        fly(SHORT, {"center_km": [[0, 0, 0]], "radius_km": [0.1, 0.2]})
    with pytest.raises(ValueError, match="obstacles"):
        fly(SHORT, {"center_km": [[0, 0, np.nan]], "radius_km": [0.1]})


def test_timeout_returns_partial_log():
    r = fly([[0.0, 0.0, 0.0], [1.0, 0.0, 0.05]], t_max_s=5.0)
    assert r.metrics["status"] == "timeout"
    assert r.metrics["flight_time_s"] == pytest.approx(5.0)
    assert r.log["t_s"][-1] == pytest.approx(5.0)
    assert len(r.log["t_s"]) == 5 * SimConfig().log_hz + 1


def test_divergence_returns_status_and_partial_log():
    r = fly([[0.0, 0.0, 0.0], [0.2, 0.0, 0.05]], gains=Gains(kp_att=-625.0))  # unstable
    assert r.metrics["status"] == "diverged"
    assert 0.0 < r.metrics["flight_time_s"] < 10.0
    assert len(r.log["t_s"]) >= 2 and np.all(np.isfinite(r.log["x_m"]))
    assert r.log["t_s"][-1] == pytest.approx(r.metrics["flight_time_s"])


def test_skipped_far_obstacles_leave_the_minimum_bit_for_bit():
    """The kernel measures an obstacle again only once it could have closed its slack to the
    minimum so far (sim.py, the clearance); the minima must be those of measuring every
    obstacle at every step in the kernel's own arithmetic, to the bit.  E leaves and comes
    back (v and a opposed), F passes close at speed, G stays far."""
    extra = {
        "center_km": np.array([[0.05, 0.0, 0.05], [0.3, -0.2, 0.05], [5.0, 5.0, 5.0]]),
        "velocity_kmps": np.array([[0.0, 0.004, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.0]]),
        "accel_kmps2": np.array([[0.0, -2e-4, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]),
        "radius_km": np.array([0.002, 0.001, 0.1]),
    }
    obstacles = {k: np.concatenate([OBSTACLES[k], extra[k]]) for k in OBSTACLES}
    r = fly(LINE, obstacles, log_hz=100.0)  # a log row at every 10 ms step
    t = r.log["t_s"][:, None]
    h = 0.5 * t * t
    c0, v, a = (obstacles[k] * 1000.0 for k in ("center_km", "velocity_kmps", "accel_kmps2"))
    d2 = ((r.log["x_m"][:, None] - (c0[:, 0] + v[:, 0] * t + a[:, 0] * h)) ** 2
          + (r.log["y_m"][:, None] - (c0[:, 1] + v[:, 1] * t + a[:, 1] * h)) ** 2
          + (r.log["z_m"][:, None] - (c0[:, 2] + v[:, 2] * t + a[:, 2] * h)) ** 2)
    every_step = (np.sqrt(d2.min(axis=0)) - obstacles["radius_km"] * 1000.0) / 1000.0
    assert np.array_equal(r.clearance_km, every_step)
