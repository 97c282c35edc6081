"""results/README.md: the reading family's index, rendered from analysis.family's data."""

from __future__ import annotations

import math

from analysis import paper
from analysis.family import FamilyIndex
from analysis.markdown.cells import md_table

REPORT = "{study}/report/report.md"


def _pct(v: float | None) -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{100 * v:.1f} %"


def _link(study: str, text: str) -> str:
    return f"[{text}]({REPORT.format(study=study)})"


def _survival(ix: FamilyIndex) -> list[str]:
    """The generated paragraph: which conclusions hold under every reading, which hang on one."""
    names = [s.name for s in ix.studies]
    robust = [r for r in ix.claims if r.robust]
    fragile = [r for r in ix.claims if not r.robust and any(
        v != "cannot be checked" for v in r.verdicts)]
    out = []
    if robust:
        out.append(f"{len(robust)} of {len(ix.claims)} claims get the same verdict under every "
                   f"reading ({len(names)} studies): " + "; ".join(
                       f"*{r.claim}* ({next(v for v in r.verdicts if v != 'cannot be checked')})"
                       for r in robust) + ".")
    for r in fragile:
        groups: dict[str, list[str]] = {}
        for name, v in zip(names, r.verdicts, strict=True):
            groups.setdefault(v, []).append(name)
        out.append(f"*{r.claim}* hangs on the reading: " + "; ".join(
            f"{v} in {', '.join(who)}" for v, who in sorted(groups.items())) + ".")
    if ix.distances and not math.isnan(ix.distances[0][1]):
        best, d, _ = ix.distances[0]
        out.append(f"The paths of `{best}` come closest to the paper's Table 6 (mean absolute "
                   f"log ratio {d:.3f}, that is a typical factor of {math.exp(d):.3f}).")
    return out


def family_md(ix: FamilyIndex) -> str:
    names = [s.name for s in ix.studies]
    out = ["# The reading family: which reading of the paper reproduces which claim", "",
           "Built by `python -m pipeline index results` from the study stores alone; every "
           "study below is an ordinary store (`sql`, `verify`, `report` work on each) and "
           "links to its own report. Each study but `clean` changes one reading against "
           "`paper`, the text as written.", ""]
    out += ["## 1. The studies", ""]
    dist = {name: (d, n) for name, d, n in ix.distances}
    rows = []
    for s in ix.studies:
        what = "; ".join(f"`{c}`" for c in ix.changes[s.name]) or (
            "the paper as written" if s.name == "paper" else "–")
        d, n = dist[s.name]
        rows.append([_link(s.name, s.name), what, str(s.missions),
                     "yes" if s.complete else "**partial**",
                     "–" if math.isnan(d) else f"{d:.3f} ({n} cells)"])
    out += [md_table(["study", "changes against `paper`", "missions", "complete",
                      "distance to Table 6"], rows), ""]
    out += ["## 2. The paper's claims under each reading", "",
            "Each cell links to the study's report, whose section 1 gives the evidence.", ""]
    out += [md_table(["claim", *names],
                     [[r.claim, *[_link(n, v) for n, v in zip(names, r.verdicts, strict=True)]]
                      for r in ix.claims]), ""]
    out += ["## 3. What survives every reading", "", *[f"- {line}" for line in _survival(ix)],
            ""]
    out += ["## 4. Path length over the straight line", "",
            "Mean of (planned path length / straight start-goal line - 1) over the runs, per "
            "scenario and algorithm, beside the paper's Table 6 mean over the same straight "
            "line.", ""]
    header = ["scenario", "algorithm", "paper's Table 6", *names]
    cells = {s.name: {(r.scenario, r.algorithm): float(r.pl_over_line)
                      for r in s.cells.itertuples()} for s in ix.studies}
    keys = sorted({k for c in cells.values() for k in c},
                  key=lambda k: (k[0], paper.ALGORITHMS.index(k[1])
                                 if k[1] in paper.ALGORITHMS else 99, k[1]))
    out += [md_table(header, [[s, paper.label(a), _pct(ix.paper_cells.get((s, a))),
                               *[_pct(cells[n].get((s, a))) for n in names]]
                              for s, a in keys]), ""]
    out += ["## 5. Distance to the paper's Table 6", "",
            "Mean over the scenario x algorithm cells of |log(our mean path length / the "
            "paper's mean path length)|: 0 reproduces the paper's path lengths exactly, 0.1 is "
            "a typical 10 % difference. Closest first.", ""]
    out += [md_table(["rank", "study", "distance", "cells"],
                     [[str(i), _link(name, name), "–" if math.isnan(d) else f"{d:.3f}", str(n)]
                      for i, (name, d, n) in enumerate(ix.distances, start=1)]), ""]
    out += ["## 6. Rank agreement between the studies", "",
            "Kendall's tau between the path-length rankings of the algorithms (Friedman mean "
            "ranks over the scenarios): 1 is the same order, -1 the reverse.", ""]
    def tau(a: str, b: str) -> str:
        if a == b:
            return "1"
        t = ix.kendall.get((a, b), ix.kendall.get((b, a)))
        return "–" if t is None or math.isnan(t) else f"{t:.2f}"

    out += [md_table(["", *names], [[a, *[tau(a, b) for b in names]] for a in names]), ""]
    return "\n".join(out) + "\n"
