"""compare.md: new algorithms beside the reference stores (analysis.compare), as Markdown
sections that the HTML page renders too (analysis.html.compare)."""

from __future__ import annotations

from dataclasses import dataclass

from analysis import paper
from analysis.compare import Comparison, CriterionComparison
from analysis.formatting import fmt, p_fmt
from analysis.markdown.benchmark import block_notes
from analysis.markdown.cells import md_table, quote


@dataclass(frozen=True)
class Source:
    """One store of the comparison, as the report names it."""

    label: str  # the path as given on the command line
    study: str
    role: str  # "new" | "reference"
    algorithms: tuple[str, ...]  # the algorithms taken from it
    content_sha256: str
    git_commit: str | None
    archive_sha256: str | None  # when read from an archive
    versions: str  # "numpy 2.4.6, ..." (the packages that matter for the numbers)
    plugins: tuple[str, ...]  # "id = spec (source sha256 ...)" for each plugin it ran
    notes: tuple[str, ...] = ()  # e.g. an algorithm it shares with another store


def name(a: str) -> str:
    return paper.label(a)


def protocol_lines(protocol: dict, blocks: tuple[str, ...]) -> list[str]:
    shown = ", ".join(f"{k} = {protocol[k]}" for k in ("pop_size", "iterations", "runs", "seed",
                                                       "variant"))
    return [f"Every store ran the same protocol: {shown}; the same {len(blocks)} scenarios "
            f"with identical resolved definitions (world, obstacles, start, goal) and the same "
            f"flight settings: {', '.join(f'`{b}`' for b in blocks)}."]


def source_lines(sources: list[Source]) -> list[str]:
    rows = [[s.role, f"`{s.label}`", s.study, ", ".join(name(a) for a in s.algorithms),
             f"`{s.content_sha256[:16]}`", f"`{(s.git_commit or '?')[:10]}`"]
            for s in sources]
    lines = [md_table(["role", "store", "study", "algorithms", "content_sha256", "commit"],
                      rows), ""]
    for s in sources:
        if s.archive_sha256:
            lines.append(f"- `{s.label}`: archive sha256 `{s.archive_sha256}`")
        lines.append(f"- `{s.label}`: {s.versions}")
        lines += [f"- `{s.label}`: plugin {p}" for p in s.plugins]
        lines += [f"- `{s.label}`: {n}" for n in s.notes]
    return lines


def summary_lines(cmp: Comparison) -> list[str]:
    rows = [[name(r.algorithm), "new" if r.algorithm in cmp.new else "reference", r.missions,
             fmt(r.success_rate), r.collisions, r.not_reached, fmt(r.path_ratio_mean),
             fmt(r.clearance_mean_km), fmt(r.clearance_min_km), fmt(r.planning_mean_s)]
            for r in cmp.summary.itertuples(index=False)]
    return [md_table(["algorithm", "", "missions", "success rate", "collisions",
                      "goal not reached", "path / straight line (successful)",
                      "clearance mean [km]", "clearance min [km]", "planning mean [s]"], rows)]


def per_block_lines(cmp: Comparison) -> list[str]:
    df = cmp.per_block
    rows = [[f"`{r.scenario}`", name(r.algorithm), fmt(r.success_rate),
             fmt(r.path_ratio_mean), fmt(r.clearance_min_km), fmt(r.planning_mean_s)]
            for r in df.itertuples(index=False)]
    return [md_table(["scenario", "algorithm", "success rate", "path / straight line",
                      "clearance min [km]", "planning mean [s]"], rows)]


