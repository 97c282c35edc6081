"""HTML primitives: escaping, the few inline marks the shared wording uses, tables.

The report's sentences are worded once (analysis.markdown's line builders, analysis.errata,
analysis.claims) with at most **bold**, `code` and Markdown pipe tables in them; `inline` and
`blocks` turn exactly that into HTML, so the HTML report says what report.md says.
"""

from __future__ import annotations

import base64
import html
import json
import math
import re
from collections.abc import Iterable, Sequence
from pathlib import Path

from analysis.formatting import fmt

_CODE = re.compile(r"`([^`]+)`")
_BOLD = re.compile(r"\*\*(.+?)\*\*")


def esc(text: str) -> str:
    return html.escape(str(text), quote=True)


def inline(text: str) -> str:
    """Escaped text with `code` and **bold** as HTML."""
    parts = re.split(r"(`[^`]+`)", str(text))
    out = []
    for p in parts:
        m = _CODE.fullmatch(p)
        out.append(f"<code>{esc(m.group(1))}</code>" if m else
                   _BOLD.sub(r"<strong>\1</strong>", esc(p).replace("\\|", "|")))
    return "".join(out)


def tag(name: str, body: str = "", **attrs) -> str:
    """<name attrs>body</name>; attribute names use _ for -, None values are left out."""
    a = "".join(f' {k.rstrip("_").replace("_", "-")}="{esc(v)}"' for k, v in attrs.items()
                if v is not None)
    return f"<{name}{a}>{body}</{name}>"


def figure(path: Path, caption: str) -> str:
    """A PNG inside the page (a data URI: the page stays one offline file), with its caption."""
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return tag("figure", f'<img alt="{esc(caption)}" src="data:image/png;base64,{data}">'
               + tag("figcaption", esc(caption)))


def sort_value(v) -> str | None:
    """The raw value a column sorts by (data-v): numbers as numbers, the rest as text."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return None
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, int | float):
        return repr(float(v)) if isinstance(v, float) else str(v)
    try:  # numpy scalars
        return sort_value(v.item())
    except AttributeError:
        return None


def cell(v, cls: str | None = None, title: str | None = None) -> str:
    text = v if isinstance(v, str) else fmt(v)
    return tag("td", inline(text) if isinstance(v, str) else esc(text),
               data_v=None if isinstance(v, str) else sort_value(v), class_=cls, title=title)


def table(header: Sequence[str], rows: Iterable[str], name: str | None = None,
          caption: str | None = None) -> str:
    """A sortable, filterable table (report.js enhances every table.data); rows are <tr>s."""
    head = "".join(tag("th", inline(h), scope="col") for h in header)
    cap = tag("caption", inline(caption)) if caption else ""
    return tag("table", f"{cap}<thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody>",
               class_="data", data_name=name)


def row(cells: Iterable[str], **attrs) -> str:
    return tag("tr", "".join(cells), **attrs)


def _pipe_table(lines: list[str]) -> str:
    def split(line: str) -> list[str]:
        return [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]

    header, body = split(lines[0]), [split(x) for x in lines[2:]]
    return table(header, (row(tag("td", inline(c)) for c in r) for r in body))


def blocks(lines: Sequence[str]) -> str:
    """Paragraphs, '#' headings, '- ' lists, '> ' notes, pipe tables, ``` fences as HTML."""
    lines = [x for line in lines for x in line.split("\n")]  # md_table gives one string
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        if not line.strip():
            i += 1
            continue
        if line.startswith("#"):
            level = min(len(line) - len(line.lstrip("#")), 6)
            out.append(tag(f"h{level}", inline(line.lstrip("#").strip())))
            i += 1
            continue
        if line.startswith("```"):
            j = lines.index("```", i + 1) if "```" in lines[i + 1:] else len(lines)
            out.append(tag("pre", esc("\n".join(lines[i + 1:j]))))
            i = j + 1
            continue
        for prefix, make in (("|", None), ("- ", "ul"), ("> ", "blockquote")):
            if line.startswith(prefix):
                j = i
                while j < len(lines) and lines[j].startswith(prefix):
                    j += 1
                group = lines[i:j]
                if make is None:
                    out.append(_pipe_table(group))
                elif make == "ul":
                    out.append(tag("ul", "".join(tag("li", inline(x[2:])) for x in group)))
                else:
                    out.append(tag("blockquote", "".join(tag("p", inline(x[2:]))
                                                         for x in group)))
                i = j
                break
        else:
            out.append(tag("p", inline(line)))
            i += 1
    return "\n".join(out)


def json_script(data, element_id: str) -> str:
    """Data for the page's scripts: JSON inside <script type="application/json">."""
    text = json.dumps(data, separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    return (f'<script type="application/json" id="{element_id}">'
            + text.replace("</", "<\\/") + "</script>")
