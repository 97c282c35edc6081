"""Tables 3-10 as sortable, filterable HTML tables: every column of the long frame (what
tables/<name>.csv holds), each paper column beside ours, the disagreeing cells marked."""

from __future__ import annotations

from analysis import paper
from analysis.agreement import REL_TOL, Agreement
from analysis.formatting import fmt
from analysis.html.markup import blocks, cell, esc, row, table, tag
from analysis.markdown.cells import quote
from analysis.markdown.statistics import friedman_lines
from analysis.markdown.tables import TITLES, notes
from analysis.significance import paper_ff_lsd
from analysis.tables import Table

ALGORITHM_COLUMNS = ("algorithm", "a", "b", "algorithm_i", "algorithm_j")


def columns(t: Table, ag: Agreement) -> list[str]:
    """The frame's columns with each paper column moved right after the one it is compared to."""
    paired = dict(ag.pairs)
    theirs = set(paired.values())
    out = []
    for c in t.data.columns:
        if c in theirs:
            continue
        out.append(c)
        if c in paired:
            out.append(paired[c])
    return out + [c for c in t.data.columns if c in theirs and c not in out]


def _cells(t: Table, ag: Agreement, cols: list[str]) -> list[str]:
    paired = dict(ag.pairs)
    rows = []
    for i, rec in zip(t.data.index, t.data.to_dict("records"), strict=True):
        cells = []
        for c in cols:
            v = rec[c]
            if c in ALGORITHM_COLUMNS and isinstance(v, str):
                cells.append(tag("td", esc(paper.label(v)), data_v=v))
            elif c in paired and bool(ag.disagree.at[i, c]):
                cells.append(cell(v, "disagree",
                                  f"paper: {fmt(rec[paired[c]])}; differs from ours"))
            elif c in paired.values():
                cells.append(cell(v, "paper"))
            else:
                cells.append(cell(v))
        rows.append(row(cells))
    return rows


def section(t: Table, ag: Agreement) -> str:
    """One table with its caveats, the agreement count and, for Tables 7 and 8, the test."""
    cols = columns(t, ag)
    header = [c if c not in dict(ag.pairs).values() else f"{c} (paper)" for c in cols]
    text = [*quote(notes(t))]
    if ag.compared:
        text.append(f"{ag.disagreeing} of {ag.compared} cells with a paper value disagree "
                    f"(marked): more than {REL_TOL:.0%} apart, or a different rank or "
                    "decision.")
    if t.name in ("table7_pl_ranks", "table8_time_ranks") and t.analysis is not None:
        text += ["", *friedman_lines(t.analysis, *paper_ff_lsd(t.analysis.criterion))]
    return tag("section", tag("h3", esc(TITLES[t.name])) + blocks(text)
               + table(header, _cells(t, ag, cols), name=t.name), id=t.name, class_="table")
