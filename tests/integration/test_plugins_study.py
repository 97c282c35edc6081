"""A plugin in a real study (docs/plugins.md): a plugin that raises fails its missions with one
PluginError line, the study goes on, and the manifest records the plugin's source. The plugin
contract itself is checked in tests/test_plugins.py."""

from __future__ import annotations

import json

from pipeline.config import check_plugins, config_from_dict
from pipeline.runner import run_study
from planner.plugin_ids import algorithm_id

MU_LAMBDA = "examples.plugins.mu_lambda:optimize"


# ------------------------------------------------------------------------------ in a study


def test_a_failing_plugin_fails_its_missions_and_the_study_goes_on(tmp_path):
    cfg = config_from_dict({"name": "t", "seed": 5, "scenarios": ["s1"],
                            "algorithms": ["plugin_cases:raises", MU_LAMBDA], "runs": 1,
                            "pop_size": 6, "iterations": 3, "variant": "reference"}, "cfg.toml")
    check_plugins(cfg, "cfg.toml")
    summary = run_study(cfg, tmp_path / "s", executor="serial")
    assert summary.done == 1
    [(label, error)] = summary.failed
    assert label == "s1/plugin_cases--raises/run=000"
    assert error.startswith("PluginError: plugin plugin_cases:raises raised ZeroDivisionError")
    assert "\n" not in error
    record = json.loads((tmp_path / "s" / "failed" /
                         "s1__plugin_cases--raises__run=000.json").read_text())
    assert "ZeroDivisionError" in record["error"]
    done = tmp_path / "s" / "tables" / "missions" / "scenario=s1" / \
        f"algorithm={algorithm_id(MU_LAMBDA)}" / "run=000.parquet"
    assert done.exists()
    manifest = json.loads((tmp_path / "s" / "manifest.json").read_text())
    assert manifest["plugins"][algorithm_id(MU_LAMBDA)]["source_sha256"]
