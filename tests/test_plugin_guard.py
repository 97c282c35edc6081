"""Issue 26: what a plugin can no longer do in-process.  The objective it gets exposes nothing
but the call (no cap, count or raw objective to reach), only rows it evaluated come back, with
their true F; ending the interpreter, an over-long id and a builtin without a signature are
one PluginError line; a plugin's modules are fingerprinted (tests/integration has the rerun)."""

from __future__ import annotations

import numpy as np
import pytest

from configmodel import ConfigError
from pipeline.config import check_plugins, config_from_dict
from planner.optimizers import minimize, parameters, plugins
from planner.zdt import zdt1

LOWER, UPPER = np.zeros(4), np.ones(4)


def run(name, pop=10, iters=6, seed=3):
    return minimize(name, zdt1, LOWER, UPPER, pop_size=pop, iterations=iters,
                    rng=np.random.default_rng(seed))


@pytest.mark.parametrize("case,message", [
    ("raises_the_cap", r"raised AttributeError: 'function' object has no attribute 'evaluate'"),
    ("raw_objective", r"raised AttributeError: 'function' object has no attribute 'evaluate'"),
    ("made_up_points", r"returned a point it did not evaluate: row 0 = \["),
    ("better_f", r"returned F that is not the evaluated F: row 0 = \[.*\] \(evaluated \["),
    ("exits", r"raised SystemExit: 0$"),
    ("generator_exit", r"raised GeneratorExit$"),
])
def test_the_budget_and_the_process_are_out_of_the_plugins_reach(case, message):
    with pytest.raises(plugins.PluginError, match=message) as e:
        run(f"attack_plugins:{case}")
    assert "\n" not in str(e.value) and str(e.value).startswith(f"plugin attack_plugins:{case}")


def test_returned_rows_are_the_evaluated_ones_with_their_f():
    res = run("plugin_cases:random_search")
    np.testing.assert_array_equal(res.F, zdt1(res.X))
    half = minimize("plugin_cases:with_params", zdt1, LOWER, UPPER, pop_size=10, iterations=6,
                    rng=np.random.default_rng(4), scale=2.0)  # a subset of the evaluated rows
    assert len(half.X) == 30
    np.testing.assert_array_equal(half.F, zdt1(half.X))


def test_a_store_id_longer_than_a_folder_name_is_refused_at_load():
    name = "plugin_cases:" + "a" * 400
    cfg = config_from_dict({"name": "t", "seed": 1, "scenarios": ["s1"], "algorithms": [name],
                            "runs": 1, "pop_size": 4, "iterations": 2,
                            "variant": "reference"}, "cfg.toml")
    with pytest.raises(ConfigError) as e:
        check_plugins(cfg, "cfg.toml")
    text = str(e.value)
    assert text.startswith("cfg.toml: algorithms: plugin plugin_cases:aaa") and "\n" not in text
    assert "its store id is 414 bytes long; at most 255" in text


def test_a_builtin_without_a_signature_names_the_file_and_the_key():
    cfg = config_from_dict({"name": "t", "seed": 1, "scenarios": ["s1"],
                            "algorithms": ["builtins:breakpoint"], "runs": 1, "pop_size": 4,
                            "iterations": 2, "variant": "reference"}, "cfg.toml")
    with pytest.raises(ConfigError) as e:
        check_plugins(cfg, "cfg.toml")
    text = str(e.value)
    assert text.startswith("cfg.toml: algorithms: plugin builtins:breakpoint: 'breakpoint' has "
                           "no signature to check") and "\n" not in text


def test_a_plugins_helper_modules_are_in_its_parameters(tmp_path, monkeypatch):
    """Every user module the plugin's import loaded, or its module refers to, by file."""
    (tmp_path / "helper_mod.py").write_text("SCALE = 1\n")
    (tmp_path / "uses_helper.py").write_text(
        "import numpy as np\nimport helper_mod\n\n"
        "def optimize(fun, lower, upper, *, pop_size, iterations, rng):\n"
        "    X = lower + rng.random((pop_size, len(lower))) * (upper - lower)\n"
        "    return {'X': X, 'F': fun(X), 'n_evals': pop_size}\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    plugins.resolve.cache_clear()
    try:
        p = parameters("uses_helper:optimize", "reference", {})
        assert sorted(p.sources) == ["helper_mod.py", "uses_helper.py"]  # numpy: a package's
        assert p.distribution is None and p.record_sha256 is None
        assert plugins.resolve("uses_helper:optimize").record()["sources"] == p.sources
    finally:
        plugins.resolve.cache_clear()


def test_an_installed_plugins_distribution_and_record_are_in_its_parameters(tmp_path,
                                                                            monkeypatch):
    """An entry point's distribution: its name, version and RECORD's hash (a reinstall of
    other files is another protocol)."""
    import hashlib

    dist = tmp_path / "my_es-1.2.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: my-es\nVersion: 1.2\n")
    (dist / "entry_points.txt").write_text(
        f"[{plugins.GROUP}]\nmy-es = examples.plugins.mu_lambda:optimize\n")
    record = "my_es/__init__.py,sha256=abc,10\n"
    (dist / "RECORD").write_text(record)
    monkeypatch.syspath_prepend(str(tmp_path))
    plugins.resolve.cache_clear()
    try:
        p = parameters("my-es", "reference", {})
        assert p.distribution == "my-es 1.2"
        assert p.record_sha256 == hashlib.sha256(record.encode()).hexdigest()
        assert "examples/plugins/mu_lambda.py" in p.sources
    finally:
        plugins.resolve.cache_clear()
