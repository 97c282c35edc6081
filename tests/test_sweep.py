"""The budget sweep end to end on a tiny protocol, its statistics against scipy, and the
brute-force first-step reference front against the optimizers."""

import numpy as np
import pytest
from scipy import stats as sps

from analysis import stats as st
from analysis.sweep import first_step_hv
from planner.optimizers import minimize
from planner.reference_front import first_step_front, first_step_problem
from planner.world import find_scenario


def test_wilcoxon_holm_is_scipy_wilcoxon_with_holm():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(30, 3)) + np.array([0.0, 0.4, 1.0])
    p, p_holm = st.wilcoxon_holm(X)
    raw = [sps.wilcoxon(X[:, i] - X[:, j]).pvalue for i, j in ((0, 1), (0, 2), (1, 2))]
    assert [p[0, 1], p[0, 2], p[1, 2]] == pytest.approx(raw, rel=1e-12)
    assert [p_holm[0, 1], p_holm[0, 2], p_holm[1, 2]] == pytest.approx(list(st.holm(raw)))
    assert np.all(np.diag(p) == 1) and np.allclose(p, p.T)
    tied = st.wilcoxon_holm(np.ones((5, 2)))[0]
    assert tied[0, 1] == 1.0


def test_bootstrap_interval_is_seeded_and_holds_the_mean():
    x = np.random.default_rng(1).normal(5.0, 1.0, 40)
    a, b = st.bootstrap_mean_ci(x), st.bootstrap_mean_ci(x)
    assert a == b and a[1] < a[0] < a[2] and a[0] == pytest.approx(x.mean())
    # the interval has about the width of +-1.96 standard errors
    assert a[2] - a[1] == pytest.approx(2 * 1.96 * x.std(ddof=1) / np.sqrt(x.size), rel=0.2)
    assert all(np.isnan(v) for v in st.bootstrap_mean_ci([]))


@pytest.mark.parametrize("sid", ["s1", "s4"])
def test_the_reference_front_is_feasible_non_dominated_and_no_optimizer_beats_it(sid):
    sc = find_scenario(sid)
    R = first_step_front(sc)
    assert R.shape[0] > 100 and np.all(np.diff(R[:, 0]) >= 0)
    assert np.all(np.diff(R[:, 1]) <= 0)  # sorted by f1, so f2 falls along a 2-D front
    problem = first_step_problem(sc)
    res = minimize("nsga2", problem, problem.lower, problem.upper, pop_size=60, iterations=80,
                   rng=np.random.default_rng(0))
    ev = problem.evaluate(res.X)
    F = ev.f[ev.feasible]
    # what a good optimizer finds lies on the grid's front, within its resolution
    gap = [np.min(np.maximum(R - f, 0.0).sum(axis=1)) for f in F]  # IGD+ terms, raw units
    assert np.max(gap) < 5e-3
    assert first_step_hv(F, R) <= first_step_hv(R, R) + 1e-3
