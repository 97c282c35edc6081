"""The anytime trace of the first step: the `convergence` table, and the observer it comes from
leaving every run exactly as it is."""


import numpy as np
import pytest

from planner.optimizers import REGISTRY, minimize
from planner.zdt import zdt1


@pytest.mark.parametrize("name", list(REGISTRY))
@pytest.mark.parametrize("variant", ["reference", "clean"])
def test_observing_a_run_changes_nothing(name, variant):
    seen = []
    a = minimize(name, zdt1, np.zeros(3), np.ones(3), pop_size=10, iterations=12,
                 rng=np.random.default_rng(9), variant=variant)
    b = minimize(name, zdt1, np.zeros(3), np.ones(3), pop_size=10, iterations=12,
                 rng=np.random.default_rng(9), variant=variant,
                 observe=lambda t, n, e, X, F: seen.append((t, n, e, X.copy(), F.copy())))
    assert np.array_equal(a.X, b.X) and np.array_equal(a.F, b.F) and a.n_evals == b.n_evals
    steps = seen[-1][1]
    assert [s[0] for s in seen] == list(range(1, steps + 1))
    assert np.array_equal(seen[-1][3], b.X) and seen[-1][2] == b.n_evals  # the last is the end
    assert all(x[2] <= y[2] for x, y in zip(seen, seen[1:], strict=False))
