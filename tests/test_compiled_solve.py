"""A solve against the waypoint kernel runs compiled (planner.optimizers.compiled); the oracle is
the same algorithm stepped from Python, which must give the very same run: archive, objectives,
evaluations, the generator's state after it, what an observer sees, and the errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from planner.optimizers import REGISTRY, VARIANTS, minimize
from planner.optimizers.driver import BudgetExceeded
from planner.problem import SpeedEnvelope, WaypointProblem
from planner.world import find_scenario

EVERY = [(name, variant) for name in REGISTRY for variant in VARIANTS]


def problems() -> dict[str, WaypointProblem]:
    """The first step of scenario 5, a later step that also constrains the leg to the goal on
    a climbing speed envelope, and the segment constraint."""
    sc = find_scenario("s5")
    x = sc.waypoint_x()
    first = WaypointProblem(sc, sc.start_km, sc.initial_heading(), float(x[1]), 0.0)
    envelope = SpeedEnvelope(np.linspace(-1.0, 1.0, 9), np.linspace(9.0, 20.0, 9))
    late = WaypointProblem(sc, np.array([x[-3], 1.0, 0.6]), np.array([1.0, 0.1, 0.0]),
                           float(x[-2]), 700.0, check_goal_leg=True, envelope=envelope)
    segment = dataclasses.replace(
        sc, world=dataclasses.replace(sc.world, constraint="segment"))
    flat = WaypointProblem(segment, sc.start_km, sc.initial_heading(), float(x[1]), 0.0)
    return {"first": first, "late": late, "segment": flat}


PROBLEMS = problems()


def solve(name, variant, pb, seed, python: bool, observe=None, iterations=40, **params):
    rng = np.random.default_rng(seed)
    original = REGISTRY[name]
    if python:
        REGISTRY[name] = dataclasses.replace(original, compiled=None)
    try:
        res = minimize(name, pb, pb.lower, pb.upper, pop_size=20, iterations=iterations,
                       rng=rng, variant=variant, observe=observe, **params)
    finally:
        REGISTRY[name] = original
    return res, rng.bit_generator.state


@pytest.mark.parametrize("name, variant", EVERY)
@pytest.mark.parametrize("which", list(PROBLEMS))
def test_a_compiled_solve_is_the_python_steps_bit_for_bit(name, variant, which):
    assert PROBLEMS[which].compiled_args is not None and REGISTRY[name].compiled is not None
    for seed in (0, 1):
        got, state = solve(name, variant, PROBLEMS[which], seed, python=False)
        want, want_state = solve(name, variant, PROBLEMS[which], seed, python=True)
        assert got.n_evals == want.n_evals
        assert np.array_equal(got.X, want.X) and np.array_equal(got.F, want.F)
        assert state == want_state  # the same draws, no more, no fewer


@pytest.mark.parametrize("name, variant", EVERY)
def test_an_observer_sees_the_same_steps_and_only_those_it_wants(name, variant):
    def recorder(seen):
        def observe(t, steps, n_evals, X, F):
            seen.append((t, steps, n_evals, X.copy(), F.copy()))
        observe.wants = lambda t, steps: t % 7 == 0 or t == steps
        return observe

    got, want = [], []
    solve(name, variant, PROBLEMS["first"], 3, python=False, observe=recorder(got))
    solve(name, variant, PROBLEMS["first"], 3, python=True, observe=recorder(want))
    assert [s[:3] for s in got] == [s[:3] for s in want]
    assert got and all(t % 7 == 0 or t == steps for t, steps, *_ in got)
    for a, b in zip(got, want, strict=True):
        assert np.array_equal(a[3], b[3]) and np.array_equal(a[4], b[4])


@pytest.mark.parametrize("name", list(REGISTRY))
def test_a_cap_the_compiled_run_would_pass_raises_as_the_python_steps_do(name, monkeypatch):
    from planner.optimizers import driver

    monkeypatch.setattr(driver, "budget_cap", lambda *a: 150)
    messages = []
    for python in (False, True):
        with pytest.raises(BudgetExceeded) as e:
            solve(name, "reference", PROBLEMS["first"], 0, python=python)
        messages.append(str(e.value))
    assert messages[0] == messages[1]


@pytest.mark.parametrize("name", list(REGISTRY))
def test_a_non_finite_objective_raises_as_the_python_steps_do(name):
    pb = WaypointProblem(**{f.name: getattr(PROBLEMS["first"], f.name)
                            for f in dataclasses.fields(WaypointProblem)})
    args = list(pb.compiled_args)
    args[13] = np.inf  # mu: inf * 0 is NaN wherever no constraint is violated
    pb.__dict__["_kernel_args"] = tuple(args)
    messages = []
    for python in (False, True):
        with pytest.raises(FloatingPointError) as e:
            solve(name, "reference", pb, 0, python=python)
        messages.append(str(e.value))
    assert messages[0] == messages[1] and "NaN or infinite" in messages[0]
