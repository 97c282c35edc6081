"""The budget sweep end to end on a tiny protocol: every budget an ordinary store, the sweep report
with its parts. Its statistics against scipy and the first-step reference front are in
tests/test_sweep.py."""

import pytest

from pipeline.config import config_from_dict
from pipeline.sweep import run_sweep

BASE = {"name": "paper", "seed": 5, "scenarios": ["s1", "s4"], "algorithms": ["momvo", "nsga2",
        "mssa"], "runs": 3, "pop_size": 4, "iterations": 3}


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    path = run_sweep(out, {"paper": config_from_dict(BASE, "paper.toml")}, [(4, 3), (8, 5)],
                     executor="serial")
    return out, path.read_text(encoding="utf-8")


def test_every_budget_is_an_ordinary_store_and_the_report_has_its_parts(sweep):
    out, text = sweep
    for name in ("paper-4x3", "paper-8x5"):
        assert (out / name / "manifest.json").exists() and f"[{name}]({name}/)" in text
    assert "## 1. Where the algorithms separate" in text and "## 3. Tests per budget" in text
    figures = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert figures == sorted(f"paper_{q}.png" for q in ("pl_over_line", "infeasible_share",
                                                       "success", "hv_first"))
    assert text.count("| paper |") == 2 * 4  # a row per budget and quantity
