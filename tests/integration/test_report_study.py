"""The report over a tiny real study: SQL tables, statistics from the SQL scores, figures,
report.md, partial and empty stores, unknown algorithms, the `report` command. The pure parts
(ranks, groups, the layers, the family's readings) are in tests/test_report.py."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hostile import ENV
from PIL import Image

from analysis import paper
from analysis import stats as st
from analysis.formatting import alg_order, names
from analysis.markdown.store import status_lines
from analysis.queries import SQL_DIR, run_sql
from analysis.verdict import widest_paper_gap
from pipeline import store
from pipeline.catalog import connect, query
from pipeline.config import load_config
from pipeline.report import build_report, read_inventory
from pipeline.runner import run_study

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "tests" / "data" / "report_tiny.toml"
CFG = load_config(CONFIG)
N_SCEN, N_ALG, N_RUNS = len(CFG.scenarios), len(CFG.algorithms), CFG.runs
FRAMES = 4  # the GIF is checked, not watched


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    """The tiny study, with a `clean` sibling (a copy) so the comparison section is built."""
    base = tmp_path_factory.mktemp("report")
    out = base / "report_tiny"
    summary = run_study(CFG, out, executor="serial")
    assert summary.done == N_SCEN * N_ALG * N_RUNS and not summary.failed
    shutil.copytree(out, base / "clean")
    return out


@pytest.fixture(scope="module")
def built(study) -> Path:
    return build_report(study, gif_frames=FRAMES).path


# ----------------------------------------------------------------------------------- SQL

EXPECTED_ROWS = {
    "table3_ms": N_SCEN * N_ALG, "table4_hv": N_SCEN * N_ALG,
    "table5_c": N_SCEN * N_ALG * (N_ALG - 1), "table6_pl_et": N_SCEN * N_ALG,
    "scores": N_SCEN * N_ALG, "runs": N_SCEN * N_ALG * N_RUNS,
    "front_runs": N_SCEN * N_ALG * N_RUNS, "mean_case": N_SCEN * N_ALG,
    "z_fluctuation": N_SCEN * N_ALG, "outcomes": N_SCEN * N_ALG,
}


def _ends_with_order_by(sql: str) -> bool:
    """Whether the outermost query's last clause is ORDER BY (not one inside a window)."""
    body = re.sub(r"--[^\n]*", "", sql).upper()
    depth, top = 0, []
    for ch in body:  # keep only the text at parenthesis depth 0
        depth += ch == "("
        top.append(ch if depth == 0 else " ")
        depth -= ch == ")"
    flat = " ".join("".join(top).split())
    at = flat.rfind("ORDER BY")
    return at >= 0 and not re.search(r"\b(SELECT|FROM|WHERE|GROUP|QUALIFY|LIMIT)\b", flat[at:])


def test_every_sql_file_runs_ends_with_order_by_and_returns_the_expected_rows(built, study):
    files = {p.stem: p for p in sorted(SQL_DIR.glob("*.sql"))}
    assert set(files) == set(EXPECTED_ROWS)
    con = connect(study)
    try:
        for name, path in files.items():
            assert _ends_with_order_by(path.read_text()), name
            df = run_sql(con, name)
            assert len(df) == EXPECTED_ROWS[name], name
            assert df.notna().any(axis=None), name
    finally:
        con.close()


def test_sql_takes_the_algorithm_order_from_the_algorithms_view(built, study):
    for path in sorted(SQL_DIR.glob("*.sql")):  # no query types the order in
        assert not any(f"'{a}'" in path.read_text() for a in paper.ALGORITHMS), path.name
    con = connect(study)
    try:
        view = con.execute("SELECT * FROM algorithms ORDER BY position").fetchall()
    finally:
        con.close()
    assert view == [(a, i, paper.label(a)) for i, a in enumerate(paper.ALGORITHMS, start=1)]


