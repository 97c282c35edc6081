"""A solve runs compiled (planner.optimizers.compiled), against the waypoint kernel or calling a
Python objective back; the oracle is the same algorithm stepped from Python, which must give the
very same run: archive, objectives, evaluations, the generator's state after it, what an
observer sees, and the errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from planner.optimizers import REGISTRY, VARIANTS, minimize
from planner.optimizers.driver import BudgetExceeded
from planner.problem import SpeedEnvelope, WaypointProblem
from planner.world import find_scenario
from planner.zdt import zdt1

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


def solve(name, variant, pb, seed, python: bool, observe=None, iterations=40, fun=None,
          box=None, **params):
    """One run of ``pb`` (or of the Python objective ``fun`` in ``box``), compiled or by the
    algorithm's kernels stepped from Python (``python``: its registry entry without
    ``compiled``)."""
    rng = np.random.default_rng(seed)
    original = REGISTRY[name]
    if fun is None:
        fun, lower, upper = pb, pb.lower, pb.upper
    else:
        lower, upper = box if box is not None else (np.zeros(2), np.ones(2))
    if python:
        REGISTRY[name] = dataclasses.replace(original, compiled=None)
    try:
        res = minimize(name, fun, lower, upper, pop_size=20, iterations=iterations,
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


def three_objectives(X):
    """A Python objective (no ``compiled_args``) with a violation: the compiled loop calls it
    back; the clean variants see the violation (constraint domination)."""
    X = np.clip(X, 0.0, 1.0)  # NSGA-II's reference mutants may leave the box
    F = np.column_stack([X[:, 0], 1.0 - np.sqrt(X[:, 0]) + X[:, 1], (X[:, 1] - 0.5) ** 2])
    return F, np.maximum(X[:, 0] + X[:, 1] - 1.5, 0.0)


@pytest.mark.parametrize("name, variant", EVERY)
@pytest.mark.parametrize("fun", [zdt1, three_objectives], ids=["zdt1", "three"])
def test_a_python_objective_called_back_from_the_compiled_loop_is_the_python_steps(
        name, variant, fun):
    box = (np.zeros(3), np.ones(3))

    class Counted:  # not a WaypointProblem: no compiled_args
        def __init__(self):
            self.calls = 0

        def __call__(self, X):
            self.calls += 1
            return fun(X)

    for seed in (0, 1):
        got, state = solve(name, variant, None, seed, python=False, box=box, fun=Counted())
        want, want_state = solve(name, variant, None, seed, python=True, box=box, fun=fun)
        assert got.n_evals == want.n_evals
        assert np.array_equal(got.X, want.X) and np.array_equal(got.F, want.F)
        assert state == want_state


@pytest.mark.parametrize("name", list(REGISTRY))
def test_a_python_objective_raises_through_the_compiled_loop_unchanged(name, monkeypatch):
    from planner.optimizers import driver

    class Refused(Exception):
        pass

    def refuse_late(X):
        if refuse_late.calls == 3:
            raise Refused("the objective's own error")
        refuse_late.calls += 1
        return zdt1(X)

    refuse_late.calls = 0
    with pytest.raises(Refused, match="the objective's own error"):
        solve(name, "reference", None, 0, python=False, fun=refuse_late)
    monkeypatch.setattr(driver, "budget_cap", lambda *a: 150)  # the Evaluator's cap holds too
    with pytest.raises(BudgetExceeded, match="exceed the cap 150"):
        solve(name, "reference", None, 0, python=False, fun=zdt1)


def test_an_objective_may_run_an_optimizer_itself():
    """The compiled loop calls back the innermost run's Evaluator: a nested run inside an
    objective neither sees nor disturbs the outer one's."""
    def inner_mean(X):
        res = minimize("mssa", zdt1, np.zeros(2), np.ones(2), pop_size=6, iterations=3,
                       rng=np.random.default_rng(9))
        return zdt1(X) + res.F.mean()

    shift = minimize("mssa", zdt1, np.zeros(2), np.ones(2), pop_size=6, iterations=3,
                     rng=np.random.default_rng(9)).F.mean()
    got, _ = solve("momvo", "clean", None, 2, python=False, fun=inner_mean, iterations=5)
    want, _ = solve("momvo", "clean", None, 2, python=True,
                    fun=lambda X: zdt1(X) + shift, iterations=5)
    assert np.array_equal(got.X, want.X) and np.array_equal(got.F, want.F)
