"""Everything the report shows, computed from a study's DuckDB views: `compute(...)`.

Runs the queries of analysis/sql/ on a connection the caller opened, then every test on them,
Tables 3-10, the findings and the figures (drawn into the folder the caller gives). The
result is plain data; analysis.markdown writes it as Markdown.

The pieces, one job each:
  queries       running analysis/sql/*.sql and the criteria's queries
  criteria      every criterion tested, declared once
  significance  Friedman and post hoc tests, run-level tests
  tables        Tables 3-10 as long frames, the paper's values beside ours
  claims        the paper's Section 5 claims checked against our numbers
  verdict       what the study finds
  figures       the figures as jobs (figure_reads reads the views, plots and plot_flight
                draw, painter runs the drawing)
  inventory     what the store holds (read by the caller)
  clean_study   the ranking beside the clean study's
  errata        the paper's errata and the checks on its own tables
  agreement     the cells of Tables 3-10 where we and the paper disagree
  replay        every mission as the HTML report's viewer replays it
  convergence   the convergence curves, when the store has them
  benchmark     the benchmark over instances, when the study is one
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import duckdb
import pandas as pd

from analysis import benchmark, figures
from analysis.agreement import Agreement, agreement
from analysis.claims import paper_claims
from analysis.convergence import Convergence, convergence
from analysis.criteria import by_key
from analysis.formatting import alg_order
from analysis.inventory import Inventory
from analysis.painter import FigureFile, Job, Painter
from analysis.plots import cd_groups
from analysis.queries import QueryFailure, criterion_frames, hold, try_sql
from analysis.replay import Replay, replay
from analysis.significance import (
    CriterionTests,
    RankAnalysis,
    all_criterion_tests,
    rank_analyses,
    run_levels,
)
from analysis.stopwatch import Stopwatch
from analysis.tables import Skipped, Table, build_tables
from analysis.verdict import Findings, findings

QUERIES = ("table3_ms", "table4_hv", "table5_c", "table6_pl_et", "scores", "runs",
           "front_runs", "mean_case", "z_fluctuation", "outcomes")


@dataclass(frozen=True)
class CdDiagram:
    """A critical-difference diagram: mean ranks, the Nemenyi CD, the groups it joins."""

    mean_ranks: dict[str, float]
    cd: float
    groups: list[tuple[int, int]]  # spans of the ascending mean ranks (analysis.plots.cd_groups)


@dataclass(frozen=True, eq=False)
class Results:
    """Everything the report shows, computed from the store."""

    failures: list[QueryFailure]  # queries that could not run
    analyses: dict[str, RankAnalysis]  # the rank analyses by criterion (also the clean study's)
    tests: tuple[CriterionTests, ...]  # every test, per criterion
    tables: list[Table]
    skipped: list[Skipped]  # tables not built
    findings: Findings
    figures: list[FigureFile]
    no_scenarios: bool  # no manifest: Figs. 4-9 and the animation are left out
    outcomes: pd.DataFrame | None  # successes and collisions per scenario x algorithm
    agreement: dict[str, Agreement]  # by table name
    runs: pd.DataFrame | None  # the `runs` query: one row per mission (box plots)
    front_runs: pd.DataFrame | None  # the `front_runs` query: first-step indicators per mission
    cd: dict[str, CdDiagram]  # by criterion, those with a Friedman result
    replay: Replay  # every mission, for the HTML report's viewer
    convergence: Convergence | None  # None until a store has a `convergence` view
    # the benchmark over instances (analysis/benchmark.py); None unless the study is one
    benchmark: benchmark.BenchmarkResults | None = None


def compute(con: duckdb.DuckDBPyConnection, inv: Inventory, figures_dir: Path,
            gif_frames: int = 0, painter: Painter | None = None,
            watch: Stopwatch | None = None, earlier: Path | None = None) -> Results:
    """Run the queries and every test on them, build the tables, findings and figures.

    gif_frames = 0 draws no animation;
    `painter` draws the figures (by default here; with workers, while the replay is read);
    `earlier`, the folder of the study's previous report, whose figures drawn from the same
    inputs are copied rather than drawn (analysis.painter);
    `watch`, if given, books the phases "statistics", "replay" and "figures" (the wait for
    the figures after the replay).
    """
    watch = watch or Stopwatch()
    watch.restart()
    hold(con)  # the small views read once, not once per query
    q, failures = try_sql(con, QUERIES)
    frames = criterion_frames(con)
    analyses = rank_analyses(frames.means)
    levels = run_levels(frames.runs)
    tables, skipped = build_tables(q, analyses, inv.runs)
    missions = con.execute("SELECT * FROM missions ORDER BY scenario, algorithm, run").df()
    claims = paper_claims(q["table3_ms"], q["table4_hv"], q["table5_c"], q["table6_pl_et"],
                          q["z_fluctuation"], analyses, missions)
    scenarios = inv.scenarios()
    cd = {key: CdDiagram(ra.mean_ranks(), ra.cd, cd_groups(sorted(ra.mean_ranks().values()),
                                                             ra.cd))
          for key, ra in analyses.items() if ra.result is not None}
    tests = all_criterion_tests(analyses, levels)
    found = findings(q, analyses, levels, claims, inv.partial)
    agreed = {t.name: agreement(t) for t in tables}
    bench = benchmark.compute(missions)
    watch.lap("statistics")
    drawn = (painter or Painter()).start(
        _figure_jobs(con, scenarios, q, cd, figures_dir, gif_frames)
        + (benchmark.figure_jobs(bench, figures_dir) if bench is not None else []), earlier)
    try:
        rp = replay(con, scenarios)
        curves = convergence(con)
        watch.lap("replay")
    finally:
        figs = drawn()
    watch.lap("figures")
    if bench is not None:
        bench = replace(bench, figures=[f for f in figs if benchmark.is_figure(f)])
        figs = [f for f in figs if not benchmark.is_figure(f)]
    return Results(failures, analyses, tests, tables, skipped, found, figs, not scenarios,
                   q["outcomes"], agreed, q["runs"], q["front_runs"], cd, rp, curves, bench)


def _figure_jobs(con: duckdb.DuckDBPyConnection, scenarios: dict[str, dict],
                 q: dict[str, pd.DataFrame | None], cd: dict[str, CdDiagram], out: Path,
                 gif_frames: int) -> list[Job]:
    """Figs. 3-10 and the animation from the query results and the rank analyses."""
    mc = q["mean_case"]
    mean_case = ({(s, a): int(r) for s, a, r in zip(mc["scenario"], mc["algorithm"], mc["run"],
                                                    strict=True)} if mc is not None else {})
    if not scenarios:  # no manifest: start, goal and obstacles are unknown to the store
        mean_case = {}
    runs = {}
    if q["runs"] is not None:
        for col in (by_key(key).column for key in figures.BOXES):
            runs[col] = {s: {a: g.loc[g["algorithm"] == a, col].to_numpy(dtype=float)
                             for a in alg_order(g["algorithm"])}
                         for s, g in q["runs"].groupby("scenario")}
    drawn = {key: (d.mean_ranks, d.cd) for key, d in cd.items()
             if by_key(key).paper_ff_lsd is not None}  # the criteria the paper ranks
    return figures.figure_jobs(con, scenarios, mean_case, runs, drawn, out, gif_frames)
