"""planner.problem.first_step_problem is the problem a mission's first solve builds, under every
world setting (the benchmarks and the reference front build step 1 with it)."""

from dataclasses import replace

import numpy as np
import pytest

from planner import mission
from planner.problem import SpeedEnvelope, first_step_problem
from planner.world import find_scenario

# fixed unit-box points: corners, centre and a spread of interior points
POINTS = np.vstack([[[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0], [0.5, 0.5]],
                    np.random.default_rng(2026).random((40, 2))])

WORLDS = {
    "default": {},
    "heading goal": {"initial_heading": "goal"},
    "heading vector": {"initial_heading": (0.3, -0.5, 0.2)},
    "three waypoints": {"n_waypoints": 3},  # step 1 is the last free step: the goal leg counts
    "three waypoints, heading goal": {"n_waypoints": 3, "initial_heading": "goal"},
    "constraint paper": {"constraint": "paper"},
    "constraint segment": {"constraint": "segment"},
    "margin and penalty": {"margin_km": 0.4, "penalty_mu": 50.0, "radius_km": 2.0},
    "box and speed": {"box_margin_km": 1.0, "z_range_km": (0.2, 3.0), "cruise_speed_mps": 35.0},
}
ENVELOPES = {"cruise": None,
             "climb-dependent": SpeedEnvelope(np.linspace(-1.0, 1.0, 5),
                                              np.array([8.0, 12.0, 20.0, 16.0, 10.0]))}


class _FirstSolve(Exception):
    """Stops the mission at its first solve, carrying the problem it was given."""

    def __init__(self, problem):
        super().__init__()
        self.problem = problem


def mission_first_problem(scenario, envelope, monkeypatch):
    def capture(algorithm, problem, *args, **kwargs):
        raise _FirstSolve(problem)

    monkeypatch.setattr(mission, "minimize", capture)
    with pytest.raises(_FirstSolve) as stopped:
        mission.plan_mission(scenario, "momvo", step_rng=lambda k, a: np.random.default_rng(0),
                             envelope=envelope)
    return stopped.value.problem


@pytest.mark.parametrize("envelope", ENVELOPES, ids=list(ENVELOPES))
@pytest.mark.parametrize("world", WORLDS, ids=list(WORLDS))
@pytest.mark.parametrize("sid", ["s2", "s5"])
def test_builder_is_the_missions_first_step(sid, world, envelope, monkeypatch):
    base = find_scenario(sid)
    sc = replace(base, world=replace(base.world, **WORLDS[world]))
    built = first_step_problem(sc, ENVELOPES[envelope])
    flown = mission_first_problem(sc, ENVELOPES[envelope], monkeypatch)
    for got, want in zip(built(POINTS), flown(POINTS), strict=True):
        np.testing.assert_array_equal(got, want)
    a, b = built.evaluate(POINTS), flown.evaluate(POINTS)
    for field in ("points_km", "t_next_s", "f", "g", "phi"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)
    # the goal leg is constrained exactly when step 1 is the last free step
    assert a.g.shape[1] == sc.n_obstacles * (2 if sc.world.n_waypoints == 3 else 1)


def test_goal_heading_turns_nothing_towards_the_goal():
    """Closed form: with heading "goal", a candidate on the start-goal line has turning angle
    f2 = 0 (the vector heading (1, 0, 0) turns it by the line's angle to the x axis)."""
    s5 = find_scenario("s5")  # start and goal at ground level: the box reaches below them
    base = replace(s5, world=replace(s5.world, z_range_km=(-1.0, 6.0)))
    sc = replace(base, world=replace(base.world, initial_heading="goal"))
    pb = first_step_problem(sc)
    line = sc.goal_km - sc.start_km
    x2 = sc.waypoint_x()[1]
    on_line = sc.start_km + (x2 - sc.start_km[0]) / line[0] * line
    U = pb.to_unit(on_line)
    assert np.all((U >= 0.0) & (U <= 1.0))
    assert pb.evaluate(U).f[0, 1] == pytest.approx(0.0, abs=1e-7)
    along_x = first_step_problem(base).evaluate(U).f[0, 1]
    assert along_x == pytest.approx(np.arccos(line[0] / np.linalg.norm(line)), rel=1e-9)
