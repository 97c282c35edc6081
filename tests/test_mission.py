"""The mission loop: scenario 5 with MOMVO reaches the goal clear of every obstacle, bit for bit."""

from pathlib import Path

import numpy as np
import pytest

from dynamics import SimConfig, fly
from pipeline.config import load_config
from pipeline.seeds import mission_entropy, step_rng
from planner.collision import closest_approach
from planner.mission import choose, plan_mission
from planner.optimizers import REGISTRY
from planner.world import find_scenario

ROOT = Path(__file__).resolve().parent.parent


def plan(sid="s5", algorithm="momvo", run=0, **kw):
    cfg = load_config(ROOT / "configs" / "paper.toml")
    e = mission_entropy(cfg.seed, sid, algorithm, run)
    return plan_mission(find_scenario(sid), algorithm,
                        step_rng=lambda k, attempt: step_rng(e, k, attempt),
                        pop_size=cfg.pop_size, iterations=cfg.iterations, **kw)


@pytest.fixture(scope="module")
def s5():
    return plan()


def test_reaches_goal_clear_of_every_obstacle(s5):
    sc = s5.scenario
    assert s5.reached_goal and len(s5.waypoints_km) == 20 and len(s5.steps) == 19
    assert np.allclose(s5.waypoints_km[:, 0], sc.waypoint_x())
    assert s5.planned_min_clearance_km > 0.0
    # an independent re-check: dense sampling of every segment against the true motion
    for i in range(19):
        s = np.linspace(0, 1, 2001)[:, None]
        p = s5.waypoints_km[i] + s * (s5.waypoints_km[i + 1] - s5.waypoints_km[i])
        t = s5.times_s[i] + s[:, 0] * (s5.times_s[i + 1] - s5.times_s[i])
        for j in range(sc.n_obstacles):
            c = sc.center_km[j] + np.outer(t, sc.velocity_kmps[j])
            assert np.linalg.norm(p - c, axis=1).min() > sc.radius_km[j]
    assert s5.path_length_km > sc.straight_line_km()


def test_step_records(s5):
    for st in s5.steps[:-1]:
        assert not st.forced and st.n_evals == 5000 and st.chosen >= 0
        assert np.array_equal(st.point_km, st.archive_km[st.chosen])
        if st.feasible:
            assert st.archive_feasible[st.chosen] and 0 <= st.closeness <= 1
        else:
            assert not st.archive_feasible.any()
    last = s5.steps[-1]
    assert last.forced and last.n_evals == 0 and np.allclose(last.point_km, s5.scenario.goal_km)
    # arrival times follow the cruise speed along the planned polyline
    seg = np.linalg.norm(np.diff(s5.waypoints_km, axis=0), axis=1)
    assert np.allclose(np.diff(s5.times_s), seg / 0.02)
    assert s5.n_evals == 18 * 5000


def test_same_seed_same_plan(s5):
    again = plan()
    assert np.array_equal(again.waypoints_km, s5.waypoints_km)
    for a, b in zip(again.steps, s5.steps, strict=True):
        assert np.array_equal(a.archive_f, b.archive_f)
    other = plan(run=1)
    assert not np.array_equal(other.waypoints_km, s5.waypoints_km)


def test_planned_clearance_is_the_swept_minimum(s5):
    sc = s5.scenario
    w, t = s5.waypoints_km, s5.times_s
    d = np.array([closest_approach(w[i], w[i + 1][None], t[i], t[i + 1], sc.center_km,
                                   sc.velocity_kmps)[0] for i in range(19)])
    assert np.isclose(s5.planned_min_clearance_km, (d - sc.radius_km).min())


def test_choose_falls_back_to_the_least_violating_member():
    f = np.array([[3.0, 0.1], [1.0, 0.5], [2.0, 0.2]])
    k, c, ok = choose(f, np.array([0.3, 0.1, 0.1]))
    assert (k, ok) == (1, False) and np.isnan(c)
    k, c, ok = choose(f, np.array([0.3, -0.1, -0.2]))
    assert ok and k in (1, 2)


@pytest.mark.parametrize("algorithm", list(REGISTRY))
def test_every_algorithm_plans_and_flies_scenario_5(algorithm):
    """Issue 4's acceptance: status done, tracking RMS under 1 m with feed-forward, no obstacle
    entered, and the flown clearance re-checked independently from the 2 Hz log."""
    p = plan(algorithm=algorithm)
    assert p.reached_goal and p.planned_min_clearance_km > 0
    sc = p.scenario
    flight = fly(p.waypoints_km, sc.obstacles(), schedule_s=p.times_s, hold_s=p.holds_s)
    m = flight.metrics
    assert m["status"] == "done"
    assert max(m["rms_x_m"], m["rms_y_m"], m["rms_z_m"]) < 1.0
    assert m["collisions_flown"] == 0 and m["flown_min_clearance_km"] > 0
    log = flight.log
    pos = np.column_stack([log["x_m"], log["y_m"], log["z_m"]]) * 1e-3
    dense = min(float(np.min(np.linalg.norm(pos - (sc.center_km[j] + np.outer(
        log["t_s"], sc.velocity_kmps[j])), axis=1)) - sc.radius_km[j])
        for j in range(sc.n_obstacles))
    # the log can only miss the minimum by what drone and sphere close in half a sample
    half_s = 0.5 / SimConfig().log_hz
    closing_kmps = 0.025 + float(np.max(np.linalg.norm(sc.velocity_kmps, axis=1)))
    assert (m["flown_min_clearance_km"] - 1e-9 <= dense
            <= m["flown_min_clearance_km"] + closing_kmps * half_s)


def test_the_drone_flies_at_the_speed_the_planner_times():
    """One cruise speed: a world that cruises at 12 m/s times its waypoints at 12 m/s (slower
    only where the vehicle cannot hold it), and the flight of that plan arrives when the plan
    says, not at the flight's own default of 20 m/s."""
    from pipeline.config import config_from_dict
    from pipeline.tasks import mission_specs, run_mission

    cfg = config_from_dict({"name": "speed", "seed": 1, "scenarios": ["s1"],
                            "algorithms": ["momvo"], "runs": 1, "pop_size": 10,
                            "iterations": 5, "world": {"cruise_speed_mps": 12.0}}, "speed.toml")
    tables = run_mission(mission_specs(cfg)[0])
    row = tables["missions"].to_pylist()[0]
    speeds = tables["steps"]["speed_mps"].to_numpy()
    assert speeds.max() == 12.0 and np.mean(speeds == 12.0) > 0.5
    planned = row["planned_arrival_s"]
    assert planned >= 1e3 * row["path_length_km"] / 12.0
    assert row["flight_time_s"] == pytest.approx(planned, rel=0.05)