def test_report_ranks_are_analysis_stats_ranks_of_the_sql_means(built, study):
    con = connect(study)
    try:
        scores = run_sql(con, "scores")
        missions = con.execute("SELECT scenario, algorithm, avg(path_length_km) AS m "
                               "FROM missions GROUP BY ALL ORDER BY ALL").df()
    finally:
        con.close()
    algs = alg_order(scores["algorithm"])
    X = scores.pivot(index="scenario", columns="algorithm", values="path_length")[algs]
    # Scores are the SQL means of the missions table.
    want = missions.pivot(index="scenario", columns="algorithm", values="m")[algs].to_numpy()
    np.testing.assert_allclose(X.to_numpy(), want, rtol=1e-12)
    res = st.friedman(X.to_numpy())
    t7 = pd.read_csv(built.parent / "tables" / "table7_pl_ranks.csv")
    ranks = t7.pivot(index="scenario", columns="algorithm", values="rank")[algs]
    np.testing.assert_array_equal(ranks.to_numpy(dtype=float), res.ranks)
    sums = dict(zip(algs, res.rank_sums, strict=True))
    assert dict(zip(t7["algorithm"], t7["rank_sum"], strict=True)) == sums
    t9 = pd.read_csv(built.parent / "tables" / "table9_pl_pairs.csv")
    assert len(t9) == N_ALG * (N_ALG - 1) // 2
    for r in t9.itertuples():
        assert (r.rank_sum_i, r.rank_sum_j) == (sums[r.algorithm_i], sums[r.algorithm_j])
        assert r.difference == pytest.approx(abs(sums[r.algorithm_i] - sums[r.algorithm_j]))


# ----------------------------------------------------------------------------------- report


def test_report_builds_tables_figures_and_the_verdict(built, study):
    text = built.read_text()
    out = built.parent
    for name in ("table3_ms", "table4_hv", "table5_c", "table6_pl_et", "table7_pl_ranks",
                 "table8_time_ranks", "table9_pl_pairs", "table10_time_pairs"):
        assert (out / "tables" / f"{name}.csv").stat().st_size > 0
        assert (out / "tables" / f"{name}.md").read_text().startswith("## Table")
    for heading in ("## 1. What the study finds", "## 2. The store", "## 3. Tables 3-10",
                    "## 4. Statistics", "## 5. Figures", "## 6. Paper protocol beside the clean",
                    "## 7. The paper's errata"):
        assert heading in text
    manifest = store.read_manifest(study)
    assert manifest["content_sha256"] in text and "(matches the files)" in text
    assert "Complete: all 30 missions" in text and "PARTIAL" not in text
    # Every figure the report links exists and is a real image.
    linked = re.findall(r"\]\(figures/([^)]+)\)", text)
    names = set(linked)
    assert {"box_path_length_km.png", "box_flight_time_s.png", "cd_path_length.png",
            "fig3_fronts_s1.png", "fig4_path_s5_momvo.png", "fig5_tracking_s5_momvo.png",
            "fig9_tracking_s5_mopso.png", "animation_s5_momvo.gif"} <= names
    for name in linked:
        with Image.open(out / "figures" / name) as im:
            assert im.size[0] > 200
            if name.endswith(".gif"):
                assert im.n_frames == FRAMES
    # The errata are listed, and the paper's own statistics recomputed.
    assert text.count("\n10. ") == 1 and "F_F = 27.2500 (printed 27.25)" in text


def test_both_reports_show_how_the_store_ran_from_its_provenance(built, study):
    """The execution section's mission count and workers are the provenance table's, in
    report.md and in report.html, whose timeline is a PNG inside the page."""
    _, rows = query(study, "SELECT count(*), count(DISTINCT worker_pid) FROM provenance")
    missions, workers = rows[0]
    text = built.read_text()
    page = built.with_name("report.html").read_text()
    said = f"{missions} missions on {workers} worker processes"
    assert "## Execution" in text and said in text
    assert 'id="execution"' in page and said in page
    section = page[page.index('id="execution"'):]
    assert 'src="data:image/png;base64,' in section and "figures/" not in section


def test_paper_values_sit_beside_ours(built):
    t3 = pd.read_csv(built.parent / "tables" / "table3_ms.csv")
    s1 = t3[t3["scenario"] == "s1"].set_index("algorithm")
    for alg in CFG.algorithms:
        assert s1.loc[alg, "paper_mean"] == paper.TABLE3_MS[alg]["mean"]
    assert t3[t3["scenario"] != "s1"]["paper_mean"].isna().all()
    t6 = pd.read_csv(built.parent / "tables" / "table6_pl_et.csv")
    row = t6[(t6["scenario"] == "s5") & (t6["algorithm"] == "momvo")].iloc[0]
    assert row["paper_pl_mean"] == paper.TABLE6_PL["s5"]["momvo"]["mean"]
    assert row["paper_et_mean"] == paper.TABLE6_ET["s5"]["momvo"]["mean"]
    assert (t6["runs_expected"] == N_RUNS).all()
    t9 = pd.read_csv(built.parent / "tables" / "table9_pl_pairs.csv")
    r = t9[(t9["algorithm_i"] == "mssa") & (t9["algorithm_j"] == "momvo")].iloc[0]
    assert r["paper_difference"] == 6 and bool(r["paper_underlined"])


