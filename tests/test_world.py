"""Scenarios: Table 1 verbatim, obstacle motion, and one clear error per bad input."""

import math
from pathlib import Path

import numpy as np
import pytest

from planner.world import ConfigError, find_scenario, load_scenario, scenario_from_dict

ROOT = Path(__file__).resolve().parent.parent

# Table 1 as printed: (start, goal, number of obstacles, first centre, last speed)
TABLE1 = {
    "s1": ([0, 0, 0], [9, 8, 0], 5, [5, 5, 2], [-2, 2, -2]),
    "s2": ([1, 2, 0], [10, 10, 0], 7, [1, 3, 1], [1, -1, 2]),
    "s3": ([1, 2, 0], [15, 10, 0], 10, [2, 3, 1], [3, 0.5, 2]),
    "s4": ([2, 4, 0], [16, 13, 0], 12, [1, 3, 1], [1, 2, 3]),
    "s5": ([0, 4, 0], [16, 15, 0], 15, [1, 4, 1], [1, 1, 2]),
}


@pytest.mark.parametrize("sid", sorted(TABLE1))
def test_table1_verbatim(sid):
    start, goal, m, c0, v_last = TABLE1[sid]
    sc = find_scenario(sid)
    assert sc.start_km.tolist() == start and sc.goal_km.tolist() == goal
    assert sc.n_obstacles == m and sc.center_km[0].tolist() == c0
    # speeds are read as m/s (docs/design.md section 2): km/s in the store
    assert np.allclose(sc.velocity_kmps[-1], np.array(v_last) * 1e-3)
    assert np.all(sc.radius_km == 1.25)
    assert sc.world.constraint == "swept" and sc.world.n_waypoints == 20


def test_straight_line_bounds_match_the_paper_errata():
    expected = {"s1": math.sqrt(145), "s2": math.sqrt(145), "s3": math.sqrt(260),
                "s4": math.sqrt(277), "s5": math.sqrt(377)}
    for sid, d in expected.items():
        assert find_scenario(sid).straight_line_km() == pytest.approx(d, abs=1e-12)


def test_motion_is_exact_kinematics():
    sc = find_scenario("s1", {"velocity_unit": "km/s"})
    data = {"id": "x", "start_km": [0, 0, 0], "goal_km": [5, 0, 0],
            "obstacles": {"center_km": [[3, 3, 3]], "speed": [[1, 2, 3]],
                          "accel": [[0.5, 0, -1]]}, "world": {"velocity_unit": "km/s"}}
    acc = scenario_from_dict(data, "inline")
    t = 4.0
    assert np.allclose(acc.centers_at(t), [[3 + 4 + 0.5 * 0.5 * 16, 3 + 8, 3 + 12 - 8]])
    assert np.allclose(sc.centers_at(2.0), sc.center_km + 2.0 * sc.velocity_kmps)
    assert not sc.center_km.flags.writeable


def test_box_and_waypoints():
    sc = find_scenario("s5")
    lo, hi = sc.box_km()
    assert lo.tolist() == [1.0, 0.005] and hi.tolist() == [18.0, 6.0]
    x = sc.waypoint_x()
    assert len(x) == 20 and x[0] == 0 and x[-1] == 16 and np.allclose(np.diff(x), 16 / 19)


def _base():
    return {"id": "t", "start_km": [0.0, 0.0, 0.0], "goal_km": [9.0, 8.0, 0.0],
            "obstacles": {"center_km": [[5, 5, 2], [3, 3, 2]], "speed": [[4, -2, 1], [2, 2, 2]]}}


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.pop("goal_km"), "goal_km: missing field"),
    (lambda d: d["obstacles"]["speed"].__setitem__(1, [3, 0.5, 0, 2]),
     "obstacles.speed[1]: expected 3 values, got 4"),
    (lambda d: d["obstacles"]["center_km"].__setitem__(0, [5, float("nan"), 2]),
     "obstacles.center_km[0][1]: nan is not finite"),
    (lambda d: d.__setitem__("start_km", [0, float("inf"), 0]), "start_km[1]: inf is not finite"),
    (lambda d: d["obstacles"].__setitem__("radius_km", [1.0, -1.0]),
     "obstacles.radius_km[1]: must be > 0"),
    (lambda d: d.__setitem__("world", {"radius_km": 0}), "world.radius_km: must be > 0"),
    (lambda d: d.__setitem__("goal_km", [0, 8, 0]), "start and goal have the same x"),
    (lambda d: d["obstacles"]["center_km"].__setitem__(0, [0.5, 0.5, 0]),
     "start_km: the start lies inside obstacle 0"),
    (lambda d: d.__setitem__("world", {"constraint": "sweep"}),
     "world.constraint: 'sweep' is not allowed (allowed: swept, segment, paper)"),
    (lambda d: d.__setitem__("world", {"speed": 3}), "world.speed: unknown field"),
    (lambda d: d["obstacles"]["speed"].pop(), "obstacles.speed: 1 rows for 2 obstacles"),
])
def test_bad_input_names_the_field(mutate, message):
    data = _base()
    mutate(data)
    with pytest.raises(ConfigError) as e:
        scenario_from_dict(data, "bad.toml")
    assert str(e.value).startswith("bad.toml: ") and message in str(e.value)


def test_bad_file_from_disk(tmp_path):
    p = tmp_path / "s9.toml"
    p.write_text((ROOT / "scenarios" / "s3.toml").read_text().replace("[3, 0.5, 2]",
                                                                       "[3, 0.5, 0, 2]"))
    with pytest.raises(ConfigError, match=r"s9.toml: obstacles.speed\[9\]: expected 3"):
        load_scenario(p)
    p.write_text("id = [")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_scenario(p)
