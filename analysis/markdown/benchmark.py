"""The report's section "Benchmark over instances" from analysis.benchmark's results."""

from __future__ import annotations

from analysis import paper
from analysis.benchmark import OVERALL, BenchmarkResults, CriterionTests, Verdict, magnitude
from analysis.benchmark_power import PAPER_BLOCKS, min_p
from analysis.formatting import fmt, names, p_fmt
from analysis.markdown.cells import md_table

TITLE = "Benchmark over instances"
SECTION = 9  # after the method: the paper's sections keep their numbers


def pointer(b: BenchmarkResults, number: int) -> str:
    """One line for the top of the report: where the benchmark section is."""
    return (f"This study is a benchmark over {b.instances} instances"
            f"{f' of the suite `{b.suite}`' if b.suite else ''}: section {number}.")


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %" if x == x else "–"


def success_table(b: BenchmarkResults) -> str:
    """Success rate per algorithm (rows) and tier (columns), the overall rate last."""
    s = b.summary
    cols = [*b.tiers, OVERALL]
    rows = []
    for a in b.algorithms:
        row = [paper.label(a)]
        for t in cols:
            r = s[(s["tier"] == t) & (s["algorithm"] == a)]
            row.append(f"{_pct(r['success_rate'].iloc[0])} ({r['successes'].iloc[0]}/"
                       f"{r['missions'].iloc[0]})" if len(r) else "–")
        rows.append(row)
    return md_table(["algorithm", *cols], rows)


def outcome_table(b: BenchmarkResults) -> str:
    header = ["tier", "algorithm", "instances", "missions", "success", "flown collisions",
              "goal not reached", "path / line, mean (median), successful missions",
              "flown clearance km, mean / min", "planning s, mean"]
    rows = [[r.tier, paper.label(r.algorithm), r.instances, r.missions, _pct(r.success_rate),
             r.collisions, r.not_reached,
             f"{fmt(r.path_ratio_mean)} ({fmt(r.path_ratio_median)}), n = {r.successes}",
             f"{r.clearance_mean_km:.3f} / {r.clearance_min_km:.3f}", f"{r.planning_mean_s:.2f}"]
            for r in b.summary.itertuples()]
    return md_table(header, rows)


def friedman_lines(t: CriterionTests) -> list[str]:
    if t.friedman is None:
        return [f"- No test: {t.reason}."]
    r = t.friedman
    df1, df2 = r.df
    ranks = ", ".join(f"{paper.label(a)} {v:.2f}"
                      for a, v in sorted(t.mean_ranks.items(), key=lambda kv: (kv[1], kv[0])))
    lines = [f"- Friedman over N = {r.n_blocks} instances, k = {r.n_treatments} algorithms: "
             f"chi2 = {r.chi2:.2f} ({p_fmt(r.p_value)}); Iman-Davenport F_F = "
             f"{r.iman_davenport:.2f} on ({df1}, {df2}) df ({p_fmt(r.iman_davenport_p)}); "
             f"Kendall W = {r.kendall_w:.3f}.",
             f"- Mean ranks (1 = best): {ranks}; Nemenyi CD = {t.cd:.3f}."]
    return lines + [f"- {line}" for line in block_notes(t.ranked_last, t.dropped, "instance")]


def block_notes(ranked_last: int, dropped: tuple[str, ...], block: str) -> list[str]:
    """What the tests did with cells lacking a success and with blocks left out."""
    notes = []
    if ranked_last:
        notes.append(f"{ranked_last} {block} x algorithm cell(s) had no successful run and "
                     f"are ranked last on their {block}.")
    if dropped:
        notes.append(f"Left out (some algorithm has no value there): {', '.join(dropped)}.")
    return notes