def test_verdict_names_the_best_algorithm_from_the_numbers(built, study):
    con = connect(study)
    try:
        means = con.execute("SELECT scenario, algorithm, avg(path_length_km) AS m FROM missions "
                            "GROUP BY ALL ORDER BY ALL").df()
    finally:
        con.close()
    wide = means.pivot(index="scenario", columns="algorithm", values="m")
    algs = alg_order(wide.columns)
    res = st.friedman(wide[algs].to_numpy())
    best = [a for a, r in zip(algs, res.mean_ranks, strict=True) if r == res.mean_ranks.min()]
    text = built.read_text()
    verdict = text[text.index("**Path length**"):text.index("**Elapsed time")]
    assert f"Best: {names(best)} (" in verdict
    assert f"F_F = {res.iman_davenport:.2f}" in verdict


def test_the_et_example_cites_the_paper_s_widest_gap_in_a_scenario_of_the_study(built):
    """The paper's ET example comes from the study's own scenarios, ours beside it."""
    t6 = pd.read_csv(built.parent / "tables" / "table6_pl_et.csv")
    gap = widest_paper_gap(t6)
    et = {s: {a: paper.TABLE6_ET[s][a]["mean"] for a in CFG.algorithms} for s in ("s1", "s5")}
    widest = max(et, key=lambda s: max(et[s].values()) - min(et[s].values()))
    assert gap.scenario == widest and gap.scenario in set(t6["scenario"])
    assert (gap.paper_slow, gap.paper_fast) == (max(et[widest].values()),
                                                min(et[widest].values()))
    mine = t6[t6["scenario"] == widest].set_index("algorithm")["et_mean"]
    assert (gap.ours_slow, gap.ours_fast) == (mine[gap.slow], mine[gap.fast])
    text = built.read_text()
    assert f"in scenario {widest}, where ours are {gap.ours_slow:.1f} s" in text
    assert "848.05 s in scenario 3" not in text
    assert widest_paper_gap(t6.assign(scenario="custom")) is None  # no scenario of the paper


# ----------------------------------------------------------------------------------- bad input


def test_partial_store_names_missing_missions_and_marks_tables(study, tmp_path):
    part = tmp_path / "partial"
    shutil.copytree(study, part, ignore=shutil.ignore_patterns("report"))
    store.mission_path(part, "missions", "s1", "mogwo", 1).unlink()  # interrupted mid-write
    store.remove_mission(part, ("s5", "nsga2", 2))
    built = build_report(part, gif_frames=0)
    path = built.path
    text = path.read_text()
    assert "PARTIAL STORE: 2 of 30 missions are missing" in text
    assert "s1/mogwo run 1" in text and "s5/nsga2 run 2" in text
    assert "s1/mogwo: n = 2 of 3 runs" in text and "s5/nsga2: n = 2 of 3 runs" in text
    for name in ("table3_ms", "table6_pl_et", "table7_pl_ranks", "table9_pl_pairs"):
        assert "n = 2 of 3 runs" in (path.parent / "tables" / f"{name}.md").read_text(), name
    assert "does NOT match" in text  # the manifest's hash is of the full store
    assert built.status == "PARTIAL: 2 of 30 missions missing"


def test_manifest_marked_incomplete_and_empty_store(study, tmp_path):
    full = tmp_path / "full"
    shutil.copytree(study, full, ignore=shutil.ignore_patterns("report"))
    manifest = json.loads((full / "manifest.json").read_text())
    store.write_json(full / "manifest.json", {**manifest, "complete": False})
    inv = read_inventory(full)
    assert inv.partial and not inv.missing
    assert "marks the study incomplete" in " ".join(status_lines(inv))
    flagged = tmp_path / "flagged"
    shutil.copytree(study, flagged, ignore=shutil.ignore_patterns("report", "tables"))
    manifest = json.loads((flagged / "manifest.json").read_text())
    store.write_json(flagged / "manifest.json", {**manifest, "complete": False})
    text = build_report(flagged).path.read_text()  # no missions at all
    assert "PARTIAL STORE: 30 of 30 missions are missing" in text
    assert "s1/mogwo runs 0-2" in text and "no table or figure could be built" in text


