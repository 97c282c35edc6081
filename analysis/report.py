"""`build_report(root)`: DIR/report/ with Tables 3-10, the statistics, the figures and report.md.

Reads only the store: the manifest, the Parquet run tables (through `pipeline.derived`, which
writes the derived `metrics` / `coverage` tables and rebuilds the catalog) and the DuckDB views,
queried with the files in `analysis/sql/`. Every table is written as CSV and Markdown under
DIR/report/tables/, with the paper's published value beside ours (analysis.paper). The verdict
is composed from the computed numbers; the only fixed prose is the list of the paper's errata.

A missing folder, or one with neither a manifest nor a mission, is a ConfigError (the CLI's
one line, exit 2). A partial store builds what it can: the missing missions are named and every
table built from fewer runs than the config asks for says so ("n = 7 of 10 runs").

This module only orchestrates; the pieces, one job each:
  inventory     what the store holds, missing and partial missions, provenance
  queries       running analysis/sql/*.sql
  significance  Friedman and post hoc tests, run-level tests, Section 4
  tables        Tables 3-10 as CSV and Markdown, the paper's values beside ours
  claims        the paper's Section 5 claims checked against our numbers
  verdict       Section 1, what the study finds
  clean_study   the ranking beside the clean study's
  errata        the paper's errata and the checks on its own tables
  formatting    cells, Markdown tables and algorithm names
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from analysis import figures
from analysis.claims import Claim, paper_claims
from analysis.clean_study import clean_comparison
from analysis.errata import ERRATA, paper_checks
from analysis.formatting import alg_order, names
from analysis.inventory import (
    Inventory,
    compress_missing,
    inventory,
    provenance_lines,
    status_line,
    status_lines,
)
from analysis.queries import run_sql, sql_files, try_sql
from analysis.significance import (
    RankAnalysis,
    RunLevel,
    front_analyses,
    mission_analyses,
    run_levels,
    statistics_section,
)
from analysis.tables import Table, build_tables
from analysis.verdict import findings_section
from pipeline.catalog import connect
from pipeline.derived import derive

# The public entry points: build_report and, for the CLI and the tests, the helpers they use
# from the modules above.
__all__ = ["alg_order", "build_report", "compress_missing", "inventory", "names", "run_sql",
           "sql_files", "status_line"]

REPORT = "report"
QUERIES = ("table3_ms", "table4_hv", "table5_c", "table6_pl_et", "table7_pl_ranks",
           "table8_time_ranks", "table9_pl_pairs", "table10_time_pairs", "runs", "front_runs",
           "mean_case", "z_fluctuation")


@dataclass
class Results:
    """Everything the report shows, computed from the store."""

    tables: list[Table] = field(default_factory=list)
    analyses: dict[str, RankAnalysis] = field(default_factory=dict)
    run_levels: dict[str, RunLevel] = field(default_factory=dict)
    claims: list[Claim] = field(default_factory=list)
    figures: list[figures.FigureFile] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    frames: dict[str, pd.DataFrame | None] = field(default_factory=dict)


def compute(con, inv: Inventory, out: Path, gif_frames: int) -> Results:
    """Run the queries and every test on them, build the tables, claims and figures."""
    res = Results()
    q = {name: try_sql(con, name, res.notes) for name in QUERIES}
    res.frames = q
    res.analyses = {**mission_analyses(q["table7_pl_ranks"], q["table8_time_ranks"]),
                    **front_analyses(q["table3_ms"], q["table4_hv"])}
    res.run_levels = run_levels(q["runs"], q["front_runs"])
    res.tables = build_tables(q, res.analyses, inv.runs, res.notes)
    missions = (con.execute("SELECT scenario, algorithm, run, reached_goal, collisions_flown, "
                            "planned_min_clearance_km FROM missions ORDER BY ALL").df())
    res.claims = paper_claims(q["table3_ms"], q["table4_hv"], q["table5_c"], q["table6_pl_et"],
                              q["z_fluctuation"], res.analyses, missions)
    res.figures = _figures(con, inv, q, res.analyses, out / "figures", gif_frames, res.notes)
    return res


def _figures(con, inv: Inventory, q, an, out: Path, gif_frames: int,
             notes: list[str]) -> list:
    """Figs. 3-10 and the animation from the query results and the rank analyses."""
    mc = q["mean_case"]
    mean_case = ({(s, a): int(r) for s, a, r in zip(mc["scenario"], mc["algorithm"], mc["run"],
                                                    strict=True)} if mc is not None else {})
    runs = {}
    if q["runs"] is not None:
        for col in ("path_length_km", "flight_time_s"):
            runs[col] = {s: {a: g.loc[g["algorithm"] == a, col].to_numpy(dtype=float)
                             for a in alg_order(g["algorithm"])}
                         for s, g in q["runs"].groupby("scenario")}
    cd = {key: (an[key].mean_ranks(), an[key].cd) for key in ("path_length", "elapsed_time")
          if an[key].result is not None}
    scenarios = inv.scenarios()
    if not scenarios:  # no manifest: start, goal and obstacles are unknown to the store
        mean_case = {}
        notes.append("No manifest: Figs. 4-9 and the animation need the resolved scenarios "
                     "(start, goal, obstacles), so they are left out.")
    return figures.build_figures(con, scenarios, mean_case, runs, cd, out, gif_frames)


def compose(inv: Inventory, res: Results | None, clean: list[str] | None) -> str:
    """report.md; with no results (no complete mission) only the store's status."""
    name = (inv.manifest or {}).get("study", inv.root.name)
    out = [f"# Study report: {name}", "",
           f"Built by `python -m pipeline report {inv.root}` from the store alone.", "",
           *[f"> {line}" for line in status_lines(inv)], ""]
    if res is None:
        out += ["No complete mission in the store: no table or figure could be built.", "",
                "## Provenance", "", *provenance_lines(inv)]
        return "\n".join(out) + "\n"
    out += findings_section(res.frames, res.analyses, res.run_levels, res.claims, inv.partial)
    out += ["## 2. The store", "", *[f"- {line}" for line in status_lines(inv)],
            *provenance_lines(inv), ""]
    out += ["## 3. Tables 3-10 (ours beside the paper's)", "",
            "Each table is also in `tables/<name>.csv` (long form, the paper's value in "
            "`paper_*` columns) and `tables/<name>.md`; the queries are `analysis/sql/"
            "<name>.sql`. Tables 3-5: the paper names no scenario, so scenario 1 is shown as "
            "the paper's table and every scenario in the long table.", ""]
    for note in res.notes:
        out.append(f"> {note}")
    for t in res.tables:
        out += [f"### {t.title}", "", *[f"> {n}" for n in t.notes], *([""] if t.notes else []),
                t.markdown, ""]
    out += statistics_section(res.analyses, res.run_levels)
    out += ["## 5. Figures", ""]
    for f in res.figures:
        out += [f"**{f.caption}**", "", f"![{f.caption}](figures/{f.path.name})", ""]
    if clean is not None:
        out += ["## 6. Paper protocol beside the clean study", "", *clean, ""]
    out += ["## 7. The paper's errata (DESIGN.md section 5)", "",
            *[f"{i}. {e}" for i, e in enumerate(ERRATA, start=1)], "",
            "Computed from the paper's own tables (analysis/paper.py):", "",
            *[f"- {line}" for line in paper_checks()], ""]
    out += ["## 8. Method", "",
            "- Fronts: the final archive at planning step 1, feasible members only, raw "
            "(f1, f2), exact duplicates dropped, non-dominated only (specs/analysis.md).",
            "- HV and IGD+ are normalised with the ideal and nadir of the scenario's pooled "
            "reference front (every algorithm and run in the store), so they shift when "
            "missions are added; MS (Table 3) is in raw units.",
            "- C(A, B) pairs run i of A with run i of B; undefined (NULL) when B is empty.",
            "- STD is the sample standard deviation. Ranks: 1 = best, ties averaged. The "
            "Friedman blocks are the scenarios; the post hoc tests are Fisher's LSD on rank "
            "sums (the paper's), Nemenyi and Holm (Derrac z-test), all at alpha = 0.05.",
            "- ET = mission_time_wall_s = simulated flight time + measured planning time; it "
            "depends on the machine, the flight time does not.", ""]
    return "\n".join(out) + "\n"


def build_report(root: Path, gif_frames: int = 96) -> Path:
    """Build DIR/report/ (report.md, tables/, figures/) from the store; returns report.md.

    Raises ConfigError for a missing folder or one that holds no study at all. The report is
    written to a temporary folder and swapped in, so a failed build leaves the old one.
    """
    root = Path(root)
    inv = inventory(root)
    final = root / REPORT
    tmp = root / f".{REPORT}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    res = clean = None
    derive(root)  # also with no mission: drops derived tables an earlier store left behind
    if inv.present:
        con = connect(root)
        try:
            res = compute(con, inv, tmp, gif_frames)
        finally:
            con.close()
        for t in res.tables:
            t.write(tmp / "tables")
        clean = clean_comparison(root, res.analyses)
    (tmp / "report.md").write_text(compose(inv, res, clean), encoding="utf-8")
    shutil.rmtree(final, ignore_errors=True)
    tmp.rename(final)
    return final / "report.md"
