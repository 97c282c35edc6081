"""Section 4 of report.md, the statistics, and the Friedman lines under Tables 7 and 8."""

from __future__ import annotations

from collections.abc import Sequence

from analysis import paper
from analysis.criteria import by_key
from analysis.formatting import fmt, p_fmt
from analysis.markdown.cells import md_table
from analysis.significance import CriterionTests, RankAnalysis, paper_ff_lsd


def friedman_lines(ra: RankAnalysis, paper_ff: float | None = None,
                   paper_lsd: float | None = None) -> list[str]:
    """The omnibus test and the post hoc thresholds, the paper's beside ours."""
    r = ra.result
    if r is None:
        return [f"No Friedman test: {ra.reason}."]
    df1, df2 = r.df
    lines = [
        f"Friedman over N = {r.n_blocks} scenarios ({', '.join(ra.blocks)}) and k = "
        f"{r.n_treatments} algorithms: chi2 = {r.chi2:.3f} ({p_fmt(r.p_value)}); "
        f"Iman-Davenport F_F = {r.iman_davenport:.3f} on ({df1}, {df2}) df "
        f"({p_fmt(r.iman_davenport_p)}), critical F = {r.critical_f:.3f}"
        + (f" (paper: F_F = {paper_ff}, critical {paper.CRITICAL_VALUES['f_crit']})"
           if paper_ff is not None else "") + ".",
        f"Fisher LSD on rank sums = {r.lsd:.4f}"
        + (f" (paper: {paper_lsd})" if paper_lsd is not None else "")
        + f"; Nemenyi CD = {ra.cd:.4f} in average ranks ({ra.cd * r.n_blocks:.3f} in rank "
        f"sums); Kendall W = {r.kendall_w:.3f}.",
    ]
    if ra.dropped:
        lines.append(f"Left out of the test: {', '.join(ra.dropped)}.")
    return lines


def run_level_rows(ct: CriterionTests) -> tuple[list[str], list[list[str]]]:
    """Per scenario H, p and the best algorithm's A12 against each other one: header, rows."""
    header = ["scenario", "runs per algorithm", "Kruskal-Wallis H", "p",
              *[f"{paper.label(ct.best)} vs {paper.label(o)}: A12" for o in ct.others]]
    rows = []
    for sr in ct.scenarios:
        row = [sr.scenario, "/".join(str(n) for n in sr.n), fmt(sr.h), fmt(sr.p_value)]
        row += ["–" if v is None else
                f"{v.a12:.2f}{'*' if v.significant else ''} (p_Holm {v.p_holm:.3g})"
                for v in sr.versus]
        rows.append(row)
    return header, rows


def run_level_table(ct: CriterionTests) -> str:
    if not ct.scenarios:
        return "No run-level test could be run."
    return md_table(*run_level_rows(ct))


def holm_line(ct: CriterionTests) -> str | None:
    """Holm against the control (Derrac z-test), or None without a Friedman result."""
    if ct.holm is None:
        return None
    h, ra = ct.holm, ct.analysis
    return (f"Holm against {paper.label(ct.control)} (Derrac z-test): "
            + ", ".join(f"{paper.label(a)} p_Holm {h.p_holm[i]:.3g}"
                        f"{' (significant)' if h.significant[i] else ''}"
                        for i, a in enumerate(ra.algorithms) if a != ct.control) + ".")


def run_level_caption(ct: CriterionTests) -> str:
    best = paper.label(ct.best)
    return (f"Run level, per scenario: Kruskal-Wallis, then Mann-Whitney of {best} against "
            f"each other algorithm (Holm over all pairs of the scenario); A12 = P({best} > "
            f"other), {'above' if ct.run_level.criterion.higher_better else 'below'} 0.5 "
            "favours it; * significant.")


def statistics_section(tests: Sequence[CriterionTests]) -> list[str]:
    """Per criterion the tests across scenarios, then per scenario."""
    out = ["## 4. Statistics", ""]
    for ct in tests:
        ra, rl = ct.analysis, ct.run_level
        out += [f"### {by_key(ct.key).section}", "",
                *[f"- {line}" for line in friedman_lines(ra, *paper_ff_lsd(ct.key))]]
        holm = holm_line(ct)
        if holm is not None:
            out.append(f"- {holm}")
        out += ["", run_level_caption(ct), "", run_level_table(ct), ""]
        for s, why in rl.skipped.items():
            out.append(f"- {s}: no run-level test ({why}).")
    return out
