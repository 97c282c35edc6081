"""verify's flown clearance, recomputed from the logged trajectory, against the kernel's value at
the simulation rate (issue 27: the log at 2 Hz, the recomputation within 1 m)."""

from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest

from dynamics import fly
from dynamics.params import SimConfig
from pipeline.config import load_config
from pipeline.seeds import mission_entropy, step_rng
from pipeline.tasks import trajectory_table
from pipeline.verify import FlightLimits, _clearances, _flown_clearance, flown_tolerance_km
from planner.mission import plan_mission
from planner.world import find_scenario

ROOT = Path(__file__).resolve().parents[1]


def _flight(sid: str, **options):
    cfg = load_config(ROOT / "configs" / "paper.toml")
    e = mission_entropy(cfg.seed, sid, "momvo", 0)
    p = plan_mission(find_scenario(sid), "momvo", step_rng=lambda k, a: step_rng(e, k, a),
                     pop_size=cfg.pop_size, iterations=cfg.iterations)
    sc = p.scenario
    f = fly(p.waypoints_km, sc.obstacles(), schedule_s=p.times_s, hold_s=p.holds_s, **options)
    return sc, f, trajectory_table(0, f.log)


@pytest.fixture(scope="module", params=["s1", "s5"])
def flown(request):
    return _flight(request.param)


def test_the_log_is_at_the_default_rate(flown):
    _, _, traj = flown
    gaps = np.diff(traj["t_s"].to_numpy())[:-1]  # the last row is the final state
    np.testing.assert_allclose(gaps, 1.0 / SimConfig().log_hz, atol=1e-9)


def test_recomputed_clearance_is_within_1_m_and_the_bound(flown):
    sc, f, traj = flown
    kernel = f.metrics["flown_min_clearance_km"]
    recomputed = _flown_clearance(traj, sc)
    tol = flown_tolerance_km(traj, f.metrics, sc, FlightLimits.paper())
    assert abs(recomputed - kernel) <= min(tol, 1e-3)
    # the segments between rows reach closer than the rows alone, never farther
    assert recomputed <= _sample_clearance(traj, sc) + 1e-12


def _sample_clearance(traj: pa.Table, sc) -> float:
    t = traj["t_s"].to_numpy()
    p = np.column_stack([traj[k].to_numpy().astype(float) for k in ("x_m", "y_m", "z_m")]) * 1e-3
    c = (sc.center_km[None] + sc.velocity_kmps[None] * t[:, None, None]
         + 0.5 * sc.accel_kmps2[None] * t[:, None, None] ** 2)
    return float((np.linalg.norm(p[:, None] - c, axis=2) - sc.radius_km[None]).min())


def test_the_bound_holds_at_every_log_rate():
    """At 1 Hz the rows are far apart; the bound grows as h^2 and still covers the error; at
    the simulation rate (100 Hz) the recomputation is the kernel's own minimum."""
    for hz in (1.0, 100.0):
        sc, f, traj = _flight("s5", log_hz=hz)
        gap = abs(_flown_clearance(traj, sc) - f.metrics["flown_min_clearance_km"])
        assert gap <= flown_tolerance_km(traj, f.metrics, sc, FlightLimits.paper())
        if hz == 100.0:
            assert gap <= 1e-6


def test_a_clearance_beyond_the_bound_is_reported(flown):
    sc, f, traj = flown
    tol = flown_tolerance_km(traj, f.metrics, sc, FlightLimits.paper())
    steps = pa.table({"step": pa.array([1], pa.int32()), "x_km": [sc.goal_km[0]],
                      "y_km": [sc.goal_km[1]], "z_km": [sc.goal_km[2]], "t_s": [1.0],
                      "hold_s": [0.0]})  # a plan to read; its clearance is not under test
    for off, reported in ((0.5, False), (-0.5, False), (1.5, True), (-1.5, True)):
        m = {**f.metrics, "flown_min_clearance_km": f.metrics["flown_min_clearance_km"]
             + off * tol, "planned_min_clearance_km": 0.0}
        tables = {"missions": pa.Table.from_pylist([m]), "steps": steps, "trajectories": traj}
        lines = _clearances("m", tables, sc, FlightLimits.paper())
        assert any("flown clearance" in line for line in lines) == reported
