"""Markdown primitives: tables, the 'ours (paper)' cell and the paper's row labels."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import pandas as pd

from analysis.formatting import fmt


def md_table(header: Sequence[str], rows: Iterable[Sequence]) -> str:
    """A Markdown table; non-string cells go through `fmt`."""
    def cell(c) -> str:  # a literal | would end the cell: |R_i - R_j|, |dz|
        return (c if isinstance(c, str) else fmt(c)).replace("|", "\\|")

    lines = ["| " + " | ".join(map(cell, header)) + " |",
             "|" + "|".join(" --- " for _ in header) + "|"]
    lines += ["| " + " | ".join(map(cell, r)) + " |" for r in rows]
    return "\n".join(lines)


def md_frame(df: pd.DataFrame) -> str:
    return md_table(list(df.columns), df.itertuples(index=False, name=None))


def known(v):
    """A value read from a frame, or None where it is missing (None or NaN)."""
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else v


def pair(ours, theirs) -> str:
    """'ours (paper)' cell; ours alone where the paper prints nothing."""
    theirs = known(theirs)
    return f"{fmt(ours)} ({fmt(theirs)})" if theirs is not None else fmt(ours)


def stat_label(stat: str) -> str:
    """A row label of the paper's tables: Best, Mean, Worst, STD."""
    return stat.upper() if stat == "std" else stat.capitalize()


def code(text) -> str:
    """Text from outside the project (a plugin's exception, a failure record) as one inline
    code span: Markdown reads nothing inside one (no emphasis, link, heading or raw HTML), and
    the HTML report (analysis.html.markup.inline) escapes it as code.  Its line breaks become
    spaces and its backticks, which would end the span, quotes."""
    return "`" + " ".join(str(text).replace("`", "'").split()) + "`"


def quote(lines: Iterable[str]) -> list[str]:
    """Block-quoted lines (the report's notes and caveats)."""
    return [f"> {line}" for line in lines]
