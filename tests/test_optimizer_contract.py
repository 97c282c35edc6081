"""What every optimizer promises (docs/optimizers.md sections 1, 2 and 8), checked over the
registry and both variants: budget, bounds, archive invariants, determinism, parameters, x0.

Evaluation counts are checked twice: the optimizer's own ``n_evals`` and the rows the objective
actually received.  Section 8's budgets at 50 x 100: ``clean`` exactly N T = 5000; ``reference``
as the reference codes spend it: MOMVO and MSSA 5000 (iteration 1 evaluates the initial
population), MOGWO 5050 (N initial + N T), MOPSO 50 + 5000 + a random number of mutants (about
475, capped at 6000), NSGA-II 50 + 56 T = 5650, the random search 5000 (T batches of N).
Algorithm-specific behaviour (schedules, quirks, kernels, quality on ZDT1) is tested in each
algorithm's own file.
"""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from oracles import archive_numpy as O

from configmodel import ConfigError, describe, values
from planner.optimizers import REGISTRY, VARIANTS, minimize, parameters
from planner.optimizers.driver import BudgetExceeded, Evaluator, budget_cap
from planner.zdt import zdt1

ALGORITHMS = list(REGISTRY)
EVERY = [(name, variant) for name in ALGORITHMS for variant in VARIANTS]
REFERENCE_EVALS = {"momvo": 5000, "mssa": 5000, "mogwo": 5050, "nsga2": 5650, "random": 5000}
CAPACITY = {name: a.capacity for name, a in REGISTRY.items() if a.capacity}
# (NSGA-II outputs at most N points, its F1; random search every non-dominated point it saw)
UNBOUNDED = {"random"}  # the non-dominated set of every point evaluated: up to N T points


class Counting:
    """The objective, counting the rows it is asked to evaluate."""

    def __init__(self, fun=zdt1):
        self.fun = fun
        self.rows = 0
        self.batches = []

    def __call__(self, X):
        self.rows += len(X)
        self.batches.append(X.copy())
        return self.fun(X)


def coarse(U: np.ndarray) -> np.ndarray:
    """ZDT1 rounded to 1/8: many exact duplicates and ties, the case section 2.1 is about."""
    return np.round(zdt1(U) * 8.0) / 8.0


def matlab_round(x: float) -> int:
    return int(np.floor(x + 0.5))


def reference_evals(name: str, pop: int, iters: int) -> int:
    """Section 8, written out: what the reference codes spend at N x T."""
    if name == "mogwo":
        return pop * (1 + iters)
    if name == "nsga2":  # nC = 2 round(0.7 N / 2) children, nM = round(0.4 N) mutants
        return pop + (2 * matlab_round(0.35 * pop) + matlab_round(0.4 * pop)) * iters
    return pop * iters


def run(name, variant="reference", fun=zdt1, d=2, pop=50, iters=100, seed=11, **params):
    return minimize(name, fun, np.zeros(d), np.ones(d), pop_size=pop, iterations=iters,
                    rng=np.random.default_rng(seed), variant=variant, **params)


# ------------------------------------------------------------------------------------------
# budget (section 8)


@pytest.mark.parametrize("name", ALGORITHMS)
def test_clean_spends_exactly_pop_times_iterations(name):
    fun = Counting()
    res = run(name, "clean", fun)
    assert res.n_evals == fun.rows == 5000


@pytest.mark.parametrize("name", ALGORITHMS)
def test_reference_budget_matches_section_8(name):
    fun = Counting()
    res = run(name, "reference", fun)
    assert res.n_evals == fun.rows
    if name == "mopso":
        # 50 initial + 50 per iteration + one per mutant: random, about 475 +- 20 mutants
        assert 5050 + 400 <= res.n_evals <= 5050 + 550 and res.n_evals <= 6000
    else:
        assert res.n_evals == REFERENCE_EVALS[name] == reference_evals(name, 50, 100)


@pytest.mark.parametrize("name", ALGORITHMS)
@pytest.mark.parametrize("size", [(10, 3), (7, 11), (20, 1), (31, 17), (2, 1), (2, 2)])
def test_clean_budget_at_other_sizes(name, size):
    pop, iters = size
    fun = Counting()
    res = run(name, "clean", fun, d=3, pop=pop, iters=iters, seed=5)
    assert res.n_evals == fun.rows == pop * iters


