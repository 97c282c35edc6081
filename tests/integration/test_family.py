"""The reading family's index: built from the stores alone, its numbers those of the stores."""

import math
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from analysis import paper
from pipeline.catalog import connect
from pipeline.config import config_from_dict
from pipeline.family import build_index
from pipeline.runner import run_study

ROOT = Path(__file__).resolve().parents[2]
BASE = {"name": "paper", "seed": 3, "scenarios": ["s1", "s4"], "algorithms": ["momvo", "nsga2",
        "mssa"], "runs": 2, "pop_size": 10, "iterations": 6}


@pytest.fixture(scope="module")
def family(tmp_path_factory):
    root = tmp_path_factory.mktemp("family")
    paper_cfg = config_from_dict(BASE, "paper.toml")
    minmax = replace(paper_cfg, name="topsis-minmax",
                     world={"topsis_normalization": "minmax"})
    for cfg in (paper_cfg, minmax):
        assert not run_study(cfg, root / cfg.name, executor="serial").failed
    path, ix = build_index(root)
    return root, path.read_text(encoding="utf-8"), ix


def _sql(study: Path, q: str):
    con = connect(study)
    try:
        return con.execute(q).fetchall()
    finally:
        con.close()


def test_every_study_is_a_column_and_says_what_it_changes(family):
    root, text, ix = family
    assert [s.name for s in ix.studies] == ["paper", "topsis-minmax"]
    assert ix.changes["paper"] == [] and ix.changes["topsis-minmax"] == [
        "world.topsis_normalization = 'minmax'"]
    assert "| claim | paper | topsis-minmax |" in text
    assert "`world.topsis_normalization = 'minmax'`" in text


def test_a_path_length_cell_is_rebuilt_from_sql(family):
    root, text, _ = family
    ((ratio,),) = _sql(root / "topsis-minmax", "SELECT avg(path_length_km / straight_line_km "
                       "- 1) FROM missions WHERE scenario = 's4' AND algorithm = 'momvo'")
    ((straight,),) = _sql(root / "paper", "SELECT any_value(straight_line_km) FROM missions "
                          "WHERE scenario = 's4'")
    theirs = paper.TABLE6_PL["s4"]["momvo"]["mean"] / straight - 1
    row = next(line for line in text.splitlines() if line.startswith("| s4 | MOMVO |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[2] == f"{100 * theirs:.1f} %" and cells[4] == f"{100 * ratio:.1f} %"


def test_the_distance_to_table_6_is_the_mean_absolute_log_ratio(family):
    root, text, ix = family
    rows = _sql(root / "paper", "SELECT scenario, algorithm, avg(path_length_km) FROM missions "
                "GROUP BY ALL")
    d = sum(abs(math.log(v / paper.TABLE6_PL[s][a]["mean"])) for s, a, v in rows) / len(rows)
    mine = dict((name, dist) for name, dist, _ in ix.distances)
    assert mine["paper"] == pytest.approx(d, rel=1e-12)
    assert re.search(rf"\| \[paper\]\(paper/report/report.md\) \| {d:.3f} \| {len(rows)} \|",
                     text)


def test_kendall_tau_and_robust_claims(family):
    _, text, ix = family
    tau = ix.kendall[("paper", "topsis-minmax")]
    assert -1.0 <= tau <= 1.0
    assert "## 3. What survives every reading" in text
    robust = [r for r in ix.claims if r.robust]
    assert all(len(set(v for v in r.verdicts if v != "cannot be checked")) == 1 for r in robust)


def test_index_command_is_one_line_and_refuses_an_empty_folder(family, tmp_path):
    root, _, _ = family
    ok = subprocess.run([sys.executable, "-m", "pipeline", "index", str(root)],
                        capture_output=True, text=True, cwd=ROOT)
    assert ok.returncode == 0 and ok.stdout.startswith("index: ")
    bad = subprocess.run([sys.executable, "-m", "pipeline", "index", str(tmp_path)],
                         capture_output=True, text=True, cwd=ROOT)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert "holds no study" in bad.stderr and "Traceback" not in bad.stderr
