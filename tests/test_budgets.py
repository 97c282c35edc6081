"""Evaluation budgets of all five optimizers (specs/optimizers.md section 8).

``clean`` spends exactly N T = 5000 at 50 x 100; ``reference`` matches the reference codes:
MOMVO and MSSA 5000 (iteration 1 evaluates the initial population), MOGWO 5050 (N initial +
N T), MOPSO 50 + 5000 + a random number of mutants (about 475, capped at 6000), NSGA-II
50 + 56 T = 5650.  The count is checked twice: the optimizer's own ``n_evals`` and the rows
the objective actually received.  An algorithm whose module is not written yet is skipped.
"""

import numpy as np
import pytest

from planner.optimizers import REGISTRY, available, minimize
from planner.zdt import zdt1

ALGORITHMS = ["momvo", "mssa", "mogwo", "mopso", "nsga2"]
REFERENCE = {"momvo": 5000, "mssa": 5000, "mogwo": 5050, "nsga2": 5650}


def needs(name: str) -> None:
    assert name in REGISTRY
    if name not in available():
        pytest.skip(f"planner.optimizers.{name} is not written yet")


class Counting:
    """The objective, counting the rows it is asked to evaluate."""

    def __init__(self):
        self.rows = 0

    def __call__(self, X):
        self.rows += len(X)
        return zdt1(X)


@pytest.mark.parametrize("name", ALGORITHMS)
def test_clean_spends_exactly_pop_times_iterations(name):
    needs(name)
    fun = Counting()
    res = minimize(name, fun, np.zeros(2), np.ones(2), pop_size=50, iterations=100,
                   rng=np.random.default_rng(11), variant="clean")
    assert res.n_evals == fun.rows == 5000


@pytest.mark.parametrize("name", ALGORITHMS)
def test_reference_budget_matches_section_8(name):
    needs(name)
    fun = Counting()
    res = minimize(name, fun, np.zeros(2), np.ones(2), pop_size=50, iterations=100,
                   rng=np.random.default_rng(11), variant="reference")
    assert res.n_evals == fun.rows
    if name == "mopso":
        # 50 initial + 50 per iteration + one per mutant: random, about 475 +- 20 mutants
        assert 5050 + 400 <= res.n_evals <= 5050 + 550 and res.n_evals <= 6000
    else:
        assert res.n_evals == REFERENCE[name]


@pytest.mark.parametrize("name", ["mopso", "nsga2"])
@pytest.mark.parametrize("size", [(10, 3), (7, 11), (20, 1), (31, 17)])
def test_clean_budget_at_other_sizes(name, size):
    pop, iters = size
    fun = Counting()
    res = minimize(name, fun, np.zeros(3), np.ones(3), pop_size=pop, iterations=iters,
                   rng=np.random.default_rng(5), variant="clean")
    assert res.n_evals == fun.rows == pop * iters


def test_mopso_reference_count_is_random_but_reproducible():
    counts = [minimize("mopso", zdt1, np.zeros(2), np.ones(2), pop_size=50, iterations=100,
                       rng=np.random.default_rng(s)).n_evals for s in (0, 0, 1, 2)]
    assert counts[0] == counts[1]
    assert len(set(counts)) > 1


def test_the_evaluator_enforces_its_cap_and_reference_caps_scale():
    from planner.optimizers.base import BudgetExceeded, Evaluator, budget_cap

    ev = Evaluator(lambda X: np.zeros((len(X), 2)), cap=10)
    ev(np.zeros((10, 2)))
    with pytest.raises(BudgetExceeded):
        ev(np.zeros((1, 2)))
    assert budget_cap("reference", 50, 100) == 6000 and budget_cap("clean", 50, 100) == 5000
    assert budget_cap("reference", 100, 100) == 12000  # 100 x 100 runs are not refused
    assert budget_cap("reference", 2, 1, needed=50) == 50
