"""report.md from the computed results: the sections in order, each from its data."""

from __future__ import annotations

from analysis import paper
from analysis.clean_study import CleanComparison
from analysis.errata import ERRATA, paper_checks
from analysis.formatting import names, p_fmt
from analysis.inventory import Inventory
from analysis.markdown.benchmark import SECTION as BENCHMARK_SECTION
from analysis.markdown.benchmark import benchmark_section, pointer
from analysis.markdown.cells import md_table, quote
from analysis.markdown.findings import findings_section
from analysis.markdown.provenance import provenance_lines, status_lines
from analysis.markdown.statistics import statistics_section
from analysis.markdown.tables import section
from analysis.results import Results

CLEAN = "../clean"


def notes(res: Results) -> list[str]:
    """What the store could not give: queries that failed, tables and figures left out."""
    out = [f"`{f.name}.sql` could not run: {f.error}" for f in res.failures]
    out += [f"{s.name} not built: {s.reason}." for s in res.skipped]
    if res.no_scenarios:
        out.append("No manifest: Figs. 4-9 and the animation need the resolved scenarios "
                   "(start, goal, obstacles), so they are left out.")
    return out


def clean_lines(c: CleanComparison | str) -> list[str]:
    """This study's ranking beside the clean study's; a string says why there is none."""
    if isinstance(c, str):
        return [f"A clean study exists beside this one (`{CLEAN}`) but {c}."]
    lines = [f"Clean study: `{CLEAN}`, beside this one (variant {c.variant}, "
             f"{'complete' if c.complete else 'PARTIAL'}, content_sha256 "
             f"`{c.content_sha256[:16]}…`). Mean ranks (lower is better):", ""]
    header = ["algorithm"]
    for key in c.mean_ranks:
        header += [f"{key.replace('_', ' ')}: this study", "clean"]
    rows = []
    for a in c.algorithms:
        row = [paper.label(a)]
        for ranks in c.mean_ranks.values():
            row += [f"{v:.2f}" if v is not None else "–" for v in ranks[a]]
        rows.append(row)
    lines += [md_table(header, rows), ""]
    for k in c.criteria:
        what = k.key.replace("_", " ")
        if k.reason:
            lines.append(f"- {what}: cannot compare ({k.reason}).")
            continue
        same = k.best_here == k.best_clean
        differ = "differences significant" if k.clean_rejects else "no significant difference"
        lines.append(f"- {what}: best {names(k.best_here)} here, {names(k.best_clean)} in the "
                     f"clean study ({'unchanged' if same else 'changed'}); Kendall tau between "
                     f"the two rankings {k.kendall_tau:.2f}; clean Iman-Davenport "
                     f"{p_fmt(k.clean_p)} ({differ}).")
    return lines


def outcome_lines(res: Results) -> list[str]:
    """Successes and collisions per scenario and algorithm (the missions' `status`)."""
    o = res.outcomes
    if o is None or o.empty:
        return []
    header = ["scenario", "algorithm", "missions", "successes", "collisions",
              "planned collisions", "infeasible steps", "steps a fallback made feasible"]
    rows = [[r.scenario, paper.label(r.algorithm), r.missions, r.successes, r.collisions,
             r.planned_collisions, r.infeasible_steps, r.fallback_steps]
            for r in o.itertuples()]
    total = o[["missions", "successes", "collisions"]].sum()
    return ["### Outcomes", "",
            f"{total.successes} of {total.missions} missions succeed (reach the goal with no "
            f"flown collision); {total.collisions} end in a collision (the planned path or the "
            "flight enters a sphere, radius R, no margin). `analysis/sql/outcomes.sql`.", "",
            md_table(header, rows), ""]


def method_lines() -> list[str]:
    """How the numbers are made (section 8): fronts, normalisation, C, statistics, ET."""
    return [
        "- Fronts: the final archive at planning step 1, feasible members only, raw "
        "(f1, f2), exact duplicates dropped, non-dominated only (docs/analysis.md).",
        "- HV and IGD+ are normalised with the ideal and nadir of the scenario's pooled "
        "reference front (every algorithm and run in the store), so they shift when "
        "missions are added; MS (Table 3) is in raw units.",
        "- C(A, B) pairs run i of A with run i of B; undefined (NULL) when B is empty.",
        "- STD is the sample standard deviation. Ranks: 1 = best, ties averaged. The "
        "Friedman blocks are the scenarios; the post hoc tests are Fisher's LSD on rank "
        f"sums (the paper's), Nemenyi and Holm (Derrac z-test), all at alpha = {paper.ALPHA}.",
        "- ET = mission_time_wall_s = simulated flight time + measured planning time; it "
        "depends on the machine, the flight time does not."]


def report_md(inv: Inventory, res: Results | None, clean: CleanComparison | str | None) -> str:
    """report.md; with no results (no complete mission) only the store's status."""
    name = (inv.manifest or {}).get("study", inv.root.name)
    out = [f"# Study report: {name}", "",
           f"Built by `python -m pipeline report {inv.root}` from the store alone.", "",
           *quote(status_lines(inv)), ""]
    if res is None:
        out += ["No complete mission in the store: no table or figure could be built.", "",
                "## Provenance", "", *provenance_lines(inv)]
        return "\n".join(out) + "\n"
    if res.benchmark is not None:  # --- benchmark over instances (analysis/benchmark.py)
        out += quote([pointer(res.benchmark, BENCHMARK_SECTION)]) + [""]
    out += findings_section(res.findings)
    out += ["## 2. The store", "", *[f"- {line}" for line in status_lines(inv)],
            *provenance_lines(inv), ""]
    out += outcome_lines(res)
    out += ["## 3. Tables 3-10 (ours beside the paper's)", "",
            "Each table is also in `tables/<name>.csv` (long form, the paper's value in "
            "`paper_*` columns) and `tables/<name>.md`; the queries are `analysis/sql/"
            "<name>.sql` (Tables 7-10: `scores.sql`, ranked by analysis.stats). Tables 3-5: "
            "the paper names no scenario, so scenario 1 is shown as the paper's table and "
            "every scenario in the long table.", ""]
    out += quote(notes(res))
    for t in res.tables:
        out += section(t, "###")
    out += statistics_section(res.tests)
    out += ["## 5. Figures", ""]
    for f in res.figures:
        out += [f"**{f.caption}**", "", f"![{f.caption}](figures/{f.path.name})", ""]
    if clean is not None:
        out += ["## 6. Paper protocol beside the clean study", "", *clean_lines(clean), ""]
    out += ["## 7. The paper's errata (docs/design.md section 5)", "",
            *[f"{i}. {e}" for i, e in enumerate(ERRATA, start=1)], "",
            "Computed from the paper's own tables (analysis/paper.py):", "",
            *[f"- {line}" for line in paper_checks()], ""]
    out += ["## 8. Method", "", *method_lines(), ""]
    if res.benchmark is not None:
        out += benchmark_section(res.benchmark, BENCHMARK_SECTION)
    return "\n".join(out) + "\n"
