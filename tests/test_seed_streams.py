"""Each solve of a step draws its own stream (docs/design.md section 4, pipeline.seeds).

The fallbacks' re-solves (``resolve``, ``wait``) are keyed by (step, attempt): a re-solve that
replayed its step's first stream would search the same points again and waste its budget.
The oracle is numpy's own ``SeedSequence`` with the spawn keys the design names.
"""

import numpy as np

from pipeline.seeds import mission_entropy, step_rng
from planner.mission import plan_mission
from planner.optimizers import minimize
from planner.problem import WaypointProblem
from planner.world import scenario_from_dict

ENTROPY = mission_entropy(20260101, "s1", "momvo", 0)
N, T = 10, 6


def blocked(**world):
    """A sphere that covers the whole first leg's box: no solve of step 1 is feasible, so the
    resolve fallback runs all its re-solves."""
    return scenario_from_dict({
        "id": "blocked", "start_km": [0.0, 0.0, 0.3], "goal_km": [4.0, 0.0, 0.3],
        "obstacles": {"center_km": [[2.0, 0.0, 0.3]], "speed": [[0.0, 0.0, 0.0]],
                      "radius_km": [1.0]},
        "world": {"n_waypoints": 3, "box_margin_km": 0.3, "z_range_km": [0.005, 0.6],
                  **world},
    }, "blocked.toml")


def first_draws(rng: np.random.Generator, n: int = 8) -> np.ndarray:
    return rng.random(n)


def test_the_first_solve_keeps_the_step_stream_and_each_attempt_has_its_own():
    for step in (1, 2, 17):
        oracle = np.random.SeedSequence(ENTROPY, spawn_key=(step,))
        first = first_draws(step_rng(ENTROPY, step))
        assert np.array_equal(first, np.random.Generator(np.random.PCG64(oracle)).random(8))
        assert np.array_equal(first, first_draws(step_rng(ENTROPY, step, 0)))
        draws = [first_draws(step_rng(ENTROPY, step, a)) for a in range(4)]
        for a in range(1, 4):
            keyed = np.random.SeedSequence(ENTROPY, spawn_key=(step, a))
            assert np.array_equal(draws[a], np.random.Generator(np.random.PCG64(keyed)).random(8))
        assert len({d.tobytes() for d in draws}) == 4  # no attempt replays another


def test_attempt_streams_are_not_another_steps_streams():
    seen = {first_draws(step_rng(ENTROPY, s, a)).tobytes() for s in range(1, 6)
            for a in range(3)}
    assert len(seen) == 15


def test_every_resolve_of_a_blocked_step_asks_for_a_new_attempt_and_gets_a_new_stream():
    asked: list[tuple[int, int]] = []
    states: list[dict] = []

    def keyed(k: int, attempt: int) -> np.random.Generator:
        asked.append((k, attempt))
        rng = step_rng(ENTROPY, k, attempt)
        states.append(rng.bit_generator.state)
        return rng

    p = plan_mission(blocked(fallback=["resolve"], resolve_max=3), "momvo", pop_size=N,
                     iterations=T, variant="clean", step_rng=keyed)
    assert p.steps[0].attempts == 4 and not p.steps[0].feasible
    assert asked == [(1, 0), (1, 1), (1, 2), (1, 3)]
    assert len({repr(s["state"]) for s in states}) == 4


def test_a_resolve_explores_other_points_than_the_first_solve():
    """The same problem and budget from the attempt-1 stream evaluates other points; from the
    attempt-0 stream it evaluates the first solve's points again, bit for bit."""
    sc = blocked()
    problem = WaypointProblem(sc, sc.start_km, sc.initial_heading(),
                              float(sc.waypoint_x()[1]), 0.0)

    def evaluated(attempt: int) -> list[np.ndarray]:
        seen: list[np.ndarray] = []

        def recording(U: np.ndarray):  # a plain objective: the optimizer calls it per batch
            seen.append(np.array(U))
            return problem(U)

        minimize("momvo", recording, problem.lower, problem.upper, pop_size=N, iterations=T,
                 rng=step_rng(ENTROPY, 1, attempt), variant="clean")
        return seen

    first, again, resolve = evaluated(0), evaluated(0), evaluated(1)
    assert len(first) == len(resolve) > 1
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    points = {tuple(x) for batch in first for x in batch}
    other = {tuple(x) for batch in resolve for x in batch}
    assert not np.array_equal(first[0], resolve[0])  # another initial population
    assert len(points & other) < 0.1 * len(other)  # (the box's clamped corners may recur)