@pytest.mark.parametrize(("name", "variant"), EVERY)
def test_the_declared_budget_is_what_a_run_spends(name, variant):
    algorithm = REGISTRY[name]
    for pop, iters in ((50, 100), (7, 11), (20, 1)):
        budget = algorithm.budget(parameters(name, variant), pop, iters)
        fun = Counting()
        res = run(name, variant, fun, pop=pop, iters=iters, seed=3)
        if variant == "clean":
            assert budget.exact and budget.needed == pop * iters
        if budget.exact:
            assert res.n_evals == fun.rows == budget.needed
        else:  # MOPSO's reference mutants: random, but always within the cap
            assert res.n_evals <= budget_cap(variant, pop, iters, budget.needed)


def test_mopso_reference_count_is_random_but_reproducible():
    counts = [run("mopso", seed=s).n_evals for s in (0, 0, 1, 2)]
    assert counts[0] == counts[1]
    assert len(set(counts)) > 1


def test_the_evaluator_enforces_its_cap_and_reference_caps_scale():
    ev = Evaluator(lambda X: np.zeros((len(X), 2)), cap=10)
    ev(np.zeros((10, 2)))
    with pytest.raises(BudgetExceeded):
        ev(np.zeros((1, 2)))
    assert budget_cap("reference", 50, 100) == 6000 and budget_cap("clean", 50, 100) == 5000
    assert budget_cap("reference", 100, 100) == 12000  # 100 x 100 runs are not refused
    assert budget_cap("reference", 2, 1, needed=50) == 50


# ------------------------------------------------------------------------------------------
# bounds and archive invariants (sections 1 and 2)


def promises_the_box(name: str, variant: str) -> bool:
    """Every output lies in the box, except the reference NSGA-II's unclamped mutants [quirk]."""
    return getattr(parameters(name, variant), "clamp_mutants", True)


def check_archive(name, variant, res, fun, pop, cap=None):
    p = parameters(name, variant)
    capacity = cap if cap is not None else getattr(p, CAPACITY.get(name, ""), pop)
    if name in UNBOUNDED:
        capacity = res.n_evals
    assert 1 <= len(res.F) <= capacity
    assert res.X.shape[0] == len(res.F)
    assert O.nondominated_mask_general(res.F).all()  # no member dominated by another
    if getattr(p, "duplicates", "keep") != "keep":
        assert len(np.unique(res.F, axis=0)) == len(res.F)  # duplicates keep one copy (2.1)
    if getattr(p, "dedupe_tol", None) is not None:
        assert O.dedupe_mask(res.F, p.dedupe_tol).all()
    np.testing.assert_array_equal(fun(res.X), res.F)  # X and F stay paired
    if promises_the_box(name, variant):
        assert np.all((res.X >= 0) & (res.X <= 1))


@pytest.mark.parametrize(("name", "variant"), EVERY)
def test_archive_at_the_papers_size(name, variant):
    res = run(name, variant)
    assert res.algorithm == name and res.variant == variant
    check_archive(name, variant, res, zdt1, 50)


@pytest.mark.parametrize("name", ALGORITHMS)
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), pop=st.integers(2, 30), iters=st.integers(1, 15),
       cap=st.integers(1, 15), variant=st.sampled_from(VARIANTS),
       fun=st.sampled_from([zdt1, coarse]), d=st.sampled_from([2, 3]))
def test_archive_invariants(name, seed, pop, iters, cap, variant, fun, d):
    params = {CAPACITY[name]: cap} if name in CAPACITY else {}
    counting = Counting(fun)
    res = run(name, variant, counting, d=d, pop=pop, iters=iters, seed=seed, **params)
    check_archive(name, variant, res, fun, pop, cap if name in CAPACITY else pop)
    assert res.n_evals == counting.rows
    if variant == "clean":
        assert res.n_evals == pop * iters
    elif name == "mopso":  # the initial swarm, one per particle and iteration, the mutants
        assert pop * (1 + iters) <= res.n_evals <= budget_cap(
            "reference", pop, iters, REGISTRY[name].budget(parameters(name), pop, iters).needed)
    else:
        assert res.n_evals == reference_evals(name, pop, iters)
    if not promises_the_box(name, variant):
        return
    for X in counting.batches:  # nothing outside the box was ever evaluated
        assert np.all((X >= 0) & (X <= 1))


# ------------------------------------------------------------------------------------------
# determinism (section 1: every draw from the caller's generator)


