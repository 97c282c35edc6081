"""results/index.html: the reading family's claims matrix, each verdict linked to the claim's
row in that study's report.html (analysis.family computes; analysis.markdown.family writes the
full index, README.md, beside it)."""

from __future__ import annotations

import math

from analysis.family import FamilyIndex
from analysis.html.markup import blocks, esc, row, table, tag
from analysis.html.page import VERDICT_CLASS, claim_id, fill

REPORT = "{study}/report/report.html"


def _studies(ix: FamilyIndex) -> str:
    dist = {name: (d, n) for name, d, n in ix.distances}
    rows = []
    for s in ix.studies:
        d, n = dist[s.name]
        what = "; ".join(ix.changes[s.name]) or (
            "the paper as written" if s.name == "paper" else "–")
        rows.append(row([tag("td", tag("a", esc(s.name), href=REPORT.format(study=s.name))),
                         tag("td", esc(what)), tag("td", str(s.missions), data_v=s.missions),
                         tag("td", "yes" if s.complete else "partial"),
                         tag("td", "–" if math.isnan(d) else f"{d:.3f} ({n} cells)",
                             data_v=None if math.isnan(d) else repr(d))]))
    return table(["study", "changes against paper", "missions", "complete",
                  "distance to Table 6"], rows, name="studies")


def _claims(ix: FamilyIndex) -> str:
    names = [s.name for s in ix.studies]
    rows = []
    for r in ix.claims:
        cells = [tag("td", esc(r.claim))]
        for name, verdict in zip(names, r.verdicts, strict=True):
            href = REPORT.format(study=name) + "#" + claim_id(r.claim)
            cells.append(tag("td", tag("a", esc(verdict), href=href),
                             class_=VERDICT_CLASS.get(verdict, "na")))
        rows.append(row(cells))
    return table(["claim", *names], rows, name="claims")


def family_html(ix: FamilyIndex) -> str:
    """The index page: the studies and the claims matrix, sortable, offline, no charts."""
    body = (tag("header", tag("h1", "The reading family: which reading of the paper reproduces "
                                    "which claim"))
            + blocks(["Built by `python -m pipeline index results` from the study stores "
                      "alone. Each verdict links to the claim in that study's report, whose "
                      "section 1 gives the evidence; `README.md` beside this page has the "
                      "path lengths, the distances to Table 6 and the rank agreement."])
            + tag("h2", "The studies") + _studies(ix)
            + tag("h2", "The paper's claims under each reading") + _claims(ix))
    return fill("The reading family", body, {}, charts=False)
