"""Whole-or-nothing writes of what the commands build beside the stores: one text file (the
family index, the sweep's report) and one folder (a study's ``report/``, compare's output).

A reader, or a command killed half way, sees the old version or the new one, never a mix: the
new one is written under a temporary sibling name (``.<name>.tmp.<pid>``, the store's temp
mark, so ``pipeline.store.sweep_tmp`` recognises a dead writer's leftovers) and then renamed
over the old.  The run tables have their own writer (``pipeline.store.atomic`` and
``store.Group``); a text file here goes through it too, fsync included.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from pipeline import store


def write_text_atomic(path: Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` through a temporary sibling, fsync'd and renamed over
    ``path``; a failed write (a full disk) leaves neither a temp file nor half a file."""
    path = Path(path)
    with store.atomic(path) as fh:
        fh.write(text.encode("utf-8"))
    return path


def new_sibling(dest: Path) -> Path:
    """A fresh, empty folder to build ``dest`` in: ``.<name>.tmp.<pid>`` beside it (a leftover
    of an earlier process with this pid is removed first).  The caller removes it when the
    build fails; :func:`swap_folder` puts it in place when it succeeds."""
    dest = Path(dest)
    tmp = store.tmp_path(dest.with_name(f".{dest.name}"))
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    return tmp


def swap_folder(new: Path, dest: Path) -> None:
    """Put the folder ``new`` in the place of ``dest``: ``dest``, if it exists, is removed whole
    and ``new`` renamed to it (same parent, so the rename is one step).

    This deletes ``dest`` and everything in it without looking: pass only a folder the
    project itself writes and owns whole (a study's ``report/``, the output folder of
    ``compare``).  It never checks that ``dest`` is such a folder; a marker that proves it
    (for ``compare --out``, which a user names) is a later change.
    """
    shutil.rmtree(dest, ignore_errors=True)
    Path(new).rename(dest)