@pytest.mark.parametrize(("name", "variant"), EVERY)
def test_same_seed_same_result_and_no_global_rng(name, variant):
    np.random.seed(0)
    runs = [run(name, variant, d=3, pop=30, iters=40,
                seed=np.random.SeedSequence(7)) for _ in range(2)]
    state = np.random.get_state()[1]
    np.random.seed(0)
    assert np.array_equal(state, np.random.get_state()[1])  # the global RNG was not touched
    assert runs[0].X.tobytes() == runs[1].X.tobytes()
    assert runs[0].F.tobytes() == runs[1].F.tobytes()
    assert runs[0].n_evals == runs[1].n_evals
    other = run(name, variant, d=3, pop=30, iters=40, seed=8)
    assert other.F.tobytes() != runs[0].F.tobytes()


@pytest.mark.parametrize(("name", "variant"), EVERY)
def test_shared_initial_population_is_evaluated_first(name, variant):
    x0 = np.random.default_rng(5).random((10, 2))
    fun = Counting()
    res = run(name, variant, fun, pop=10, iters=3, seed=0, x0=x0)
    np.testing.assert_array_equal(fun.batches[0], x0)
    again = run(name, variant, pop=10, iters=3, seed=0, x0=x0)
    assert res.F.tobytes() == again.F.tobytes()
    with pytest.raises(ValueError, match="x0 has shape"):
        run(name, variant, pop=10, iters=3, x0=x0[:9])


# ------------------------------------------------------------------------------------------
# parameters: declared, validated, refused in one line


@pytest.mark.parametrize("name", ALGORITHMS)
def test_every_algorithm_declares_a_preset_per_variant(name):
    algorithm = REGISTRY[name]
    assert set(algorithm.presets) == set(VARIANTS)
    for variant in VARIANTS:
        preset = algorithm.presets[variant]
        assert isinstance(preset, algorithm.Params)
        assert parameters(name, variant) == preset
        assert run(name, variant, pop=10, iters=2).params == values(preset)
    # every parameter has a finite domain, a default and a meaning
    for f in describe(algorithm.Params):
        assert f.doc
        if f.type in ("int", "float", "float | None"):
            assert f.domain.startswith(("[", "(")), f


def bad_values(field) -> list:
    """Values outside a declared field's domain, by its type."""
    if field.type == "bool":
        return ["yes", 1]
    if field.type == "str":
        return ["not-an-option", 3]
    if field.type == "int":
        return [10**9, -(10**9), 1.5, "7"]
    return [float("nan"), float("inf"), 1e300, -1e300, "0.1"]  # float, float | None


@pytest.mark.parametrize("name", ALGORITHMS)
def test_bad_parameters_are_refused_in_one_line_before_any_work(name):
    fun = Counting()
    for f in describe(REGISTRY[name].Params):
        for value in bad_values(f):
            with pytest.raises(ConfigError) as e:
                run(name, "reference", fun, pop=10, iters=2, **{f.name: value})
            message = str(e.value)
            assert "\n" not in message and message.startswith(f"{name}: {f.name}: "), message
            if f.type == "str":
                for allowed in f.domain.split(" | "):
                    assert allowed in message
            elif f.domain:  # a number: its range, "[0, 1]" or "(0, 100]"
                assert f.domain[1:] in message, message
    with pytest.raises(ConfigError, match=f"^{name}: nGrid: unknown parameter .known: "):
        run(name, pop=10, iters=2, nGrid=3)
    assert fun.rows == 0
    # as a study config reports it
    with pytest.raises(ConfigError, match=f"^x.toml: algorithm.{name}.nGrid: unknown parameter"):
        parameters(name, "clean", {"nGrid": 3}, "x.toml")


def test_a_value_equal_to_a_cached_one_but_of_another_type_is_still_refused():
    """The parameters are built once per set of values (driver._preset_with): 1 == True and
    1.0 == 1, so a cache keyed by value alone handed a bool field's earlier True to a later 1,
    whatever ran before (make test's order failed the test above; pytest-xdist's did not)."""
    for name in ("mopso", "nsga2"):
        flag = next(f.name for f in describe(REGISTRY[name].Params) if f.type == "bool")
        assert getattr(REGISTRY[name].parameters("reference", {flag: True}), flag) is True
        with pytest.raises(ConfigError, match=f"^{name}: {flag}: "):
            REGISTRY[name].parameters("reference", {flag: 1})
    field = next(f for f in describe(REGISTRY["momvo"].Params) if f.type == "int")
    good = getattr(REGISTRY["momvo"].presets["reference"], field.name)
    REGISTRY["momvo"].parameters("reference", {field.name: good})
    with pytest.raises(ConfigError, match=f"^momvo: {field.name}: "):
        REGISTRY["momvo"].parameters("reference", {field.name: float(good)})


