"""report.html: the sections in order, then the template filled with the styles, the data
and the scripts, every byte inside the file (no request leaves the page)."""

from __future__ import annotations

import importlib.util
import re
from functools import cache
from pathlib import Path

from analysis import paper
from analysis.clean_study import CleanComparison
from analysis.errata import ERRATA, paper_checks
from analysis.html import statistics, viewer
from analysis.html.markup import blocks, esc, figure, json_script, row, table, tag
from analysis.html.tables import section as table_section
from analysis.inventory import Inventory
from analysis.markdown import benchmark as md_benchmark
from analysis.markdown.cells import quote
from analysis.markdown.findings import verdict_lines
from analysis.markdown.provenance import provenance_lines, status_lines
from analysis.markdown.report import clean_lines, method_lines, notes, outcome_lines
from analysis.results import Results

ASSETS = Path(__file__).resolve().parent / "assets"
# The page's own scripts, in load order: helpers first, the start-up last.
SCRIPTS = ("base.js", "tables.js", "stats.js", "viewer.js", "main.js")
VERDICT_CLASS = {"holds": "holds", "partly": "partly", "does not hold": "fails"}


@cache
def plotly_bundle() -> str:
    """plotly.js as shipped inside the pinned `plotly` package (nothing fetched at run time)."""
    spec = importlib.util.find_spec("plotly")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("the plotly package is not installed (pyproject.toml lists it)")
    path = Path(next(iter(spec.submodule_search_locations))) / "package_data" / "plotly.min.js"
    return path.read_text(encoding="utf-8")


def claim_id(claim: str) -> str:
    """The claim's row id, from its wording, so the family index links to it in every study."""
    return "claim-" + re.sub(r"[^a-z0-9]+", "-", claim.lower()).strip("-")


def asset(name: str) -> str:
    return (ASSETS / name).read_text(encoding="utf-8")


def _section(ident: str, title: str, body: str) -> str:
    return tag("section", tag("h2", esc(title)) + body, id=ident)


def _verdict(res: Results) -> str:
    f = res.findings
    claims = table(["claim", "verdict", "evidence"],
                   (row([tag("td", esc(c.claim)),
                         tag("td", esc(c.verdict), class_=VERDICT_CLASS.get(c.verdict, "na")),
                         tag("td", esc(c.evidence))], id=claim_id(c.claim))
                    for c in f.claims), name="claims")
    return (blocks(verdict_lines(f)) + tag("h3", "The paper's claims against our numbers")
            + claims)


def _tables(res: Results) -> str:
    intro = ["Every column of `tables/<name>.csv`; the paper's value stands right after ours "
             "(`paper_*`, shaded) and cells where the two disagree are marked. Click a heading "
             "to sort; type in the box to filter the rows. Tables 3-5: the paper names no "
             "scenario, so its values stand beside our scenario 1.", "", *quote(notes(res))]
    return blocks(intro) + "".join(table_section(t, res.agreement[t.name]) for t in res.tables)


def _statistics(res: Results) -> str:
    return (statistics.tests_html(res.tests)
            + tag("h3", "Runs per scenario (box plots)")
            + tag("div", "", id="boxes", class_="plots")
            + tag("h3", "Critical-difference diagrams (Nemenyi)")
            + tag("div", "", id="cd", class_="plots")
            + tag("h3", "Convergence curves")
            + tag("div", blocks([
                "No `convergence` view in this store: the curves (median and quartiles over "
                "the runs, snapshot by snapshot) appear here once a study records them."]),
                id="convergence", class_="plots"))


def _benchmark(res: Results) -> str:
    """The benchmark over instances: report.md's wording and tables, the CD diagrams drawn
    by assets/stats.js from the `benchmarkCd` data."""
    return (blocks(md_benchmark.benchmark_body(res.benchmark, md_benchmark.SECTION))
            + tag("h3", "Critical-difference diagrams over the instances (Nemenyi)")
            + tag("div", "", id="benchmark-cd", class_="plots"))


