"""docs/optimizers.md, "Adding an optimizer", followed step by step with a toy algorithm: a
(1 + N) search that samples N points around the archive's least-f1 member.  Registered as the
recipe says, it runs through ``minimize`` on a plain Python objective and, compiled, on the
waypoint problem; the oracle is the same draws replayed by a plain-numpy re-implementation
(brute-force archive, no numba, no driver), which both paths must match bit for bit."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pytest
from numba import njit

from configmodel import Validated, param
from planner.optimizers import REGISTRY, compiled, minimize
from planner.optimizers.archive import dominance
from planner.optimizers.archive.dominance import KEEP_EVERY_COPY, Archive
from planner.optimizers.driver import Algorithm, Run
from planner.reference_front import first_step_problem
from planner.world import find_scenario
from planner.zdt import zdt1

FIRST = 1  # the duplicate rule "first" (archive.DUPLICATES)


# --- the recipe's steps 1-2: parameters and presets --------------------------------------


@dataclass(frozen=True)
class ToyParams(Validated):
    spread: float = param(0.2, range=(0.0, 1.0), doc="sampling width as a share of the box")


PRESETS = {"reference": ToyParams(), "clean": ToyParams(spread=0.1)}


# --- steps 3-5: the state, start, tell, ask, solve (the output: the archive A) ---------


class State(NamedTuple):
    A: Archive
    lower: np.ndarray
    upper: np.ndarray
    spread: float
    T: int


def start(run: Run, X0: np.ndarray) -> tuple[State, np.ndarray]:
    return State(dominance.empty(X0.shape[1]), run.lower, run.upper, run.params.spread,
                 run.iterations), X0


@njit(cache=True, inline="always")
def tell(s, t, X, F, C):
    A = dominance.merge(s.A, X, F, C, FIRST, KEEP_EVERY_COPY)
    return State(A, s.lower, s.upper, s.spread, s.T), X.size if t < s.T else 0, 0


@njit(cache=True, inline="always")
def ask(s, t, u, z):
    D = s.lower.shape[0]
    best = s.A.X[s.A.order[0]]  # the least f1 (then f2, then the earliest)
    U = u.reshape((u.shape[0] // D, D))
    X = np.minimum(np.maximum(best + s.spread * (U - 0.5) * (s.upper - s.lower), s.lower),
                   s.upper)
    return s, X


@njit(cache=True)
def solve(state, X, t0, t1, rng, args, violation, cap):  # the driver's loop, compiled
    return compiled.loop(tell, ask, state, X, t0, t1, rng, args, violation, cap)


# --- steps 6-7: the budget (N T, the default) and the registry entry ---------------------

ALGORITHM = Algorithm("toy", "Toy", ToyParams, PRESETS, start, tell, ask, solve)


# ------------------------------------------------------------------------------------------


def oracle(fun, lower, upper, N, T, seed, spread):
    """The toy by hand: every draw in the order the recipe's loop makes it, the archive as the
    non-dominated set of every point evaluated so far (earliest copy kept, evaluation order)."""
    rng = np.random.default_rng(seed)
    X = lower + rng.random((N, len(lower))) * (upper - lower)
    seen_X, seen_F = np.empty((0, len(lower))), np.empty((0, 2))
    for t in range(1, T + 1):
        F = fun(X)
        F = np.asarray(F[0] if isinstance(F, tuple) else F, dtype=float)  # (F, cv): F alone
        seen_X, seen_F = np.vstack([seen_X, X]), np.vstack([seen_F, F])
        keep = [i for i in range(len(seen_F))
                if not any((np.all(seen_F[j] <= seen_F[i]) and np.any(seen_F[j] < seen_F[i]))
                           or (j < i and np.array_equal(seen_F[j], seen_F[i]))
                           for j in range(len(seen_F)))]
        AX, AF = seen_X[keep], seen_F[keep]
        if t < T:
            best = AX[np.lexsort((np.arange(len(AF)), AF[:, 1], AF[:, 0]))[0]]
            U = rng.random((N, len(lower)))
            X = np.minimum(np.maximum(best + spread * (U - 0.5) * (upper - lower), lower),
                           upper)
    return AX, AF, rng.bit_generator.state


@pytest.fixture
def toy(monkeypatch):
    """The recipe's one line in the registry, for this test only; counts the compiled calls."""
    calls = []

    def counted(*args):
        calls.append(args[2:4])
        return solve(*args)

    monkeypatch.setitem(REGISTRY, "toy", dataclasses.replace(ALGORITHM, compiled=counted))
    return calls


def run_toy(fun, lower, upper, variant, seed, N=12, T=15, python=False):
    if python:
        REGISTRY["toy"] = dataclasses.replace(REGISTRY["toy"], compiled=None)
    rng = np.random.default_rng(seed)
    res = minimize("toy", fun, lower, upper, pop_size=N, iterations=T, rng=rng, variant=variant)
    return res, rng.bit_generator.state


@pytest.mark.parametrize("variant", ["reference", "clean"])
def test_the_toy_on_a_python_objective_is_its_numpy_oracle(toy, variant):
    lower, upper = np.zeros(3), np.ones(3)
    res, state = run_toy(zdt1, lower, upper, variant, seed=4)
    X, F, want_state = oracle(zdt1, lower, upper, 12, 15, 4, PRESETS[variant].spread)
    assert toy == [(1, 15)]  # the compiled loop calls the Python objective back
    assert np.array_equal(res.X, X) and np.array_equal(res.F, F)
    assert res.n_evals == 12 * 15 and state == want_state
    assert res.params == {"spread": PRESETS[variant].spread}


@pytest.mark.parametrize("variant", ["reference", "clean"])
def test_the_toy_compiled_on_the_waypoint_problem_is_its_python_loop_and_its_oracle(toy,
                                                                                  variant):
    pb = first_step_problem(find_scenario("s5"))
    got, state = run_toy(pb, pb.lower, pb.upper, variant, seed=7)
    assert toy == [(1, 15)]  # one compiled call for the whole run
    want, want_state = run_toy(pb, pb.lower, pb.upper, variant, seed=7, python=True)
    assert np.array_equal(got.X, want.X) and np.array_equal(got.F, want.F)
    assert got.n_evals == want.n_evals == 12 * 15 and state == want_state
    X, F, oracle_state = oracle(pb, pb.lower, pb.upper, 12, 15, 7, PRESETS[variant].spread)
    assert np.array_equal(got.X, X) and np.array_equal(got.F, F) and state == oracle_state


def test_the_toy_is_refused_like_every_algorithm(toy):
    with pytest.raises(Exception, match="toy: spread"):
        minimize("toy", zdt1, np.zeros(2), np.ones(2), pop_size=4, iterations=2,
                 rng=np.random.default_rng(0), spread=2.0)
