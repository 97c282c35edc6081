"""The report: SQL tables over a tiny real study, statistics from the SQL scores, figures,
report.md, partial and empty stores, unknown algorithms, the `report` command, the layers,
the literal ablation config."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import paper
from analysis.figures import cd_groups
from analysis.inventory import compress_missing
from analysis.tables import scenario_ranks
from pipeline.config import load_config

ROOT = Path(__file__).resolve().parent.parent


def test_scenario_ranks_average_ties_like_scipy():
    """Ties share the average rank (scipy's rankdata); a scenario ranks what it has."""
    from scipy.stats import rankdata

    x = [1.0, 2.0, 2.0, 3.0, 2.0]
    df = pd.DataFrame({"scenario": ["s1"] * 5 + ["s2"] * 2,
                       "algorithm": [*paper.ALGORITHMS, "mssa", "momvo"],
                       "score": [*x, 5.0, np.nan]})
    assert scenario_ranks(df, "score") == [*rankdata(x), 1.0, None]


def test_analysis_never_imports_pipeline():
    """The layers point one way: pipeline uses analysis, analysis never pipeline."""
    pattern = re.compile(r"^\s*(from|import) pipeline\b", re.MULTILINE)
    offenders = [p.relative_to(ROOT).as_posix() for p in (ROOT / "analysis").rglob("*.py")
                 if pattern.search(p.read_text(encoding="utf-8"))]
    assert offenders == []


# ----------------------------------------------------------------------------------- pieces


def test_compress_missing_and_cd_groups():
    keys = [("s1", "mogwo", r) for r in (0, 1, 2, 5)] + [("s2", "momvo", 3)]
    assert compress_missing(keys) == ["s1/mogwo runs 0-2, 5", "s2/momvo run 3"]
    # Demsar's example shape: ranks 1, 2, 2.5, 4 with CD 1.6 -> groups {1, 2, 2.5}, {2.5, 4}.
    assert cd_groups([2.5, 1.0, 4.0, 2.0], 1.6) == [(0, 2), (2, 3)]
    assert cd_groups([1.0, 3.0], 1.0) == []


@pytest.mark.parametrize("name, factor", [
    ("topsis-minmax", "world.topsis_normalization = 'minmax'"),
    ("heading-goal", "world.initial_heading = 'goal'"),
    ("constraint-printed", "world.constraint = 'paper'"),
    ("flight-pid", "flight.paper_literal = True"),
])
def test_each_reading_of_the_family_changes_one_factor_against_paper(name, factor):
    from analysis.family import changes

    base = load_config(ROOT / "configs" / "paper.toml")
    cfg = load_config(ROOT / "configs" / f"{name}.toml")
    assert cfg.name == name and changes(cfg.to_dict(), base.to_dict()) == [factor]
    assert (cfg.scenarios, cfg.algorithms, cfg.runs) == (base.scenarios, base.algorithms,
                                                         base.runs)