def _viewer(res: Results) -> str:
    rp = res.replay
    if not rp.scenarios:
        return blocks(["The viewer needs the manifest's scenarios (start, goal, obstacles); "
                       "this store has none."])
    hz = f"{rp.hz:g} Hz"
    log = f"{rp.log_hz:g} Hz" if rp.log_hz else "full-rate"
    return (asset("viewer.html").replace("{{hz}}", esc(hz)).replace("{{log}}", esc(log))
            + tag("h3", "Every mission of the store (click a row to replay it)")
            + viewer.missions_table(rp))


def _execution(ran: tuple[list[str], Path]) -> str:
    """How the store was run (analysis.execution's lines, the timeline inside the page)."""
    lines, timeline = ran
    return _section("execution", "Execution", blocks(lines) + figure(
        timeline, "Execution timeline: each bar one mission on the worker that ran it "
        "(wall clock, never hashed)"))


def _body(inv: Inventory, res: Results | None, clean: CleanComparison | str | None,
          ran: tuple[list[str], Path] | None = None) -> str:
    name = (inv.manifest or {}).get("study", inv.root.name)
    head = tag("header", tag("h1", f"Study report: {esc(name)}")
               + blocks(quote(status_lines(inv))))
    store = blocks([f"- {x}" for x in status_lines(inv)] + provenance_lines(inv))
    if res is None:
        return head + _section("store", "The store", blocks(
            ["No complete mission in the store: no table or figure could be built."]) + store)
    nav = ("verdict:What the study finds", "store:The store", "tables:Tables 3-10",
           "statistics:Statistics", "missions:Mission viewer", "errata:Errata",
           "method:Method") + (("benchmark:Benchmark",) if res.benchmark is not None else ()) \
        + (("execution:Execution",) if ran else ())
    links = "".join(tag("a", esc(t), href=f"#{i}") for i, t in (x.split(":") for x in nav))
    if res.benchmark is not None:  # the pointer report.md puts above its findings
        head += blocks(quote([md_benchmark.pointer(res.benchmark, md_benchmark.SECTION)]))
    parts = [head, tag("nav", links),
             _section("verdict", "1. What the study finds", _verdict(res)),
             _section("store", "2. The store", store + blocks(outcome_lines(res))),
             _section("tables", "3. Tables 3-10 (ours beside the paper's)", _tables(res)),
             _section("statistics", "4. Statistics", _statistics(res)),
             _section("missions", "5. Mission viewer", _viewer(res))]
    if clean is not None:
        parts.append(_section("clean", "6. Paper protocol beside the clean study",
                              blocks(clean_lines(clean))))
    errata = tag("ol", "".join(tag("li", blocks([e])) for e in ERRATA))
    parts.append(_section("errata", "7. The paper's errata (docs/design.md section 5)",
                          errata + blocks(["Computed from the paper's own tables "
                                           "(analysis/paper.py):", "",
                                           *[f"- {x}" for x in paper_checks()]])))
    parts.append(_section("method", "8. Method", blocks(method_lines())))
    if res.benchmark is not None:
        parts.append(_section("benchmark", f"{md_benchmark.SECTION}. {md_benchmark.TITLE}",
                              _benchmark(res)))
    if ran:
        parts.append(_execution(ran))
    return "\n".join(parts)


def _data(res: Results | None) -> dict:
    if res is None:
        return {}
    out = {"stats": statistics.payload(res), "labels": paper.LABELS}
    if res.replay.scenarios:
        out["viewer"] = viewer.payload(res.replay)
    return out


def report_html(inv: Inventory, res: Results | None, clean: CleanComparison | str | None,
                ran: tuple[list[str], Path] | None = None) -> str:
    """The whole page; the same store gives the same bytes (no clock, no random ids: the
    execution section, ``ran``, shows the store's own provenance)."""
    name = (inv.manifest or {}).get("study", inv.root.name)
    return fill(f"Study report: {name}", _body(inv, res, clean, ran), _data(res))


def fill(title: str, body: str, data: dict, charts: bool = True) -> str:
    """The template with the page's styles, data and scripts; plotly.js only for charts."""
    parts = {"title": esc(title), "css": asset("report.css"), "body": body,
             "data": json_script(data, "report-data"),
             "plotly": plotly_bundle() if charts else "",
             "js": "\n".join(asset(s) for s in SCRIPTS)}
    return re.sub(r"\{\{(\w+)\}\}", lambda m: parts[m.group(1)], asset("page.html"))