def pairs_table(t: CriterionTests) -> str:
    header = ["pair (A vs B)", "Wilcoxon p", "p_Holm", "A12 = P(A better)", "effect",
              "r_rb (paired)", "instances A better / worse / tied"]
    n = len(t.instances)
    rows = [[f"{paper.label(p.a)} vs {paper.label(p.b)}", f"{p.p:.3g}",
             f"{p.p_holm:.3g}{' *' if p.p_holm < paper.ALPHA else ''}", f"{p.a12:.2f}",
             magnitude(p.a12), f"{p.r_rb:+.2f}",
             f"{p.better} / {p.worse} / {n - p.better - p.worse}"]
            for p in t.pairs]
    return md_table(header, rows)


def _cell(v: Verdict) -> str:
    why = f"; {v.note}" if v.note else ""
    return f"{v.outcome} (p_Holm {v.p_holm:.3g}, A12 {v.a12:.2f}, {v.effect}{why})"


def verdict_lines(b: BenchmarkResults) -> list[str]:
    if b.proposed is None or not b.verdicts:
        return [f"No verdict: {paper.label(paper.PROPOSED)} is not in the study, or no "
                "criterion could be tested."]
    me = paper.label(b.proposed)
    keys = [c for c in b.tests if any(v.criterion == c for v in b.verdicts)]
    peers = [a for a in b.algorithms if a != b.proposed]
    by = {(v.peer, v.criterion): v for v in b.verdicts}
    rows = [[paper.label(p), *[_cell(by[(p, k)]) for k in keys]] for p in peers]
    header = ["peer", *[b.tests[k].criterion.label for k in keys]]
    where = f"the suite `{b.suite}`" if b.suite else "these instances"
    out = [f"{me} against each peer on {where} ({len(b.tests[keys[0]].instances)} instances as "
           f"blocks): **better** or **worse** when the Holm-adjusted Wilcoxon signed-rank test "
           f"rejects at alpha = {b.alpha} and A12 shows at least a small effect (|A12 - 0.5| "
           ">= 0.06) in the same direction; otherwise **no difference shown**, which is not "
           "evidence that the two are equal.", "", md_table(header, rows), ""]
    for k in keys:
        groups = {o: [v.peer for v in b.verdicts if v.criterion == k and v.outcome == o]
                  for o in ("better", "worse", "no difference shown")}
        parts = []
        if groups["better"]:
            parts.append(f"better than {names(groups['better'])}")
        if groups["worse"]:
            parts.append(f"worse than {names(groups['worse'])}")
        if groups["no difference shown"]:
            parts.append(f"not distinguishable from {names(groups['no difference shown'])}")
        out.append(f"- {b.tests[k].criterion.label.capitalize()}: on this suite {me} is "
                   + "; ".join(parts) + ".")
    out += ["", "These verdicts hold for this suite under the study's protocol (variant, "
            "budget, TOPSIS normalisation, first heading, fallback: the manifest records "
            "them); another suite or protocol is another experiment."]
    return out


def power_lines(b: BenchmarkResults) -> list[str]:
    """What the pairwise tests could detect over this many instances (analysis.benchmark_power)."""
    w = b.power
    if w is None:
        return ["No power statement: no criterion could be tested."]
    rows = [[name, f"{s:.2f}", f"{strict:.2f}", f"{lenient:.2f}"]
            for name, s, strict, lenient in w.effects]
    paper_floor = min_p(PAPER_BLOCKS)
    return [f"The power of a two-sided Wilcoxon signed-rank test over N = {w.n} instances, "
            f"estimated from {w.replications} seeded samples of normal paired differences that "
            "favour one algorithm on a share s of the instances (s at the lower bound of "
            f"Vargha and Delaney's small, medium and large effect), at alpha / m = {w.alpha} / "
            f"{w.pairs} (Holm's first step over the m = {w.pairs} pairs: the worst case) and at "
            f"alpha = {w.alpha} (its last step). `analysis/benchmark_power.py`.", "",
            md_table(["effect", "s = P(A better on an instance)",
                      f"power at alpha / {w.pairs}", "power at alpha"], rows), "",
            f"- With N = {w.n} non-zero differences the exact test's smallest two-sided p is "
            f"{w.floor:.3g}"
            + (f", above alpha / {w.pairs} = {w.alpha / w.pairs:.3g}: Holm's first step cannot "
               "reject here, so no pair can be significant" if w.floor >= w.alpha / w.pairs
               else "")
            + f"; at the paper's N = {PAPER_BLOCKS} scenarios it is {paper_floor:.4g}"
            f", above alpha = {w.alpha}, so there no pair could be significant whatever the "
            "data.",
            "- A criterion with many tied instances (success, where most instances are solved "
            "by every algorithm) has fewer non-zero differences than instances, and less power "
            "than this table says.",
            "- A \"no difference shown\" verdict on a pair is informative only as far as this "
            "table reaches: a small effect is missed more often than not when its power is "
            "below 0.5."]


