"""The random-search baseline (docs/optimizers.md section 14): its draws, its exact budget and
its output, the non-dominated set of everything it evaluated, against a brute force.  The
contract every optimizer keeps (bounds, determinism, parameters) is
tests/test_optimizer_contract.py's."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from oracles import archive_numpy as O
from zdt_baseline import ZDT1_FRONT, random_search_igd_plus

from analysis.metrics import igd_plus
from planner.optimizers import minimize
from planner.optimizers.archive import nondominated_mask
from planner.zdt import zdt1


class Counting:
    """The objective, keeping every batch it is asked to evaluate."""

    def __init__(self, fun):
        self.fun = fun
        self.batches: list[np.ndarray] = []

    def __call__(self, X):
        self.batches.append(X.copy())
        return self.fun(X)


def coarse(U: np.ndarray) -> np.ndarray:
    """ZDT1 rounded to 1/8: many identical vectors, the case the duplicate rule is about."""
    return np.round(zdt1(U) * 8.0) / 8.0


def constrained_brute(F: np.ndarray, cv: np.ndarray, duplicates: str) -> np.ndarray:
    """Deb's rule by definition: i survives iff no j has less violation, or equal violation
    and dominates i; then the duplicate rule among the survivors' identical vectors."""
    n = len(F)
    out = np.zeros(n, dtype=bool)
    for i in range(n):
        beaten = any(cv[j] < cv[i] or (cv[j] == cv[i] and O.dominates(F[j], F[i]))
                     for j in range(n) if j != i)
        if beaten:
            continue
        same = [j for j in range(n) if cv[j] == cv[i] and np.array_equal(F[j], F[i])]
        out[i] = duplicates == "keep" or same[0] == i
    return out


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), pop=st.integers(2, 25), iters=st.integers(1, 12),
       d=st.sampled_from([2, 3]), fun=st.sampled_from([zdt1, coarse]),
       duplicates=st.sampled_from(["first", "keep"]), variant=st.sampled_from(["reference",
                                                                                "clean"]))
def test_output_is_the_nondominated_set_of_every_evaluated_point(seed, pop, iters, d, fun,
                                                                  duplicates, variant):
    counting = Counting(fun)
    lower, upper = np.full(d, 0.2), np.full(d, 0.9)  # not the unit box: the draws are scaled
    res = minimize("random", counting, lower, upper, pop_size=pop, iterations=iters,
                   rng=np.random.default_rng(seed), variant=variant, duplicates=duplicates)
    X = np.concatenate(counting.batches)
    F = fun(X)
    keep = O.nondominated_brute(F, duplicates)
    # the same points in evaluation order, X and F paired
    np.testing.assert_array_equal(res.X, X[keep])
    np.testing.assert_array_equal(res.F, F[keep])
    # T batches of N, exactly N T evaluations, each batch uniform in the box from the run's
    # generator: the driver's initial population, then one draw per iteration
    assert [len(b) for b in counting.batches] == [pop] * iters
    assert res.n_evals == pop * iters
    rng = np.random.default_rng(seed)
    for batch in counting.batches:
        np.testing.assert_array_equal(batch, lower + rng.random((pop, d)) * (upper - lower))


def test_it_is_the_random_search_the_zdt_tests_measure_against():
    """5000 draws of one generator in batches of 50 are the 5000 draws of one call."""
    for seed in (0, 1, 2):
        res = minimize("random", zdt1, np.zeros(2), np.ones(2), pop_size=50, iterations=100,
                       rng=np.random.default_rng(seed))
        assert igd_plus(res.F, ZDT1_FRONT) == random_search_igd_plus(seed)


def test_every_optimizer_beats_it_on_zdt1():
    """A floor: at 50 x 100 the five optimizers' median IGD+ on ZDT1 is below random search's."""
    seeds = range(5)
    floor = np.median([random_search_igd_plus(s) for s in seeds])
    for name in ("momvo", "mssa", "mogwo", "mopso", "nsga2"):
        ours = [igd_plus(minimize(name, zdt1, np.zeros(2), np.ones(2), pop_size=50,
                                  iterations=100, rng=np.random.default_rng(s)).F, ZDT1_FRONT)
                for s in seeds]
        assert np.median(ours) < floor, name


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 40),
       duplicates=st.sampled_from(["first", "keep"]))
def test_constraint_domination_matches_its_definition(seed, n, duplicates):
    rng = np.random.default_rng(seed)
    F = rng.integers(0, 4, size=(n, 2)).astype(float)
    cv = rng.choice([0.0, 0.0, 0.5, 1.0], size=n)
    np.testing.assert_array_equal(nondominated_mask(F, duplicates, cv),
                                  constrained_brute(F, cv, duplicates))
    np.testing.assert_array_equal(nondominated_mask(F, duplicates, None),
                                  O.nondominated_brute(F, duplicates))


def _direct(variant: str, fun, pop: int, iters: int, seed: int):
    """A run through the driver, whose evaluator passes the violation on under constraint
    domination only, and the batches it evaluated."""
    counting = Counting(fun)
    r = minimize("random", counting, np.zeros(2), np.ones(2), pop_size=pop, iterations=iters,
                 rng=np.random.default_rng(seed), variant=variant)
    return r.X, r.F, np.concatenate(counting.batches)


def banded(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ZDT1 feasible only in the band |x1 - 0.6| <= 0.05, with a weak penalty whose optimum
    lies outside it."""
    cv = np.maximum(np.abs(X[:, 0] - 0.6) - 0.05, 0.0)
    return zdt1(X) + 0.1 * cv[:, None], cv


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_clean_preset_keeps_the_least_violating_points_when_told_the_violation(seed):
    X, F, seen = _direct("clean", banded, 20, 10, seed)
    Fs, cvs = banded(seen)
    np.testing.assert_array_equal(F, Fs[constrained_brute(Fs, cvs, "first")])
    assert np.all(banded(X)[1] == cvs.min())
    Xr, Fr, seen_r = _direct("reference", banded, 20, 10, seed)  # penalised objectives only
    np.testing.assert_array_equal(seen_r, seen)
    np.testing.assert_array_equal(Fr, Fs[O.nondominated_brute(Fs, "first")])
    assert np.any(banded(Xr)[1] > 0)


def test_without_a_violation_both_variants_are_the_same_run():
    runs = [minimize("random", zdt1, np.zeros(3), np.ones(3), pop_size=30, iterations=20,
                     rng=np.random.default_rng(4), variant=v) for v in ("reference", "clean")]
    assert runs[0].X.tobytes() == runs[1].X.tobytes()
    assert runs[0].F.tobytes() == runs[1].F.tobytes()
