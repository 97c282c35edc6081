"""`python -m pipeline report DIR`: DIR/report/ with Tables 3-10, the statistics, the figures,
report.md and report.html, built from the store alone.

This module reads and writes; analysis computes and renders. It derives the `metrics` and
`coverage` tables (pipeline.derived_writer, which also rebuilds the catalog), reads what the store
holds (analysis.inventory.Inventory), opens the catalog for analysis.results, renders the one
computed Results twice, with analysis.markdown (report.md) and analysis.html (report.html, one
offline file with the mission viewer), and writes every table as CSV and Markdown under
DIR/report/tables/. The animated GIF is drawn only when asked for (`--gif`): it is most of the
build time and the HTML viewer replays every mission. The report is written to a temporary
folder and swapped in, so a failed build leaves the old one.

A missing folder, or one with neither a manifest nor a mission, is a ConfigError (the CLI's
one line, exit 2). A partial store builds what it can: the missing missions are named and every
table built from fewer runs than the config asks for says so ("n = 7 of 10 runs").
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

import duckdb

from analysis import execution
from analysis.clean_study import CleanComparison, compare
from analysis.criteria import criteria, means_sql
from analysis.html import report_html
from analysis.inventory import Inventory, status_line
from analysis.markdown import report_md, table_md
from analysis.painter import KEYS, Painter
from analysis.results import Results, compute
from analysis.significance import RankAnalysis, rank_analyses
from analysis.stopwatch import Stopwatch
from configmodel import first_line
from configmodel.readfile import load_json
from pipeline import atomic, store
from pipeline.catalog import reading
from pipeline.derived_writer import REPORT, derive
from pipeline.lock import locked
from pipeline.store import complete_missions
from planner.world import ConfigError

CLEAN = "clean"  # the clean study beside this one, DIR/../clean (configs/clean.toml)


def read_inventory(root: Path) -> Inventory:
    """The manifest, the complete missions and the failure records of the study at root."""
    root = Path(root)
    if not root.is_dir():
        raise ConfigError(f"{root}: no such study folder; run `python -m pipeline run CONFIG "
                          f"--out {root}` first")
    manifest = store.read_manifest(root)
    present = complete_missions(root)
    if manifest is None and not present:
        raise ConfigError(f"{root}: not a study folder (no manifest.json and no missions)")
    failed = root / "failed"
    failures = ([load_json(p, "failure record") for p in sorted(failed.glob("*.json"))]
                if failed.is_dir() else [])
    try:
        content = store.combine(store.content_digests(root)) if present else None
    except (OSError, ValueError) as e:  # pyarrow's errors are both; a truncated file is one
        raise ConfigError(_unreadable(root, e)) from None
    return Inventory(root, manifest, present, failures, content)


def _unreadable(root: Path, e: BaseException) -> str:
    """One line naming the run file that cannot be read (the digests' error does not say which:
    "Parquet magic bytes not found in footer" was all a truncated file gave)."""
    for path in store.run_files(root):
        try:
            store.file_digest(path)
        except (OSError, ValueError) as err:
            e = err
            where = path
            break
    else:
        where = root
    return (f"{where}: cannot be read ({first_line(e)}); `python -m pipeline verify {root}` "
            "lists what is damaged and `run` redoes it")


def clean_comparison(root: Path, here: Mapping[str, RankAnalysis],
                     ) -> CleanComparison | str | None:
    """This study's ranking beside the clean study next to it, if there is one; a string
    says why a clean study that is there cannot be compared."""
    clean = root.resolve().parent / CLEAN
    if clean == root.resolve() or not (clean / "manifest.json").exists():
        return None
    try:
        with reading(clean) as con:
            scores = con.execute(means_sql("missions")).df()
    except FileNotFoundError:
        return "has no catalog; run it to the end"
    except duckdb.Error as e:  # e.g. a store whose files cannot be read
        first = str(e).strip().splitlines()[0]
        return f"its catalog cannot be queried ({first}); run it again to rebuild the catalog"
    # the criteria of the missions alone: the clean study's fronts are not compared
    there = rank_analyses({"missions": scores},
                          [c for c in criteria("report") if c.view == "missions"])
    return compare(here, there, store.read_manifest(clean) or {})


GIF_FRAMES = 96  # frames of the animation `--gif` draws
# Processes that draw the PNG figures while this one derives, then reads the missions for the
# viewer: matplotlib uses one core, and the figures are most of the build.
FIGURE_WORKERS = min(2, os.cpu_count() or 1)


@dataclass(frozen=True)
class Built:
    path: Path  # DIR/report/report.md
    status: str  # one line: complete, or how many missions are missing
    watch: Stopwatch  # wall and CPU seconds per phase of the build (benchmarks)
    figure_cpu: Mapping[str, float]  # CPU seconds per figure drawn (benchmarks)

    @property
    def html(self) -> Path:
        return self.path.with_name("report.html")


@locked("report")  # one writer per study (pipeline.lock)
def build_report(root: Path, gif_frames: int = 0, painter: Painter | None = None) -> Built:
    """Build DIR/report/ (report.md, report.html, tables/, figures/) from the store;
    gif_frames > 0 also draws the animation with that many frames.  ``painter``: where the
    figures are drawn (:func:`build_reports` draws them in the report's own process);
    without it the report starts figure processes of its own.

    Raises ConfigError for a missing folder or one that holds no study at all.
    """
    root = Path(root)
    watch = Stopwatch()
    inv = read_inventory(root)
    if painter is not None:
        return _build(root, inv, gif_frames, watch, painter)
    # the painter's processes start up while derive runs, unless an earlier report's figures
    # are likely to be copied rather than drawn (analysis.painter)
    with Painter(FIGURE_WORKERS if inv.present else 1,
                 warm=not (root / REPORT / KEYS).is_file()) as painter:
        return _build(root, inv, gif_frames, watch, painter)


def _build_one(root: Path, gif_frames: int) -> tuple[Path, str]:
    """One report of several, in a process of :func:`build_reports`: its figures drawn here,
    since the other cores build the other reports."""
    built = build_report(root, gif_frames, painter=Painter(1))
    return built.path, built.status


def build_reports(roots: list[Path], gif_frames: int = 0):
    """Build the reports of several studies, as many at once as there are cores (at most
    two here: a report is one core's work once its figures are drawn in its own process);
    yields (report.md path, status) in the order of ``roots``.  One report is built as
    :func:`build_report` builds it, its figures drawn beside it."""
    if len(roots) == 1 or FIGURE_WORKERS == 1:
        for root in roots:
            built = build_report(root, gif_frames)
            yield built.path, built.status
        return
    with ProcessPoolExecutor(FIGURE_WORKERS, mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(_build_one, root, gif_frames) for root in roots]
        try:
            for f in futures:
                yield f.result()
        except BaseException:
            for f in futures:
                f.cancel()
            raise


def _build(root: Path, inv: Inventory, gif_frames: int, watch: Stopwatch,
           painter: Painter) -> Built:
    final = root / REPORT
    tmp = atomic.new_sibling(final)  # .report.tmp.<pid>
    try:
        _fill(root, inv, gif_frames, watch, painter, tmp)
        atomic.swap_folder(tmp, final)
    except BaseException:  # a full disk, an interrupt: the old report stays, no half new one
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return Built(final / "report.md", status_line(inv), watch, dict(painter.cpu))


def _fill(root: Path, inv: Inventory, gif_frames: int, watch: Stopwatch, painter: Painter,
          tmp: Path) -> None:
    """Derive, compute and write the report's files into the folder ``tmp``."""
    res: Results | None = None
    clean = None
    derive(root)  # also with no mission: drops derived tables an earlier store left behind
    watch.lap("derive")
    ran = None  # the execution section (analysis.execution), from the provenance table
    if inv.present:
        with reading(root) as con:
            provenance = execution.read(con)  # None for a store without one
            timeline = None
            if provenance is not None:  # drawn beside the report's other figures
                ex = execution.summarize(provenance)
                timeline = painter.start([execution.timeline_job(
                    provenance, ex, tmp / "figures" / "execution_timeline.png")], root / REPORT)
            res = compute(con, inv, tmp / "figures", gif_frames,
                          painter=painter, watch=watch, earlier=root / REPORT)
        if timeline is not None:
            ran = ex, timeline()[0].path
        watch.restart()
        # what the figures were drawn from, so the next report copies those it would redraw
        (tmp / KEYS).write_text(json.dumps(painter.keys, indent=1, sort_keys=True) + "\n",
                                encoding="utf-8")
        tables = tmp / "tables"
        for t in res.tables:
            tables.mkdir(exist_ok=True)
            t.data.to_csv(tables / f"{t.name}.csv", index=False)
            (tables / f"{t.name}.md").write_text(table_md(t), encoding="utf-8")
        clean = clean_comparison(root, res.analyses)
    section = "\n" + "\n".join(execution.execution_md(ran[0], ran[1].name)) if ran else ""
    (tmp / "report.md").write_text(report_md(inv, res, clean) + section, encoding="utf-8")
    watch.lap("markdown")
    (tmp / "report.html").write_text(
        report_html(inv, res, clean, (execution.execution_lines(ran[0]), ran[1]) if ran else None),
        encoding="utf-8")
    watch.lap("html")