def test_the_old_silent_mistakes_are_refused():
    with pytest.raises(ConfigError, match="step_form: 'canonicl' is not allowed "
                       r"\(allowed: canonical, range\)"):
        run("momvo", step_form="canonicl")
    with pytest.raises(ConfigError, match="duplicates: 'some' is not allowed"):
        run("mssa", duplicates="some")
    with pytest.raises(ConfigError,
                       match=r"^momvo: wep_min: nan is not finite \(allowed: \[0, 1\]\)$"):
        run("momvo", wep_min=float("nan"))
    with pytest.raises(ConfigError,
                       match=r"^momvo: p: must be > 0, got 0 \(allowed: \(0, 100\]\)$"):
        run("momvo", p=0)
    with pytest.raises(ConfigError, match=r"^momvo: wep_min: must be in \[0, 1\], got 2$"):
        run("momvo", wep_min=2)
    with pytest.raises(ValueError, match="clean variant spends exactly N T = 100 evaluations; "
                       "these parameters spend 10"):  # no offspring at all
        run("nsga2", "clean", pop=10, iters=10, p_crossover=0.0, p_mutation=0.0)
    with pytest.raises(ValueError, match="unknown algorithm 'pso'"):
        run("pso")
    with pytest.raises(ValueError, match="unknown variant 'fast'"):
        run("momvo", "fast")


@pytest.mark.parametrize("name", ["momvo", "mssa"])
def test_an_archive_emptied_by_the_bug_compatible_rule_is_an_error(name):
    """duplicates='drop' (Mirjalili's merge) loses every copy of a repeated vector: on a flat
    objective the whole archive.  MSSA used to read a food source past the end of it."""
    def flat(X):
        return np.zeros((len(X), 2))

    with pytest.raises(ValueError, match="archive is empty"):
        run(name, fun=flat, pop=10, iters=3, duplicates="drop")
    assert len(run(name, fun=flat, pop=10, iters=3).F) == 1  # "first" keeps one copy


@pytest.mark.parametrize(("name", "given"), [
    ("momvo", {"archive_size": 7, "niche_divisor": 10.0, "step_form": "range",
               "duplicates": "drop", "p": 3.0, "wep_min": 0.1}),
    ("mssa", {"archive_size": 7, "niche_divisor": 10.0, "step_form": "range",
              "duplicates": "drop", "c1_scale": 1.0, "leader_share": 0.3}),
    ("mogwo", {"archive_size": 7, "n_grid": 5, "alpha": 0.2, "beta": 2.0, "gamma": 1.0}),
    ("mopso", {"c1": 1.0, "n_grid": 10, "repository_size": 12, "reflect_velocity": True,
               "dedupe_tol": 1e-9}),
    ("nsga2", {"p_crossover": 0.5, "clamp_mutants": True, "sigma": 0.2, "dedupe_tol": 1e-9}),
    ("random", {"duplicates": "keep"}),
])
def test_parameters_by_name(name, given):
    res = run(name, pop=20, iters=20, seed=0, **given)
    for key, value in given.items():
        assert res.params[key] == value
    assert len(res.X) <= given.get(CAPACITY.get(name), 20)
    assert dataclasses.replace(parameters(name), **given) == parameters(name, given=given)


# ------------------------------------------------------------------------------------------
# constraint domination (section 2.5) on a small feasible region


