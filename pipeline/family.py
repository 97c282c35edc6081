"""`python -m pipeline index DIR`: DIR/README.md, the index of the reading family, and
DIR/index.html, its claims matrix linked into each study's report.html.

Every subfolder of DIR that holds a study (a manifest and a catalog) is one study of the
family; analysis.family summarises each from its catalog and puts them side by side, and
analysis.markdown.family and analysis.html.family render the index. Reads only the stores;
writes only DIR/README.md and DIR/index.html (each whole or not at all, pipeline.atomic).
"""

from __future__ import annotations

from pathlib import Path

from analysis.family import FamilyIndex, family_index, summarize
from analysis.html import family_html
from analysis.markdown.family import family_md
from pipeline import store
from pipeline.atomic import write_text_atomic
from pipeline.catalog import CATALOG, connect
from planner.world import ConfigError

INDEX = "README.md"
INDEX_HTML = "index.html"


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
        con = connect(path)
        try:
            summaries.append(summarize(path.name, store.read_manifest(path) or {}, con))
        finally:
            con.close()
    ix = family_index(summaries)
    out = root / INDEX
    write_text_atomic(out, family_md(ix))
    write_text_atomic(root / INDEX_HTML, family_html(ix))  # the claims matrix of report.html
    return out, ix
