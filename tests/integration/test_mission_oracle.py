"""A whole mission's stored numbers against the geometry, recomputed independently.

For every step of every mission of a small study of all five algorithms, this test rebuilds
from the stored waypoints, planned times, holds and leg speeds, and from the manifest's obstacle
motion alone: f1 (Eq. 1), f2 (the turning angle between the two legs that meet at the previous
waypoint), the arrival time, and the constraint value (the swept closest approach of each leg,
and of the forced leg at the last free step, as g = (S^2 - d^2) / S^2 with S = R + margin).
The code under test is not used: the closest approach is solved here in closed form.
"""

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from dynamics import speed_envelope
from pipeline.config import config_from_dict
from pipeline.runner import run_study

ALGORITHMS = ["momvo", "mssa", "mogwo", "mopso", "nsga2"]


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    out = tmp_path_factory.mktemp("oracle")
    cfg = config_from_dict({"name": "oracle", "seed": 11, "scenarios": ["s1", "s5"],
                            "algorithms": ALGORITHMS, "runs": 1, "pop_size": 20,
                            "iterations": 20, "world": {"fallback": ["wait", "resolve"]}},
                           "oracle.toml")
    summary = run_study(cfg, out, executor="serial")
    assert not summary.failed
    return out


def min_distance(p0, p1, t0, t1, c0, v):
    """Smallest distance between a point moving uniformly p0 -> p1 over [t0, t1] and a
    sphere centre moving as c0 + v t: the relative motion is linear, so the minimiser of
    |r0 + w s| over s in [0, 1] is the clamped vertex of a parabola."""
    r0 = p0 - (c0 + v * t0)
    w = (p1 - p0) - v * (t1 - t0)
    ww = float(w @ w)
    s = 0.0 if ww == 0.0 else min(max(-float(r0 @ w) / ww, 0.0), 1.0)
    return float(np.linalg.norm(r0 + w * s))


def angle(a, b):
    cos = float(a @ b) / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(np.arccos(min(max(cos, -1.0), 1.0)))


@pytest.mark.parametrize("scenario", ["s1", "s5"])
@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_every_step_matches_the_geometry(store, scenario, algorithm):
    sc = json.loads((store / "manifest.json").read_text())["scenarios"][scenario]
    world = sc["world"]
    start, goal = np.array(sc["start_km"]), np.array(sc["goal_km"])
    c0, v = np.array(sc["center_km"]), np.array(sc["velocity_kmps"])
    assert not np.any(sc["accel_kmps2"])  # the closed form above assumes none
    safe = np.array(sc["radius_km"]) + world["margin_km"]
    sine, envelope = speed_envelope(cruise_speed_mps=world["cruise_speed_mps"])
    path = Path(store, "tables", "steps", f"scenario={scenario}", f"algorithm={algorithm}",
                "run=000.parquet")
    steps = pq.read_table(path).sort_by("step").to_pylist()
    assert [s["step"] for s in steps] == list(range(1, world["n_waypoints"]))
    prev, here, t_here = None, start, 0.0
    heading = np.array(world["initial_heading"], dtype=float)
    for k, s in enumerate(steps):
        nxt = np.array([s["x_km"], s["y_km"], s["z_km"]])
        leg = nxt - here
        length = float(np.linalg.norm(leg))
        # the leg's speed: the cruise speed, or the vehicle's envelope where it is slower
        expected_speed = min(world["cruise_speed_mps"],
                             float(np.interp(leg[2] / length, sine, envelope)))
        assert s["speed_mps"] == pytest.approx(expected_speed, rel=1e-12)
        depart = t_here + s["hold_s"]
        arrive = depart + 1e3 * length / s["speed_mps"]
        assert s["t_s"] == pytest.approx(arrive, rel=1e-12, abs=1e-9)
        if not s["forced"]:
            assert s["f1"] == pytest.approx(length + np.linalg.norm(goal - nxt), rel=1e-12)
        else:
            assert s["f1"] == pytest.approx(length, rel=1e-12)
            assert np.allclose(nxt, goal)
        turn_from = heading if prev is None else here - prev
        assert s["f2"] == pytest.approx(angle(turn_from, leg), abs=1e-9)
        g = [(S**2 - min_distance(here, nxt, depart, arrive, c0[j], v[j]) ** 2) / S**2
             for j, S in enumerate(safe)]
        if k == len(steps) - 2:  # the last free step also constrains the forced leg
            last = steps[-1]
            t_goal = arrive + 1e3 * np.linalg.norm(goal - nxt) / last["speed_mps"]
            g += [(S**2 - min_distance(nxt, goal, arrive, t_goal, c0[j], v[j]) ** 2) / S**2
                  for j, S in enumerate(safe)]
        assert s["max_g"] == pytest.approx(max(g), abs=1e-9)
        assert s["feasible"] == (s["max_g"] <= 0.0)
        prev, here, t_here = here, nxt, s["t_s"]
