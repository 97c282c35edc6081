"""pipeline.derived (analysis.derive computing): the `metrics` and `coverage` tables against
analysis.metrics, recomputed independently from the fronts Parquet of a tiny real study."""

from __future__ import annotations

import shutil
import tomllib
from itertools import permutations
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from analysis import metrics as M
from pipeline import store
from pipeline.catalog import query
from pipeline.config import config_from_dict
from pipeline.derived import derive
from pipeline.runner import run_study
from pipeline.store import complete_missions

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "tests" / "data" / "report_tiny.toml"
ALGS = ("momvo", "nsga2")  # two are enough for pairs; the report tests run all five
RUNS = 2


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    data = tomllib.loads(CONFIG.read_text())
    data.update(algorithms=list(ALGS), runs=RUNS, name="derive_tiny")
    out = tmp_path_factory.mktemp("derive") / "study"
    summary = run_study(config_from_dict(data, str(CONFIG)), out, executor="serial")
    assert summary.done == 2 * len(ALGS) * RUNS and not summary.failed
    derive(out)
    return out


def rows(root: Path, sql: str) -> list[dict]:
    cols, data = query(root, sql)
    return [dict(zip(cols, r, strict=True)) for r in data]


def independent_fronts(root: Path) -> dict[tuple[str, str, int], np.ndarray]:
    """Preprocessed first-step fronts read straight from the fronts files (not via derive)."""
    out = {}
    for s, a, r in complete_missions(root):
        t = pq.read_table(store.mission_path(root, "fronts", s, a, r)).to_pandas()
        t = t[t["step"] == 1]
        out[(s, a, r)] = M.preprocess_front(t[["f1", "f2"]].to_numpy(),
                                            t["feasible"].to_numpy(dtype=bool))
    return out


def test_one_metrics_row_per_mission_with_keys_from_the_path(study):
    got = rows(study, "SELECT scenario, algorithm, run FROM metrics ORDER BY ALL")
    assert [(r["scenario"], r["algorithm"], r["run"]) for r in got] == complete_missions(study)
    files = sorted((study / "tables" / "metrics").rglob("*.parquet"))
    assert len(files) == 2 * len(ALGS)  # one file per scenario x algorithm
    schema = pq.read_schema(files[0])
    assert "scenario" not in schema.names and "algorithm" not in schema.names
    assert schema.metadata is None  # written without pandas metadata


def test_metrics_match_analysis_metrics_recomputed_from_the_fronts(study):
    fronts = independent_fronts(study)
    got = {(r["scenario"], r["algorithm"], r["run"]): r
           for r in rows(study, "SELECT * FROM metrics ORDER BY ALL")}
    for s in sorted({k[0] for k in fronts}):
        ref = M.reference_front([F for k, F in sorted(fronts.items()) if k[0] == s])
        for key in [k for k in fronts if k[0] == s]:
            F, row = fronts[key], got[key]
            assert row["front_size"] == len(F)
            assert row["ms_diagonal"] == pytest.approx(M.maximum_spread(F), abs=1e-12)
            assert row["ms_zitzler"] == pytest.approx(M.maximum_spread(F, "zitzler"), abs=1e-12)
            assert row["ms_normalized"] == pytest.approx(
                M.maximum_spread(F, "normalized", R=ref.points), abs=1e-12)
            if ref.points.shape[0] == 0:
                assert row["hv_ref_1_1"] == 0.0 and np.isnan(row["igd_plus"])
                continue
            for col, r in (("hv_ref_1_1", (1.1, 1.1)), ("hv_ref_1_0", (1.0, 1.0))):
                want = M.normalized_hypervolume(F, ref.ideal, ref.nadir, r)
                assert row[col] == pytest.approx(want, abs=1e-12)
            want = M.igd_plus(ref.normalize(F), ref.normalize(ref.points))  # inf if F is empty
            if np.isfinite(want):
                assert row["igd_plus"] == pytest.approx(want, abs=1e-12)
            else:
                assert np.isinf(row["igd_plus"])
            assert (row["ideal_f1"], row["nadir_f2"]) == pytest.approx(
                (ref.ideal[0], ref.nadir[1]), abs=1e-12)


def test_front_sizes_and_mission_columns(study):
    got = rows(study, "SELECT m.*, x.path_length_km AS pl, x.mission_time_wall_s AS et "
                      "FROM metrics m JOIN missions x USING (scenario, algorithm, run) "
                      "ORDER BY ALL")
    assert len(got) == 2 * len(ALGS) * RUNS
    for r in got:
        assert r["front_size_raw"] >= r["front_size_feasible"] >= r["front_size"]
        assert r["path_length_km"] == r["pl"] and r["mission_time_wall_s"] == r["et"]
    sizes = rows(study, "SELECT scenario, algorithm, run, count(*) AS n, count_if(feasible) AS f "
                        "FROM fronts WHERE step = 1 GROUP BY ALL ORDER BY ALL")
    by_key = {(r["scenario"], r["algorithm"], r["run"]): r for r in got}
    for s in sizes:
        r = by_key[(s["scenario"], s["algorithm"], s["run"])]
        assert (r["front_size_raw"], r["front_size_feasible"]) == (s["n"], s["f"])


def test_coverage_every_ordered_pair_paired_by_run(study):
    fronts = independent_fronts(study)
    got = rows(study, "SELECT * FROM coverage ORDER BY ALL")
    scenarios = sorted({k[0] for k in fronts})
    assert len(got) == len(scenarios) * len(ALGS) * (len(ALGS) - 1) * RUNS
    for r in got:
        A = fronts[(r["scenario"], r["algorithm"], r["run"])]
        B = fronts[(r["scenario"], r["versus"], r["run"])]
        want = M.coverage(A, B)
        if np.isnan(want):
            assert r["c"] is None and r["versus_size"] == 0  # NULL: nothing to cover
        else:
            assert r["c"] == pytest.approx(want, abs=1e-12)
    pairs = {(r["algorithm"], r["versus"]) for r in got}
    assert pairs == set(permutations(ALGS, 2))


def test_derived_tables_are_outside_the_content_hash(study):
    manifest = store.read_manifest(study)
    assert not any("/metrics/" in p or "/coverage/" in p
                   for p in (f.as_posix() for f in store.run_files(study)))
    assert store.combine(store.content_digests(study)) == manifest["content_sha256"]


def test_rederive_follows_the_store_and_drops_stale_files(study, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(study, copy)
    s, a, r = complete_missions(copy)[-1]
    store.remove_mission(copy, (s, a, r))
    summary = derive(copy)
    assert summary.missions == 2 * len(ALGS) * RUNS - 1
    n = rows(copy, f"SELECT count(*) AS n FROM metrics WHERE scenario = '{s}' AND "
                   f"algorithm = '{a}'")[0]["n"]
    assert n == RUNS - 1
    # A scenario that is gone altogether leaves no derived folder behind.
    for key in [k for k in complete_missions(copy) if k[0] == s]:
        store.remove_mission(copy, key)
    derive(copy)
    assert not (copy / "tables" / "metrics" / f"scenario={s}").exists()
    assert not (copy / "tables" / "coverage" / f"scenario={s}").exists()
