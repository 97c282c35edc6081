"""Constraint domination (docs/optimizers.md section 2.5) in the compiled kernels, against the
pairwise oracle of tests/oracles/constraint_domination.py: the archive merge, NSGA-II's
constrained sort and survival, MOPSO's pbest, and the objective protocol of the driver.

The strategies draw violations with many exact zeros (feasible points) and ties, and
objectives on a small grid, so duplicates and equal violations are common.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from oracles import archive_numpy as O
from oracles import constraint_domination as C

from planner.optimizers import REGISTRY, VARIANTS, minimize, parameters
from planner.optimizers.archive import DUPLICATES, dominance, nondominated_mask
from planner.optimizers.archive.sorting import constrained_fronts, survive
from planner.optimizers.driver import Evaluator
from planner.optimizers.mopso import _update_pbest
from planner.reference_front import first_step_problem
from planner.world import find_scenario

VIOLATION = st.one_of(st.just(0.0), st.sampled_from([0.25, 0.5, 1.0, 3.0]),
                      st.floats(0.0, 2.0, allow_nan=False, allow_infinity=False))


@st.composite
def points(draw, min_size=1, max_size=40, m=2):
    """(F, cv): objectives on a 0..5 grid (ties), violations with many zeros and ties."""
    n = draw(st.integers(min_size, max_size))
    F = draw(arrays(np.float64, (n, m), elements=st.integers(0, 5).map(float)))
    feasible_share = draw(st.sampled_from([0.0, 0.1, 0.5, 1.0]))
    cv = np.array([0.0 if draw(st.floats(0, 1)) < feasible_share else draw(VIOLATION)
                   for _ in range(n)])
    return F, cv


# ------------------------------------------------------------------------------------------
# the relation and the non-dominated set


@settings(max_examples=200, deadline=None)
@given(points(2, 2, 3))
def test_constrained_dominates_matches_deb(pair):
    F, cv = pair
    for i, j in ((0, 1), (1, 0), (0, 0)):
        assert dominance.constrained_dominates(F[i], cv[i], F[j], cv[j]) == \
            C.constraint_dominates(F[i], cv[i], F[j], cv[j])


@settings(max_examples=200, deadline=None)
@given(points(m=2), st.sampled_from(DUPLICATES))
def test_nondominated_set_matches_the_oracle(pc, duplicates):
    F, cv = pc
    mask = dominance.constrained_nondominated(F, cv, DUPLICATES.index(duplicates))
    np.testing.assert_array_equal(mask, C.nondominated(F, cv, duplicates))
    np.testing.assert_array_equal(nondominated_mask(F, duplicates, cv), mask)
    if (cv == 0).any():  # never an infeasible member beside a feasible point
        assert np.all(cv[mask] == 0)
    if duplicates != "drop":  # something always survives: the least violating points
        assert mask.any() and np.all(cv[mask] == cv.min())


@settings(max_examples=80, deadline=None)
@given(points(m=3, max_size=25), st.sampled_from(DUPLICATES))
def test_nondominated_set_with_three_objectives(pc, duplicates):
    F, cv = pc
    np.testing.assert_array_equal(
        dominance.constrained_nondominated(F, cv, DUPLICATES.index(duplicates)),
        C.nondominated(F, cv, duplicates))


@settings(max_examples=100, deadline=None)
@given(points(), points(), st.sampled_from(DUPLICATES), st.sampled_from([None, 0.0, 0.5]))
def test_merge_matches_the_oracle_and_keeps_the_violations(old, new, duplicates, tol):
    (FA, CA), (F, CV) = old, new
    keep = C.nondominated(FA, CA, duplicates)  # an archive is its own non-dominated set
    FA, CA = FA[keep], CA[keep]
    if tol is not None:
        keep = O.dedupe_mask(FA, tol)
        FA, CA = FA[keep], CA[keep]
    XA = np.column_stack([np.arange(len(FA)), CA])  # X rows name their point and violation
    X = np.column_stack([len(FA) + np.arange(len(F)), CV])
    XM, FM, CM, _ = dominance.merge(dominance.Archive(XA, FA, CA, np.empty(0, dtype=np.int64)),
                                    X, F, CV, DUPLICATES.index(duplicates),
                                    dominance.KEEP_EVERY_COPY if tol is None else tol)
    Fc, Cc = np.vstack([FA, F]), np.concatenate([CA, CV])
    sel = np.flatnonzero(C.nondominated(Fc, Cc, duplicates))
    if tol is not None:
        sel = sel[O.dedupe_mask(Fc[sel], tol)]
    np.testing.assert_array_equal(XM[:, 0], sel)  # the oracle's rows, in the union's order
    np.testing.assert_array_equal(FM, Fc[sel])
    np.testing.assert_array_equal(CM, Cc[sel])
    np.testing.assert_array_equal(XM[:, 1], CM)  # each member keeps its own violation
    if (Cc == 0).any():
        assert np.all(CM == 0)


@settings(max_examples=60, deadline=None)
@given(points(max_size=30), st.sampled_from(DUPLICATES))
def test_without_violations_it_is_pareto_dominance(pc, duplicates):
    F, _ = pc
    mode = DUPLICATES.index(duplicates)
    np.testing.assert_array_equal(dominance.constrained_nondominated(F, np.zeros(len(F)), mode),
                                  dominance.nondominated(F, mode))


# ------------------------------------------------------------------------------------------
# NSGA-II: Deb's constrained non-dominated sort and survival


@settings(max_examples=150, deadline=None)
@given(points(max_size=50), st.sampled_from([2, 3]))
def test_constrained_fronts_match_the_peeling_oracle(pc, m):
    F, cv = pc
    F = np.ascontiguousarray(np.column_stack([F] + [F[:, :1] * 0.5] * (m - 2)))
    rank, order, starts = constrained_fronts(F, cv, len(F))
    np.testing.assert_array_equal(rank, C.ranks(F, cv))
    assert sorted(order.tolist()) == list(range(len(F)))  # every row listed once
    for k in range(len(starts) - 1):  # fronts listed one after another, in rank order
        assert np.all(rank[order[starts[k]:starts[k + 1]]] == k + 1)


@settings(max_examples=100, deadline=None)
@given(points(min_size=2, max_size=50), st.integers(1, 50))
def test_survival_keeps_the_best_ranks_feasible_first(pc, n_keep):
    F, cv = pc
    n_keep = min(n_keep, len(F))
    idx, rank = survive(np.ascontiguousarray(F), cv, n_keep)
    true_rank = C.ranks(F, cv)
    assert len(set(idx.tolist())) == n_keep
    gone = np.setdiff1d(np.arange(len(F)), idx)
    if gone.size:  # nobody left behind ranks better than a survivor
        assert true_rank[gone].min() >= true_rank[idx].max()
    np.testing.assert_array_equal(rank, C.ranks(F[idx], cv[idx]))
    if np.count_nonzero(cv == 0) >= n_keep:
        assert np.all(cv[idx] == 0)


# ------------------------------------------------------------------------------------------
# MOPSO's pbest


@settings(max_examples=100, deadline=None)
@given(points(min_size=4, max_size=4), points(min_size=4, max_size=4),
       arrays(np.float64, 4, elements=st.floats(0, 1, exclude_max=True)))
def test_pbest_follows_constraint_domination(now, best, coin):
    (F, cv), (PF, PC) = now, best
    X, PB = F[:, :1] + 10.0, PF[:, :1].copy()
    PF0, PC0 = PF.copy(), PC.copy()
    _update_pbest(X, F, cv, PB, PF, PC, coin)
    for i in range(4):
        moves = C.constraint_dominates(F[i], cv[i], PF0[i], PC0[i]) or (
            not C.constraint_dominates(PF0[i], PC0[i], F[i], cv[i]) and coin[i] < 0.5)
        assert (PB[i, 0] == X[i, 0]) == moves  # X (10..15) and pbest (0..5) never coincide
        expect_F, expect_c = (F[i], cv[i]) if moves else (PF0[i], PC0[i])
        np.testing.assert_array_equal(PF[i], expect_F)
        assert PC[i] == expect_c


# ------------------------------------------------------------------------------------------
# the objective protocol (driver.Evaluator)


def test_the_evaluator_passes_the_violation_only_under_constraint_domination():
    X = np.zeros((3, 2))

    def constrained(X):
        return np.ones((len(X), 2)), np.array([0.0, 1.0, 2.0])

    F, cv = Evaluator(constrained, 10, violation=True)(X)
    assert F.shape == (3, 2) and cv.tolist() == [0.0, 1.0, 2.0]
    assert Evaluator(constrained, 10)(X)[1].tolist() == [0.0, 0.0, 0.0]  # seen through F only
    assert Evaluator(lambda X: np.ones((len(X), 2)), 10, True)(X)[1].tolist() == [0, 0, 0]
    for bad in (np.array([0.0, -1.0, 0.0]), np.array([0.0, np.nan, 0.0]), np.zeros(2)):
        with pytest.raises(ValueError, match="violation of shape"):
            Evaluator(lambda X, bad=bad: (np.ones((len(X), 2)), bad), 10, True)(X)
    with pytest.raises(ValueError, match="tuple of 3"):
        Evaluator(lambda X: (np.ones((3, 2)), np.zeros(3), 0), 10, True)(X)


@pytest.mark.parametrize("name", list(REGISTRY))
def test_constraint_domination_is_the_clean_preset_and_a_parameter(name):
    assert parameters(name, "clean").constraint_domination
    assert not parameters(name, "reference").constraint_domination
    assert parameters(name, "reference", {"constraint_domination": True}).constraint_domination


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("name", list(REGISTRY))
def test_an_objective_with_no_violation_is_the_unconstrained_objective(name, variant):
    """Returning (F, 0) is returning F: the same run, bit for bit, in both variants."""
    def fun(X):
        return np.column_stack([X[:, 0], 1.0 - np.sqrt(np.clip(X[:, 0], 0, 1)) + X[:, 1]])

    runs = [minimize(name, f, np.zeros(2), np.ones(2), pop_size=20, iterations=15,
                     rng=np.random.default_rng(3), variant=variant)
            for f in (fun, lambda X: (fun(X), np.zeros(len(X))))]
    assert runs[0].X.tobytes() == runs[1].X.tobytes()
    assert runs[0].F.tobytes() == runs[1].F.tobytes()


# ------------------------------------------------------------------------------------------
# the waypoint problem


@pytest.mark.parametrize("name", list(REGISTRY))
def test_clean_first_step_of_scenario_5_is_feasible(name):
    """Scenario 5's first step, the hardest: its feasible front is two points, and under the
    penalty alone most archives ended just inside the margin (benchmarks/
    first_step_feasibility.py).  Constraint domination makes every clean archive feasible."""
    pb = first_step_problem(find_scenario("s5"))
    for seed in range(3):
        res = minimize(name, pb, pb.lower, pb.upper, pop_size=50, iterations=100,
                       rng=np.random.default_rng(seed), variant="clean")
        assert pb.evaluate(res.X).feasible.all()
