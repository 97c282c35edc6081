"""Steps with no feasible archive member: the fallbacks, the holds they add, honest status.

The scenario is built so that only waiting avoids the collision: a sphere blocks the whole
search box for the first leg and drifts out of it slowly, so a re-solve at the same time finds
nothing feasible and a hover of two minutes or more does.
"""

import numpy as np
import pytest

from dynamics import fly
from pipeline.seeds import step_rng
from pipeline.tasks import missions_table
from planner.collision import closest_approach
from planner.mission import hover_is_safe, plan_mission, timed_polyline
from planner.world import scenario_from_dict

N, T = 10, 10


def blocked(speed=(0.0, 5.0, 0.0), **world):
    """A sphere over the whole first leg's box (moving at ``speed``, m/s) with ``world`` set."""
    return scenario_from_dict({
        "id": "blocked", "start_km": [0.0, 0.0, 0.3], "goal_km": [4.0, 0.0, 0.3],
        "obstacles": {"center_km": [[2.0, 0.0, 0.3]], "speed": [list(speed)],
                      "radius_km": [1.0]},
        "world": {"n_waypoints": 3, "box_margin_km": 0.3, "z_range_km": [0.005, 0.6],
                  **world},
    }, "blocked.toml")


def plan(fallback, variant="clean", **world):
    e = [7, 1, 2]
    return plan_mission(blocked(fallback=fallback, **world), "momvo", pop_size=N,
                        iterations=T, variant=variant,
                        step_rng=lambda k, attempt: step_rng(e, k, attempt))


def test_without_a_fallback_the_step_takes_the_least_violating_member():
    p = plan(["least_violation"])
    first = p.steps[0]
    assert not first.feasible and first.fallback == "least_violation" and first.attempts == 1
    assert first.hold_s == 0.0 and first.n_evals == N * T
    assert p.planned_min_clearance_km < 0.0  # it plans straight through the sphere


def test_resolving_cannot_help_when_the_box_is_blocked_and_counts_every_evaluation():
    p = plan(["resolve"])
    first = p.steps[0]
    assert not first.feasible and first.fallback == "least_violation"
    assert first.attempts == 3  # the first solve and two re-solves with double the budget
    assert first.n_evals == N * T + 2 * N * (2 * T)
    assert p.planned_min_clearance_km < 0.0


def test_only_waiting_avoids_the_collision():
    p = plan(["wait", "resolve"])
    first = p.steps[0]
    assert first.feasible and first.fallback == "wait" and first.hold_s > 0
    w = p.scenario.world
    assert first.hold_s == (first.attempts - 1) * w.wait_step_s  # the first hover that works
    assert first.n_evals == first.attempts * N * T
    assert p.holds_s[0] == first.hold_s and np.all(p.holds_s[1:] == 0)
    # the schedule includes the hold, and the whole timed polyline (hover included) is clear
    assert p.times_s[1] == pytest.approx(first.hold_s + np.linalg.norm(
        p.waypoints_km[1] - p.waypoints_km[0]) / (w.cruise_speed_mps * 1e-3))
    assert p.planned_min_clearance_km > 0.0
    points, times = timed_polyline(p.waypoints_km, p.times_s, p.holds_s)
    assert len(points) == len(p.waypoints_km) + 1 and times[1] == first.hold_s
    # an independent check by dense sampling of the hover and both legs
    sc = p.scenario
    for i in range(len(points) - 1):
        s = np.linspace(0.0, 1.0, 4001)[:, None]
        pos = points[i] + s * (points[i + 1] - points[i])
        t = times[i] + s[:, 0] * (times[i + 1] - times[i])
        c = sc.center_km[0] + np.outer(t, sc.velocity_kmps[0])
        assert np.linalg.norm(pos - c, axis=1).min() > sc.radius_km[0]
    # and the flight keeps the hold: it is still at the start when the plan says it leaves
    flight = fly(p.waypoints_km, sc.obstacles(), schedule_s=p.times_s, hold_s=p.holds_s)
    m = flight.metrics
    assert m["status"] == "done" and m["collisions_flown"] == 0
    x = flight.log["x_m"]
    assert np.all(np.abs(x[flight.log["t_s"] < first.hold_s - 1.0]) < 1.0)
    assert m["schedule_lag_max_s"] < 2.0


def test_a_hover_an_obstacle_reaches_ends_the_waits():
    sc = blocked()
    start = np.array(sc.start_km)
    assert hover_is_safe(sc, start, 0.0, 60.0)
    # a sphere coming at the start point reaches it within the hover
    near = scenario_from_dict({
        "id": "near", "start_km": [0.0, 0.0, 0.3], "goal_km": [4.0, 0.0, 0.3],
        "obstacles": {"center_km": [[0.0, 1.5, 0.3]], "speed": [[0.0, -5.0, 0.0]],
                      "radius_km": [1.0]}}, "near.toml")
    assert hover_is_safe(near, start, 0.0, 60.0)  # 300 m closer: still 1.2 km away
    assert not hover_is_safe(near, start, 0.0, 120.0)  # 600 m closer: inside the margin
    d = closest_approach(start, start[None], 0.0, 120.0, near.center_km, near.velocity_kmps)
    assert d[0, 0] == pytest.approx(0.9)


def test_status_is_collision_whenever_the_plan_or_the_flight_enters_a_sphere():
    p = plan(["least_violation"])
    flight = fly(p.waypoints_km, p.scenario.obstacles(), schedule_s=p.times_s,
                 hold_s=p.holds_s)
    row = missions_table(0, p, flight.metrics, 0.0).to_pylist()[0]
    assert flight.metrics["status"] == "done" and flight.metrics["collisions_flown"] == 1
    assert row["status"] == "collision" and not row["success"] and row["reached_goal"]
    # a planned path that enters a sphere is a collision even when the flight misses it
    clean_flight = {**flight.metrics, "collisions_flown": 0}
    row = missions_table(0, p, clean_flight, 0.0).to_pylist()[0]
    assert row["status"] == "collision" and row["success"]  # success is about the flight
    safe = plan(["wait"])
    flight = fly(safe.waypoints_km, safe.scenario.obstacles(), schedule_s=safe.times_s,
                 hold_s=safe.holds_s)
    row = missions_table(0, safe, flight.metrics, 0.0).to_pylist()[0]
    assert row["status"] == "done" and row["success"] and row["fallback_steps"] == 1