def benchmark_body(b: BenchmarkResults, number: int) -> list[str]:
    """The section's text without its heading and figures (report.html draws the CD diagrams
    itself), its subsections numbered ``number.1`` ...."""
    suite = f" of the suite `{b.suite}`" if b.suite else ""
    missions = int(b.summary.loc[b.summary["tier"] == OVERALL, "missions"].sum())
    out = [f"{b.instances} instances{suite} (tiers: {', '.join(b.tiers)}), "
           f"{len(b.algorithms)} algorithms ({names(b.algorithms)}), up to {b.runs} runs each: "
           f"{missions} missions in the store. `analysis/benchmark.py`; docs/suite.md "
           "section 9.", "",
           "- **Success**: the mission reached the goal and the flown trajectory entered no "
           "sphere (`missions.success`).",
           "- **Path / line**: planned path length over the straight start-goal line, over the "
           "successful missions only (their count is given); a collision or a mission that "
           "stops short has no path to compare. In the tests an instance's value is the mean "
           "over its successful runs, and an algorithm without any success on an instance is "
           "ranked last there.",
           "- **Flown clearance**: the smallest distance of the flown trajectory to a sphere's "
           "surface (negative inside), every mission counted; higher is better.",
           "- **Planning**: wall time of the waypoint solves; it depends on the machine and its "
           "load, so it is described, not tested.", "",
           f"### {number}.1 Success rate per tier", "", success_table(b), "",
           f"### {number}.2 Outcomes per tier", "", outcome_table(b), "",
           f"### {number}.3 Tests over the instances as blocks", "",
           "Per instance and algorithm the value is the mean over the runs; the tests below "
           "treat the instances as blocks. Wilcoxon signed-rank tests are two-sided (zero "
           "differences dropped), Holm-adjusted over the pairs of the criterion (* p_Holm < "
           f"{b.alpha}); A12 is Vargha-Delaney's over the instance values, P(A better than B) "
           "with ties counted half (negligible below 0.06 from 0.5, small below 0.14, medium "
           "below 0.21, else large); r_rb is the matched-pairs rank-biserial correlation of the "
           "signed-rank test itself (+1: A better on every instance, 0: no difference), the "
           "paired effect the unpaired A12 dilutes with the spread between instances.", ""]
    for t in b.tests.values():
        out += [f"#### {t.criterion.label.capitalize()}", "", *friedman_lines(t), ""]
        if t.pairs:
            out += [pairs_table(t), ""]
    return out + [f"### {number}.4 Verdict", "", *verdict_lines(b), "",
                  f"### {number}.5 Power of the pairwise tests", "", *power_lines(b), ""]


def benchmark_section(b: BenchmarkResults, number: int = SECTION) -> list[str]:
    """The whole section of report.md, numbered ``number``."""
    out = [f"## {number}. {TITLE}", "", *benchmark_body(b, number)]
    for f in b.figures:
        out += [f"**{f.caption}**", "", f"![{f.caption}](figures/{f.path.name})", ""]
    return out
