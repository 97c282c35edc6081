"""`python -m pipeline index DIR`: DIR/README.md, the index of the reading family, and
DIR/index.html, its claims matrix linked into each study's report.html.

Every subfolder of DIR that holds a study (a manifest and a catalog) is one study of the
family; analysis.family summarises each from its catalog and puts them side by side, and
analysis.markdown.family and analysis.html.family render the index. Reads only the stores;
writes only DIR/README.md and DIR/index.html (each whole or not at all, pipeline.atomic), and
never over a file of that name it did not write (a user's own README.md).
"""

from __future__ import annotations

import os
from pathlib import Path

from analysis.family import FamilyIndex, family_index, summarize
from analysis.html import family_html
from analysis.markdown.family import family_md
from configmodel.readfile import read_text
from pipeline import store
from pipeline.atomic import write_text_atomic
from pipeline.catalog import CATALOG, reading
from planner.world import ConfigError

INDEX = "README.md"
INDEX_HTML = "index.html"
MAX_PAGE_BYTES = 16 * 2**20  # the index of a family of studies is tens of KB


def studies(root: Path) -> list[Path]:
    """The study folders under ``root``, by name."""
    return sorted(p for p in Path(root).iterdir()
                  if p.is_dir() and (p / "manifest.json").exists() and (p / CATALOG).exists())


def build_index(root: Path) -> tuple[Path, FamilyIndex]:
    """Summarise every study under ``root`` and write ``root/README.md``."""
    root = Path(root)
    if not root.is_dir():
        raise ConfigError(f"{root}: no such folder")
    found = studies(root)
    if not found:
        raise ConfigError(f"{root}: holds no study (no subfolder with manifest.json and "
                          f"{CATALOG}); run `make study` first")
    summaries = []
    for path in found:
        with reading(path) as con:
            summaries.append(summarize(path.name, store.read_manifest(path) or {}, con))
    ix = family_index(summaries)
    pages = {root / INDEX: family_md(ix),
             root / INDEX_HTML: family_html(ix)}  # the claims matrix of report.html
    for path, text in pages.items():  # both checked before either is written
        check_ours(path, text)
    for path, text in pages.items():
        write_text_atomic(path, text)
    return root / INDEX, ix


def _signature(text: str) -> str:
    """The line that marks a page as this command's: the Markdown title, the HTML <title>."""
    return next(line for line in text.splitlines() if line.startswith(("# ", "<title>")))


def check_ours(path: Path, text: str) -> None:
    """Refuse to replace a file at ``path`` that this command did not write (a user's own
    README.md in DIR): one it wrote carries the signature line of ``text``, the page it would
    write now.  A folder, a FIFO, a device or a runaway size is not one of ours either."""
    if not os.path.lexists(path):
        return
    try:
        ours = _signature(text) in read_text(path, "index page", MAX_PAGE_BYTES).splitlines()
    except ConfigError:
        ours = False
    if not ours:
        raise ConfigError(f"{path}: exists and was not written by `python -m pipeline index`; "
                          "move it, or index another folder")
