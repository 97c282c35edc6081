"""The criterion table (analysis/criteria.py): every analysis takes its criteria from it, and
adding one entry is all a new criterion needs (docs/analysis.md section 2.3, followed here)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from analysis import benchmark, compare, criteria, paper, significance, sweep
from analysis.connection import opened
from analysis.criteria import Criterion
from analysis.markdown.compare import compare_sections
from analysis.markdown.statistics import statistics_section
from analysis.markdown.sweep import sweep_md
from analysis.queries import criterion_frames

ALGS = ["momvo", "mssa", "nsga2"]
SCENARIOS = [f"s{i}" for i in range(1, 7)]
RUNS = 4
# the recipe's example entry: a missions column the store already has
ENERGY = Criterion("energy", "rotor energy", "J", False, "energy_J",
                   ("report", "benchmark", "compare", "sweep"))


def missions(seed: int = 3) -> pd.DataFrame:
    """A synthetic missions view: every column the report's and compare's criteria read."""
    rng = np.random.default_rng(seed)
    rows = []
    for s in SCENARIOS:
        for k, a in enumerate(ALGS):
            for r in range(RUNS):
                pl = 10.0 + k + rng.random()
                rows.append({"scenario": s, "algorithm": a, "run": r,
                             "path_length_km": pl, "straight_line_km": 9.0,
                             "flight_time_s": 50 * pl + rng.random(),
                             "mission_time_wall_s": 50 * pl + 2 * rng.random(),
                             "planning_wall_s": rng.random(),
                             "energy_J": 1e4 * (1 + k) + 100 * rng.random(),
                             "success": bool(rng.random() > 0.2), "reached_goal": True,
                             "collisions_flown": 0, "flown_min_clearance_km": rng.random()})
    return pd.DataFrame(rows)


def metrics(m: pd.DataFrame, seed: int = 4) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    return m[["scenario", "algorithm", "run"]].assign(hv_ref_1_1=rng.random(len(m)),
                                                     ms_diagonal=rng.random(len(m)))


def views(m: pd.DataFrame, mt: pd.DataFrame):
    """An in-memory study: the two views and the algorithm order, as the catalog makes them."""
    def setup(con) -> None:
        con.register("missions_df", m)
        con.register("metrics_df", mt)
        con.execute("CREATE VIEW missions AS SELECT * FROM missions_df")
        con.execute("CREATE VIEW metrics AS SELECT * FROM metrics_df")
        rows = ", ".join(f"('{a}', {i})" for i, a in enumerate(paper.ordered(ALGS), start=1))
        con.execute(f"CREATE VIEW algorithms AS SELECT * FROM (VALUES {rows}) "
                    "AS t(algorithm, position)")
    return opened(setup)


@pytest.fixture
def with_energy(monkeypatch):
    """The recipe: one more entry in the table, nothing else."""
    monkeypatch.setattr(criteria, "TABLE", (*criteria.TABLE, ENERGY))


def test_every_analysis_tests_the_table_criteria_in_its_order():
    m = missions()
    with views(m, metrics(m)) as con:
        frames = criterion_frames(con)
    analyses = significance.rank_analyses(frames.means)
    tests = significance.all_criterion_tests(analyses, significance.run_levels(frames.runs))
    keys = [c.key for c in criteria.criteria("report")]
    assert keys == ["path_length", "elapsed_time", "flight_time", "hv", "ms"]
    assert list(analyses) == keys and [t.key for t in tests] == keys
    b = benchmark.compute(m.assign(scenario=[f"d-easy-{s[1:]:0>2}" for s in m["scenario"]]))
    assert list(b.tests) == [c.key for c in criteria.criteria("benchmark")]
    cmp = compare.compute(m, ["momvo"], ["mssa", "nsga2"], {}, None)
    assert list(cmp.criteria) == [c.key for c in criteria.criteria("compare")]
    values = {10: m[["scenario", "algorithm", "run"]].assign(
        pl_over_line=m["path_length_km"] / 9 - 1, infeasible_share=0.0,
        success=m["success"].astype(float), hv_first=m["energy_J"])}
    assert list(sweep.curves(values)["quantity"].unique()) == [
        c.key for c in criteria.criteria("sweep")]


def test_an_added_criterion_reaches_the_statistics(with_energy):
    m = missions()
    with views(m, metrics(m)) as con:
        frames = criterion_frames(con)
    analyses = significance.rank_analyses(frames.means)
    tests = significance.all_criterion_tests(analyses, significance.run_levels(frames.runs))
    ra = analyses["energy"]
    # independent: scipy's Friedman on the per-scenario means, from pandas, not the SQL
    means = m.groupby(["scenario", "algorithm"])["energy_J"].mean().unstack()[ra.algorithms]
    assert ra.result.chi2 == pytest.approx(
        stats.friedmanchisquare(*means.to_numpy().T).statistic, rel=1e-12)
    np.testing.assert_allclose(ra.X, means.to_numpy(), rtol=1e-12)
    # lower energy is better, and MOMVO spends least by construction: it ranks first
    assert ra.best() == ["momvo"]
    text = "\n".join(statistics_section(tests))
    assert "### Rotor energy" in text
    energy = text.split("### Rotor energy")[1]
    assert f"chi2 = {ra.result.chi2:.3f}" in energy and "Kruskal-Wallis" in energy
    runs = tests[-1].run_level.results["s1"]
    s1 = m[m["scenario"] == "s1"]
    h = stats.kruskal(*[s1.loc[s1["algorithm"] == a, "energy_J"] for a in runs.labels])
    assert runs.h == pytest.approx(h.statistic, rel=1e-12)


def test_an_added_criterion_reaches_compare_and_the_benchmark(with_energy):
    m = missions()
    cmp = compare.compute(m, ["momvo"], ["mssa", "nsga2"], {}, None)
    t = cmp.criteria["energy"]
    block = m.groupby(["scenario", "algorithm"])["energy_J"].mean().unstack()
    for v in t.versus:  # MOMVO has the least energy on every block: better, by hand
        d = block["momvo"] - block[v.reference]
        assert (v.better, v.worse) == (int((d < 0).sum()), int((d > 0).sum())) == (6, 0)
        assert v.p == pytest.approx(stats.wilcoxon(d).pvalue)
    sections = {i: lines for i, _, lines in compare_sections(
        cmp, [], {"pop_size": 1, "iterations": 1, "runs": RUNS, "seed": 1, "variant": "v"})}
    assert "### Rotor energy (J, lower is better)" in sections["tests"]
    assert any("rotor energy" in line for line in sections["verdict"])
    bench = benchmark.compute(m.assign(scenario=[f"d-easy-{s[1:]:0>2}" for s in m["scenario"]]))
    assert "energy" in bench.tests and bench.tests["energy"].friedman is not None


def test_an_added_criterion_reaches_the_sweep(with_energy):
    m = missions()
    values = {e: m[["scenario", "algorithm", "run", "energy_J"]].assign(
        pl_over_line=m["path_length_km"] / 9 - 1, infeasible_share=0.0,
        success=m["success"].astype(float), hv_first=0.5) for e in (10, 20)}
    c = sweep.curves(values)
    energy = c[(c["quantity"] == "energy") & (c["evals"] == 10)]
    means = m.groupby(["scenario", "algorithm"])["energy_J"].mean()
    np.testing.assert_allclose(energy.set_index(["scenario", "algorithm"])["mean"]
                               .reindex(means.index), means, rtol=1e-12)
    (t, _) = sweep.budget_tests(values, "energy")
    wide = m.pivot_table(index=["scenario", "run"], columns="algorithm", values="energy_J")
    assert t.friedman.chi2 == pytest.approx(
        stats.friedmanchisquare(*wide[list(t.algorithms)].to_numpy().T).statistic, rel=1e-12)
    text = sweep_md({"r": values}, {}, {"r": ["r-10"]})
    assert "`r`, rotor energy: the algorithms differ" in text


def test_a_criterion_names_one_of_the_uses():
    with pytest.raises(ValueError, match="'figures': not one of report"):
        criteria.criteria("figures")
    keys = [c.key for c in criteria.TABLE]
    assert len(keys) == len(set(keys))  # a key names one criterion
    assert all(set(c.uses) <= set(criteria.USES) and c.uses for c in criteria.TABLE)
