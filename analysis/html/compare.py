"""compare.html: the comparison's sections as analysis.markdown.compare words them, with the
critical-difference diagrams inside the file (one offline page, no charts library)."""

from __future__ import annotations

from analysis.compare import Comparison
from analysis.html.markup import blocks, esc, figure, tag
from analysis.html.page import fill
from analysis.markdown.compare import Source, compare_sections, name


def compare_html(cmp: Comparison, sources: list[Source], protocol: dict) -> str:
    """The whole page; the same stores give the same bytes."""
    title = f"Comparison: {', '.join(name(a) for a in cmp.new) or 'no new algorithm'}"
    sections = compare_sections(cmp, sources, protocol)
    nav = "".join(tag("a", esc(h), href=f"#{i}") for i, h, _ in sections)
    body = [tag("header", tag("h1", esc(title + " beside the reference stores"))),
            tag("nav", nav)]
    body += [tag("section", tag("h2", esc(h)) + blocks(lines), id=i) for i, h, lines in sections]
    if cmp.figures:
        body.append(tag("section", tag("h2", "5. Critical-difference diagrams")
                        + "".join(figure(f.path, f.caption) for f in cmp.figures), id="cd"))
    return fill(title, "\n".join(body), {}, charts=False)