def criterion_lines(t: CriterionComparison, alpha: float) -> list[str]:
    c = t.criterion
    better = "higher" if c.higher_better else "lower"
    lines = [f"### {c.label[0].upper()}{c.label[1:]} ({c.unit}, {better} is better)", ""]
    if t.friedman is None:
        return lines + [f"No test: {t.reason}."]
    fr = t.friedman
    lines.append(f"Friedman over {len(t.blocks)} blocks: chi2 = {fmt(fr.chi2)}, "
                 f"{p_fmt(fr.p_value)}; Iman-Davenport F = {fmt(fr.iman_davenport)}, "
                 f"{p_fmt(fr.iman_davenport_p)}; "
                 f"Nemenyi CD = {fmt(t.cd)} (alpha = {alpha:g}).")
    lines += block_notes(t.ranked_last, t.dropped, "block")
    lines += ["", md_table(["algorithm", "mean rank"],
                           [[name(a), fmt(r)] for a, r in sorted(t.mean_ranks.items(),
                                                                  key=lambda x: x[1])]), ""]
    rows = [[name(v.new), name(v.reference), v.better, v.worse, fmt(v.p), fmt(v.p_holm),
             fmt(v.a12), v.effect, f"**{v.outcome}**" if v.outcome != "no difference shown"
             else v.outcome + (f" ({v.note})" if v.note else "")]
            for v in t.versus]
    lines.append(md_table(["new", "reference", "blocks better", "blocks worse", "Wilcoxon p",
                           "Holm p", "A12 (new better)", "effect", "outcome"], rows))
    return lines


def verdict_lines(cmp: Comparison) -> list[str]:
    lines = []
    for new in cmp.new:
        for t in cmp.criteria.values():
            vs = [v for v in t.versus if v.new == new]
            if not vs:
                continue
            won = [name(v.reference) for v in vs if v.outcome == "better"]
            lost = [name(v.reference) for v in vs if v.outcome == "worse"]
            parts = [f"better than {', '.join(won)}" if won else "",
                     f"worse than {', '.join(lost)}" if lost else ""]
            text = "; ".join(p for p in parts if p) or "no difference shown against any reference"
            lines.append(f"- **{name(new)}**, {t.criterion.label}: {text}")
    if not lines:
        return ["- No test could be run (see section 4)."]
    return lines + ["", f"Better or worse: the Holm-adjusted Wilcoxon test over the "
                        f"{len(cmp.blocks)} blocks rejects at alpha = {cmp.alpha:g} and A12 "
                        "shows at least a small effect the same way (section 4)."]


def compare_sections(cmp: Comparison, sources: list[Source], protocol: dict,
                     ) -> list[tuple[str, str, list[str]]]:
    """(id, title, lines) of every section, in order; the figures are added by the renderer."""
    few = len(cmp.blocks) < 10
    caveats = ["Planning time is wall clock on each store's own machine; it compares fairly "
               "only between stores run on the same hardware and load."]
    if few:
        caveats.append(f"{len(cmp.blocks)} blocks give the tests little power: 'no difference "
                       "shown' is not a proof of equality. The benchmark suite "
                       "(`configs/benchmark.toml`) has 60 instances.")
    return [
        ("verdict", "1. What the comparison finds", verdict_lines(cmp) + [""] + quote(caveats)),
        ("stores", "2. The stores", protocol_lines(protocol, cmp.blocks) + [""]
         + source_lines(sources)),
        ("outcomes", "3. Outcomes", ["Over every block:", "", *summary_lines(cmp), "",
                                     "Per scenario:", "", *per_block_lines(cmp)]),
        ("tests", "4. Tests over the blocks", [
            f"Blocks are the {len(cmp.blocks)} scenarios; a block value is the mean over its "
            f"{cmp.runs} runs (path length over the successful runs only). Each new algorithm "
            "is tested against each reference algorithm by a two-sided Wilcoxon signed-rank "
            "test over the blocks, Holm-adjusted over the new x reference pairs of the "
            "criterion; A12 is P(new better than reference) over the block values. 'better' / "
            "'worse' need the adjusted test to reject and A12 to show at least a small effect "
            "in the same direction.", "",
            *[x for t in cmp.criteria.values() for x in [*criterion_lines(t, cmp.alpha), ""]]]),
    ]


def compare_md(cmp: Comparison, sources: list[Source], protocol: dict) -> str:
    title = ", ".join(name(a) for a in cmp.new) or "no new algorithm"
    out = [f"# Comparison: {title} beside the reference stores", ""]
    for _, heading, lines in compare_sections(cmp, sources, protocol):
        out += [f"## {heading}", "", *lines, ""]
    if cmp.figures:
        out += ["## 5. Critical-difference diagrams", ""]
        for f in cmp.figures:
            out += [f"![{f.caption}](figures/{f.path.name})", "", f"*{f.caption}*", ""]
    return "\n".join(out).rstrip() + "\n"