def banded(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ZDT1 feasible only where x_1 is in [0.58, 0.62] and every other x_i <= 0.05 (0.2 % of
    the square at d = 2), as ``(phi, cv)`` the way the waypoint problem answers: cv the summed
    violations, phi ZDT1 plus the weak penalty 10 cv^2, whose front reaches outside the region
    (a penalty-only archive keeps infeasible members)."""
    U = np.clip(X, 0.0, 1.0)
    cv = (np.maximum(np.abs(U[:, 0] - 0.6) - 0.02, 0.0)
          + np.maximum(U[:, 1:] - 0.05, 0.0).sum(axis=1))
    return zdt1(X) + 10.0 * cv[:, None] ** 2, cv


class LeastViolation:
    """:func:`banded`, noting the least violation of every point it was asked to evaluate."""

    def __init__(self):
        self.least = np.inf

    def __call__(self, X):
        F, cv = banded(X)
        self.least = min(self.least, float(cv.min()))
        return F, cv


def check_constrained_archive(res, fun: LeastViolation):
    """The promise of section 2.5: the archive is the non-dominated set of the least violating
    points evaluated, so it is feasible whenever any evaluated point was."""
    F, cv = banded(res.X)
    np.testing.assert_array_equal(F, res.F)  # X and F stay paired
    assert len(res.F) >= 1 and np.all(cv == fun.least)
    assert O.nondominated_mask_general(res.F).all()


@pytest.mark.parametrize("name", ALGORITHMS)
def test_clean_archives_are_feasible_once_a_feasible_point_was_evaluated(name):
    fun = LeastViolation()
    res = run(name, "clean", fun)
    assert fun.least == 0.0  # 5000 evaluations find the region
    check_constrained_archive(res, fun)
    reference = banded(run(name, "reference", banded).X)[1]
    assert np.any(reference > 0)  # the penalty alone keeps infeasible members


@pytest.mark.parametrize("name", ALGORITHMS)
@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), pop=st.integers(2, 30), iters=st.integers(1, 15),
       cap=st.integers(1, 15), d=st.sampled_from([2, 3]))
def test_clean_archives_hold_the_least_violation_seen(name, seed, pop, iters, cap, d):
    params = {CAPACITY[name]: cap} if name in CAPACITY else {}
    fun = LeastViolation()
    res = run(name, "clean", fun, d=d, pop=pop, iters=iters, seed=seed, **params)
    check_constrained_archive(res, fun)
    assert res.n_evals == pop * iters


# sha256 of X, F and n_evals of each reference run of test_reference_variants_ignore_the_violation,
# made on main 89dcf72 (before constraint domination) with the penalised objective banded(X)[0];
# momvo, mssa and mopso again by "CPU-independent mission arithmetic" (issue 26): their
# schedules take planner.fpmath's pow and exp (the same bits on every CPU), not the C library's
BANDED_REFERENCE = {
    "momvo": "3ecb2943377587e10f372e1f62e699c545699799f72eb88292b289f91b9513e7",
    "mssa": "47e5b75a86acd47381aa898412447b4fc0566b40999fd10cd03abfd1ad733c9c",
    "mogwo": "5755daf2056dddee7e5fa164100f0a075ebbe06c0e62aecac60116a09fd71235",
    "mopso": "4da6ebf18135eba490d69e66202d10d5f404d9b5fea9ebe05a6c079d8fcf9f59",
    "nsga2": "ee24248e9a67886aa0cc3b967c6efbb29e48080c6cd455da760e2387e8f00db0",
    # made on i13-bench 01de011, whose random search knew no violation
    "random": "2409dd54fb2f26815bb65d888507281d42a9c6f73d76161dbc44746001781e37",
}


@pytest.mark.parametrize("name", ALGORITHMS)
def test_reference_variants_ignore_the_violation(name):
    """The reference variants see the penalised objectives only, as the paper's codes do: the
    same runs as before the objective could return a violation, bit for bit."""
    res = run(name, "reference", banded, pop=30, iters=40, seed=2)
    digest = hashlib.sha256(res.X.tobytes() + res.F.tobytes() + str(res.n_evals).encode())
    assert digest.hexdigest() == BANDED_REFERENCE[name]


def test_parameters_are_built_once_per_set_of_values_and_still_checked():
    """Algorithm.parameters keeps what it built (a frozen instance) for the next solve with
    the same values; a mistake is refused every time, an unhashable value built uncached."""
    momvo = REGISTRY["momvo"]
    first = momvo.parameters("clean", {"p": 3.0})
    assert momvo.parameters("clean", {"p": 3.0}) is first and first.p == 3.0
    assert momvo.parameters("reference", {"p": 3.0}) != first  # the variant is in the key
    for _ in range(2):
        with pytest.raises(ConfigError, match="p"):
            momvo.parameters("clean", {"p": -1.0})
    with pytest.raises(ConfigError):
        momvo.parameters("clean", {"p": [3.0]})


def test_schedules_are_the_per_iteration_calls():
    """driver.schedule is fn(t, T, *args) for t = 1..T, the same bits, kept per (fn, T, args)."""
    from planner.optimizers import momvo, mopso
    from planner.optimizers.driver import schedule

    expected = np.array([momvo.tdr(t, 100, 6.0) for t in range(1, 101)])
    assert schedule(momvo.tdr, 100, 6.0).tobytes() == expected.tobytes()
    assert schedule(momvo.tdr, 100, 6.0) is schedule(momvo.tdr, 100, 6.0)
    assert schedule(mopso.mutation_probability, 1, 0.1).tolist() == [1.0]
    assert schedule(mopso.mutation_probability, 0, 0.1).shape == (0,)
