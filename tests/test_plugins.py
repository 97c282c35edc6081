"""The plugin contract (docs/plugins.md): a user's optimizer named by spec or entry point runs
under our counted evaluator with our cap; every breach is one PluginError line, the mission
fails and the study goes on; store ids are path-safe and one-to-one."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from configmodel import ConfigError
from pipeline.config import check_plugins, config_from_dict
from planner.optimizers import minimize, parameters, plugins
from planner.optimizers.driver import budget_cap
from planner.plugin_ids import PATH_SAFE, algorithm_id, spec_of, spec_problem
from planner.zdt import zdt1

MU_LAMBDA = "examples.plugins.mu_lambda:optimize"
LOWER, UPPER = np.zeros(4), np.ones(4)


class Counting:
    """ZDT1, counting the rows it is asked to evaluate (independently of the evaluator)."""

    def __init__(self):
        self.rows = 0

    def __call__(self, X):
        self.rows += len(X)
        return zdt1(X)


def brute_nondominated(F: np.ndarray) -> np.ndarray:
    return np.array([not any(np.all(g <= f) and np.any(g < f) for g in F) for f in F])


def run(name, pop=10, iters=6, seed=3, variant="reference", fun=None, **params):
    return minimize(name, fun or zdt1, LOWER, UPPER, pop_size=pop, iterations=iters,
                    rng=np.random.default_rng(seed), variant=variant, **params)


# ------------------------------------------------------------------------------ well-behaved


@pytest.mark.parametrize("variant", ["reference", "clean"])
def test_mu_lambda_keeps_the_contract(variant):
    fun = Counting()
    res = run(MU_LAMBDA, pop=12, iters=8, variant=variant, fun=fun)
    assert res.n_evals == fun.rows == 12 * 8
    assert res.algorithm == algorithm_id(MU_LAMBDA) and res.variant == variant
    assert np.all((res.X >= 0) & (res.X <= 1))
    np.testing.assert_array_equal(res.F, zdt1(res.X))  # F belongs to X
    assert brute_nondominated(res.F).all()
    again = run(MU_LAMBDA, pop=12, iters=8, variant=variant)
    np.testing.assert_array_equal(res.X, again.X)  # the rng given is the only randomness


@given(st.integers(1, 40).flatmap(lambda n: st.lists(
    st.lists(st.integers(0, 5).map(float), min_size=2, max_size=2), min_size=n, max_size=n)))
def test_mu_lambda_nondominated_by_sort_equals_brute_force(rows):
    from examples.plugins.mu_lambda import nondominated

    F = np.array(rows)  # small integers: ties and exact duplicates are common
    np.testing.assert_array_equal(nondominated(F), brute_nondominated(F))


def test_mu_lambda_beats_its_own_first_generation():
    """The search does something: the archive after T generations dominates most of the
    random first generation (its first N evaluations, the same seed)."""
    first = run(MU_LAMBDA, pop=20, iters=1)
    last = run(MU_LAMBDA, pop=20, iters=30)
    dominated = [any(np.all(g <= f) and np.any(g < f) for g in last.F) for f in first.F]
    assert np.mean(dominated) > 0.9


def test_a_mapping_result_and_parameters_pass_through():
    res = run("plugin_cases:random_search")
    assert res.n_evals == 60 and len(res.X) == 60
    scaled = run("plugin_cases:with_params", scale=2.0)
    assert len(scaled.X) == 30 and scaled.n_evals == 60
    np.testing.assert_array_equal(scaled.F, zdt1(scaled.X))
    assert scaled.params == {"scale": 2.0}


def test_a_plugin_writing_into_its_box_does_not_move_ours():
    lower, upper = LOWER.copy(), UPPER.copy()
    minimize("plugin_cases:moves_the_box", zdt1, lower, upper, pop_size=4, iterations=2,
             rng=np.random.default_rng(0))
    np.testing.assert_array_equal(upper, UPPER)


# ------------------------------------------------------------------------------ misbehaving

BREACHES = [
    ("raises", r"raised ZeroDivisionError: the plugin's own bug with a second line$"),
    ("wrong_x_shape", r"returned X of shape \(10, 3\); expected \(k, 4\)"),
    ("wrong_f_shape", r"returned F of shape \(9, 2\) for X of shape \(10, 4\)"),
    ("evaluates_a_vector", r"asked to evaluate an array of shape \(1, 3\); expected \(n, 4\)"),
    ("evaluates_outside", r"asked to evaluate a point outside the box: row 1"),
    ("returns_outside", r"returned a point outside the box: row 9"),
    ("overspends", r"overspent: \d+ evaluations exceed the cap 72$"),
    ("overspends_quietly", r"overspent: 120 evaluations exceed the cap 72$"),
    ("miscounts", r"reports n_evals = 9; the evaluator counted 10$"),
    ("returns_nothing", r"returned NoneType; expected an object or mapping with X, F"),
    ("never_evaluates", r"returned without evaluating any point$"),
]


@pytest.mark.parametrize("case,message", BREACHES, ids=[c for c, _ in BREACHES])
def test_every_breach_is_one_plugin_error_line(case, message):
    assert budget_cap("reference", 10, 6) == 72  # the cap the overspending cases meet
    with pytest.raises(plugins.PluginError) as e:
        run(f"plugin_cases:{case}")
    text = str(e.value)
    assert "\n" not in text and text.startswith(f"plugin plugin_cases:{case}")
    assert re.search(message, text), text


def test_the_clean_cap_is_exactly_n_t():
    with pytest.raises(plugins.PluginError, match=r"overspent: 120 evaluations exceed the cap "
                                                  r"60$"):
        run("plugin_cases:overspends_quietly", variant="clean")


@pytest.mark.parametrize("name,message", [
    ("no_such_module_here:f", r"cannot import 'no_such_module_here' \(ModuleNotFoundError"),
    ("plugin_cases:absent", r"'plugin_cases' has no attribute 'absent'"),
    ("plugin_cases:not_a_plugin", r"does not take \(fun, lower, upper, \*, pop_size"),
])
def test_a_plugin_that_does_not_load_is_one_line(name, message):
    with pytest.raises(plugins.PluginError, match=message):
        run(name)


def test_unknown_plugin_parameters_are_named():
    with pytest.raises(plugins.PluginError, match=r"where.toml: algorithm.plugin_cases:"
                                                  r"with_params.sigma: unknown parameter \(the "
                                                  r"plugin takes: scale\)"):
        parameters("plugin_cases:with_params", "reference", {"sigma": 1}, "where.toml")


# ------------------------------------------------------------------------------ store ids

names = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,6}", fullmatch=True)
specs = st.builds(lambda m, a: ".".join(m) + ":" + ".".join(a),
                  st.lists(names, min_size=1, max_size=3), st.lists(names, min_size=1,
                                                                    max_size=2))


@given(specs, specs)
def test_store_ids_are_path_safe_and_one_to_one(a, b):
    assert spec_problem(a) is None
    ida = algorithm_id(a)
    assert PATH_SAFE.fullmatch(ida) and spec_of(ida) == a
    assert (algorithm_id(b) == ida) == (a == b)
    assert spec_of("momvo") is None and algorithm_id("momvo") == "momvo"


@pytest.mark.parametrize("bad", ["a b:c", "pkg.:f", "pkg:f:g", "pkg/x:f", "../x"])
def test_a_malformed_name_is_refused_in_one_line(bad):
    cfg = {"name": "t", "seed": 1, "scenarios": ["s1"], "algorithms": ["momvo", bad],
           "runs": 1, "pop_size": 4, "iterations": 2, "variant": "reference"}
    with pytest.raises(ConfigError) as e:
        config_from_dict(cfg, "cfg.toml")
    assert str(e.value).startswith("cfg.toml: algorithms: ") and "\n" not in str(e.value)


# ------------------------------------------------------------------------------ entry points


def test_an_installed_entry_point_appears_by_name(tmp_path, monkeypatch):
    """A real distribution's metadata on sys.path (what `pip install` writes)."""
    dist = tmp_path / "my_es-1.2.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: my-es\nVersion: 1.2\n")
    (dist / "entry_points.txt").write_text(f"[{plugins.GROUP}]\nmy-es = {MU_LAMBDA}\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    plugins.resolve.cache_clear()
    try:
        assert plugins.is_plugin("my-es", {})
        res = run("my-es")
        assert res.algorithm == "my-es" and res.n_evals == 60
        record = plugins.resolve("my-es").record()
        assert record["distribution"] == "my-es 1.2" and record["spec"] == MU_LAMBDA
        cfg = config_from_dict({"name": "t", "seed": 1, "scenarios": ["s1"],
                                "algorithms": ["my-es"], "runs": 1, "pop_size": 4,
                                "iterations": 2, "variant": "reference"}, "cfg.toml")
        check_plugins(cfg, "cfg.toml")
    finally:
        plugins.resolve.cache_clear()


# ------------------------------------------------------------------------------ pymoo adapter

PYMOO = "examples.plugins.pymoo_adapter:optimize"


@pytest.mark.parametrize("algorithm", ["nsga2", "smsemoa", "moead"])
def test_the_pymoo_adapter_spends_exactly_n_t(algorithm):
    pytest.importorskip("pymoo", reason="the optional extra 'peers' (pymoo) is not installed")
    fun = Counting()
    res = run(PYMOO, pop=10, iters=7, variant="clean", fun=fun, algorithm=algorithm)
    assert res.n_evals == fun.rows == 70
    np.testing.assert_array_equal(res.F, zdt1(res.X))
    assert brute_nondominated(res.F).all()
    again = run(PYMOO, pop=10, iters=7, variant="clean", algorithm=algorithm)
    np.testing.assert_array_equal(res.X, again.X)


def test_without_pymoo_the_adapter_is_one_line(monkeypatch):
    for name in ["pymoo", *(m for m in sys.modules if m.startswith("pymoo."))]:
        monkeypatch.setitem(sys.modules, name, None)  # an import of it raises ImportError
    monkeypatch.delitem(sys.modules, "examples.plugins.pymoo_adapter", raising=False)
    plugins.resolve.cache_clear()
    try:
        cfg = config_from_dict({"name": "t", "seed": 1, "scenarios": ["s1"],
                                "algorithms": [PYMOO], "runs": 1, "pop_size": 4,
                                "iterations": 2, "variant": "reference"}, "cfg.toml")
        with pytest.raises(ConfigError) as e:
            check_plugins(cfg, "cfg.toml")
    finally:
        plugins.resolve.cache_clear()
    text = str(e.value)
    assert "\n" not in text and "pymoo is not installed (the optional extra 'peers'" in text


# ------------------------------------------------------------------------------ example configs

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "plugins"
CONFIGS = EXAMPLES.parents[1] / "configs"


@pytest.mark.parametrize("example,reference", [
    ("mu_lambda_smoke.toml", "smoke.toml"),
    pytest.param("mu_lambda_benchmark.toml", "benchmark.toml", marks=pytest.mark.skipif(
        not (CONFIGS / "benchmark.toml").exists(), reason="configs/benchmark.toml (issue 13) "
        "is not on this branch")),
])
def test_the_example_configs_keep_the_reference_protocols(example, reference):
    """What compare checks (pipeline.compare.PROTOCOL and the scenarios) is the reference's."""
    from pipeline.compare import PROTOCOL
    from pipeline.config import load_config

    mine, ref = load_config(EXAMPLES / example), load_config(CONFIGS / reference)
    for key in (*PROTOCOL, "scenarios", "world"):
        assert getattr(mine, key) == getattr(ref, key), key
    assert mine.algorithms == (MU_LAMBDA,)