def test_unknown_algorithms_sort_last_by_id_and_the_report_still_builds(study, tmp_path):
    """A baseline or plugin the paper does not know (here two renamed ones) follows its five."""
    odd = tmp_path / "odd"
    shutil.copytree(study, odd, ignore=shutil.ignore_patterns("report", "metrics", "coverage"))
    manifest = json.loads((odd / "manifest.json").read_text())
    for old, new in (("mopso", "zz_plugin"), ("nsga2", "random")):
        for folder in (odd / "tables").glob(f"*/scenario=*/algorithm={old}"):
            folder.rename(folder.with_name(f"algorithm={new}"))
        manifest["files"] = {k.replace(f"/algorithm={old}/", f"/algorithm={new}/"): v
                             for k, v in manifest["files"].items()}
    store.write_json(odd / "manifest.json", manifest)  # the views read the manifest's files
    text = build_report(odd, gif_frames=0).path.read_text()
    order = ["mssa", "momvo", "mogwo", "random", "zz_plugin"]
    tables = odd / "report" / "tables"
    for name in ("table3_ms", "table6_pl_et", "table7_pl_ranks"):
        df = pd.read_csv(tables / f"{name}.csv")
        for _, sub in df.groupby("scenario"):
            assert list(sub["algorithm"]) == order, name
    t5 = pd.read_csv(tables / "table5_c.csv")
    assert list(dict.fromkeys(t5["a"])) == order
    t9 = pd.read_csv(tables / "table9_pl_pairs.csv")
    assert list(zip(t9["algorithm_i"], t9["algorithm_j"], strict=True))[-1] == ("random",
                                                                              "zz_plugin")
    assert f"{2 * N_SCEN * N_RUNS} missions in the store are not in the config" in text


def cli(*argv):
    return subprocess.run([sys.executable, "-m", "pipeline", *map(str, argv)], cwd=ROOT,
                          capture_output=True, text=True, env=ENV)


def test_report_on_a_missing_or_empty_folder_exits_2_with_one_line(tmp_path):
    r = cli("report", tmp_path / "nowhere")
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip().count("\n") == 0 and "no such study folder" in r.stderr
    (tmp_path / "empty").mkdir()
    r = cli("report", tmp_path / "empty")
    assert r.returncode == 2 and "not a study folder" in r.stderr
    assert not (tmp_path / "empty" / "report").exists()


def test_several_reports_in_one_command_are_each_report_alone(study, tmp_path):
    """`report A B` builds them two at a time in worker processes, the figures drawn there;
    each report.md is the one a lone build writes.  A missing folder among them refuses the
    command before any report is written."""
    copies = []
    for where in ("a", "b", "c"):
        copies.append(tmp_path / where / study.name)
        shutil.copytree(study, copies[-1], ignore=shutil.ignore_patterns("report"))
    r = cli("report", copies[0], tmp_path / "nowhere")
    assert r.returncode == 2 and "nowhere: no such study folder" in r.stderr
    assert not (copies[0] / "report").exists()
    r = cli("report", copies[0], copies[1])
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("report: ") == 2 and str(copies[1]) in r.stdout.splitlines()[1]
    alone = build_report(copies[2]).path.read_text()
    for c in copies[:2]:  # the same but for the folder the report names
        assert (c / "report" / "report.md").read_text() == alone.replace(
            str(copies[2]), str(c))
        assert sorted(p.name for p in (c / "report" / "figures").iterdir()) == sorted(
            p.name for p in (copies[2] / "report" / "figures").iterdir())


def test_the_report_counts_successes_and_collisions_per_cell(built, study):
    """The outcomes table is the missions' own status, counted (issue 11: honest status)."""
    con = connect(study)
    try:
        rows = con.execute("SELECT scenario, algorithm, count(*) FILTER (success), "
                           "count(*) FILTER (status = 'collision') FROM missions "
                           "GROUP BY ALL").fetchall()
    finally:
        con.close()
    text = built.read_text()
    assert "### Outcomes" in text
    for s, a, ok, hit in rows:
        row = next(line for line in text.splitlines()
                   if line.startswith(f"| {s} | {paper.label(a)} | {N_RUNS} |"))
        assert row.split(" | ")[3:5] == [str(ok), str(hit)]
