"""The commands of ``python -m pipeline``: each one's options, declared once as a frozen dataclass
(pipeline.cli_args turns every field into its argparse argument and its --help line), and the
function that runs it with them validated.

A new command is a dataclass whose docstring is its one-line help, a function taking it, and a
line in :data:`COMMANDS`.  ``mission`` (pipeline.mission_cli) and ``scenarios``
(pipeline.scenarios_cli) have modules of their own.
"""

from __future__ import annotations

import shlex
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from configmodel import Validated
from pipeline.cli_args import arg
from pipeline.mission_cli import MissionOptions, mission
from planner.world import ConfigError

EXECUTORS = ("ray", "serial")
_EXECUTOR = "where the missions run: Ray workers, or this process one after another"
_WORKERS = "local Ray CPUs"


@dataclass(frozen=True)
class RunOptions(Validated):
    """run every mission of a study config not yet complete"""

    config: tuple[str, ...] = arg(doc="study config, e.g. configs/paper.toml; several run one "
                                  "after another in one Ray session", positional=True)
    out: str | None = arg(None, doc="study folder (default results/<config name>; one config "
                          "only)")
    executor: str = arg("ray", choices=EXECUTORS, doc=_EXECUTOR)
    workers: int = arg(2, range=(1, 1024), doc=_WORKERS)
    ray_address: str | None = arg(None, doc="an existing Ray cluster, e.g. 10.0.0.5:6379")
    shared_store: bool = arg(False, doc="every node of --ray-address sees --out at the same "
                             "path (NFS, a parallel filesystem): workers write their own "
                             "missions' files")
    redo: bool = arg(False, doc="recompute the missions DIR holds from other inputs (config, "
                     "scenarios or code); without it such a DIR is refused")
    force: bool = arg(False, doc="run a study larger than the stated bounds "
                      "(pipeline/budget.py)")
    mission_timeout: float | None = arg(None, positive=True, range=(0.0, 1e7), unit="s",
                                        doc="seconds a plugin's mission may run before it is "
                                            "failed (built-in missions are bounded by their "
                                            "budget)")


@dataclass(frozen=True)
class SqlOptions(Validated):
    """run one read-only SQL query over a study's views"""

    dir: str = arg(doc="study folder or archive", positional=True)
    query: str = arg(doc='e.g. "SELECT algorithm, avg(path_length_km) FROM missions GROUP BY '
                     'ALL ORDER BY ALL"', positional=True)
    max_rows: int = arg(200, range=(0, 1_000_000), doc="rows printed")
    timeout: float | None = arg(None, positive=True, range=(0.0, 86_400.0), unit="s",
                                doc="seconds before the query is interrupted")


@dataclass(frozen=True)
class VerifyOptions(Validated):
    """re-check a finished study from its files"""

    dir: str = arg(doc="study folder or archive (also checks the archive's members)",
                   positional=True)


@dataclass(frozen=True)
class SchemaOptions(Validated):
    """print the data dictionary: every view's columns, types, units and meanings"""

    dir: str | None = arg(None, doc="study folder or archive (default: the declared tables)",
                          positional=True)
    markdown: bool = arg(False, doc="as Markdown (declared tables only)")


@dataclass(frozen=True)
class SweepOptions(Validated):
    """the budget sweep: readings x budgets, then the sweep's report OUT/README.md"""

    # the defaults of --readings and --budgets are read when the sweep runs: importing
    # pipeline.sweep costs seconds (pandas, matplotlib), which every other command would pay
    out: str = arg("results/sweep", doc="sweep folder")
    readings: tuple[str, ...] | None = arg(None, doc="configs/<reading>.toml (default: paper "
                                           "closest)")
    budgets: tuple[str, ...] | None = arg(None, doc="POPxITERATIONS each (default: 10x10 20x25 "
                                          "30x50 50x100 100x200)")
    runs: int | None = arg(None, range=(1, 10_000), doc="runs per cell, by default the config's")
    executor: str = arg("ray", choices=EXECUTORS, doc=_EXECUTOR)
    workers: int = arg(2, range=(1, 1024), doc=_WORKERS)


@dataclass(frozen=True)
class IndexOptions(Validated):
    """write DIR/README.md, the index of the studies in DIR (the reading family)"""

    dir: str = arg("results", doc="folder of studies", positional=True)


@dataclass(frozen=True)
class ReportOptions(Validated):
    """build DIR/report/ (report.md, report.html, tables, figures)"""

    dir: tuple[str, ...] = arg(doc="study folder or archive; several are built two at a time",
                               positional=True)
    gif: bool = arg(False, doc="also draw the animated GIF of a mission (most of the build "
                    "time)")
    out: str | None = arg(None, doc="for an archive: the study folder the report is built in "
                          "(default: the archive's path without .zip)")


@dataclass(frozen=True)
class CompareOptions(Validated):
    """new algorithms beside reference stores that ran the same protocol: OUT/compare.md and
    compare.html"""

    mine: str = arg(doc="study folder or archive of the new algorithm(s)", positional=True)
    reference: tuple[str, ...] = arg(doc="reference study folders or archives", positional=True)
    out: str | None = arg(None, doc="report folder (default MINE/compare, or beside an archive); "
                          "an existing one only if compare wrote it")


@dataclass(frozen=True)
class ArchiveOptions(Validated):
    """pack a finished study into one file (DIR.zip) that sql, verify, report and compare read
    as they read the folder"""

    dir: str = arg(doc="study folder", positional=True)
    out: str | None = arg(None, doc="archive file (default DIR.zip)")


def _run(o: RunOptions) -> int:
    from pipeline import isolated
    from pipeline.catalog import check_root
    from pipeline.config import load_config
    from pipeline.runner import run_studies
    from planner.optimizers import plugins

    plugins.describe_elsewhere(isolated.describe)  # no plugin's code runs in this driver
    configs = [load_config(c) for c in o.config]  # every config checked before any runs
    if o.out and len(configs) > 1:
        raise ConfigError("--out: one folder for one config; several configs each go to "
                          "results/<config name>")
    studies = [(cfg, Path(o.out) if o.out else Path("results") / cfg.name)
               for cfg in configs]
    seen: dict[Path, str] = {}
    for (cfg, out), path in zip(studies, o.config, strict=True):
        check_root(out)  # a folder DuckDB would misread: refused before any study runs
        if out in seen:
            raise ConfigError(f"{path}: names the study {cfg.name!r} as {seen[out]} does "
                              f"(both would write {out}/); run them one at a time with --out")
        seen[out] = path

    def done(cfg, out: Path, summary) -> None:
        for label, error in summary.failed:
            print(f"FAILED {label}: {error}", file=sys.stderr)
        print(f"{summary.done} run, {summary.skipped} skipped, {len(summary.failed)} failed "
              f"of {summary.total} missions in {summary.wall_s:.1f} s; results in {out}/ "
              f"(content_sha256 {summary.content_sha256[:16]}...)")
        print(f"query: python -m pipeline sql {shlex.quote(str(out))} "
              "\"SELECT * FROM missions LIMIT 5\"")

    # several configs share one Ray session: its start and the workers' kernels, once
    summaries = run_studies(studies, executor=o.executor, workers=o.workers,
                            ray_address=o.ray_address, redo=o.redo, force=o.force,
                            shared_store=o.shared_store, done=done,
                            mission_timeout=o.mission_timeout)
    return 1 if any(s.failed for s in summaries) else 0


def _sql(o: SqlOptions) -> int:
    from pipeline import sqlguard
    from pipeline.bundle import study_folder
    from pipeline.catalog import format_table, reading
    from pipeline.lock import refuse_if_held
    from pipeline.signals import RECEIVED

    stmt = sqlguard.statement(o.query)  # refused before the study is even opened
    root = study_folder(o.dir)
    refuse_if_held(root, "sql")  # a run mid-way: its store is not yet what it will hold
    if not (root / "manifest.json").is_file():
        raise ConfigError(f"{root}: no study here (no manifest.json); run `python -m pipeline "
                          "run CONFIG --out DIR` first")
    with reading(root) as con:
        res = sqlguard.run(con, stmt, o.max_rows, o.timeout,
                           lambda: RECEIVED[-1] if RECEIVED else None)
    print(format_table(res.columns, res.rows, o.max_rows, res.more))
    return 0


def _verify(o: VerifyOptions) -> int:
    from pipeline.verify import verify

    path = Path(o.dir)
    if path.is_file():
        from pipeline.bundle import verify_archive

        problems, root, sha = verify_archive(path)
        what = f"archive sha256 {sha}; members, "
    else:
        from pipeline.lock import refuse_if_held

        refuse_if_held(path, "verify")
        problems, root, what = verify(path), path, ""
    for line in problems:
        print(line)
    if problems:
        from pipeline.verify import hint

        redo = "pack it again from a sound study folder" if path.is_file() else \
            hint(problems, o.dir)
        print(f"verify: {len(problems)} problem(s) in {o.dir}; {redo}", file=sys.stderr)
        return 1
    from pipeline.verify import outcomes

    for line in outcomes(root):
        print(f"  {line}")
    print(f"verify: {o.dir} is sound ({what}files, digests, clearances, content_sha256)")
    return 0


def _compare(o: CompareOptions) -> int:
    from pipeline.compare import compare_stores

    done = compare_stores(o.mine, list(o.reference), Path(o.out) if o.out else None)
    print(f"compare: {done.path} and {done.html.name} ({', '.join(done.new)} beside "
          f"{', '.join(done.reference)})")
    return 0


def _archive(o: ArchiveOptions) -> int:
    from pipeline.bundle import pack

    packed = pack(Path(o.dir), Path(o.out) if o.out else None)
    print(f"archive: {packed.path} ({packed.members} members, {packed.bytes / 1e6:.1f} MB, "
          f"content_sha256 {packed.content_sha256[:16]}...)")
    print(f"sha256 {packed.sha256}")
    return 0


def _schema(o: SchemaOptions) -> int:
    from pipeline import schema
    from pipeline.catalog import reading

    if o.dir is None:
        if o.markdown:
            print(schema.markdown(), end="")
            return 0
        views = {name: [(c.name, str(c.type), f"{c.doc} [{c.unit}]" if c.unit else c.doc)
                        for c in cols] for name, cols in schema.dictionary().items()}
    else:
        from pipeline.bundle import study_folder
        from pipeline.lock import refuse_if_held

        root = study_folder(o.dir)
        refuse_if_held(root, "schema")
        if not (root / "study.duckdb").exists():
            raise ConfigError(f"{root}: no study here (no study.duckdb)")
        with reading(root) as con:
            rows = con.execute("SELECT table_name, column_name, data_type, coalesce(comment, '') "
                               "FROM duckdb_columns() WHERE NOT internal "
                               "ORDER BY table_name, column_index").fetchall()
        views: dict[str, list] = {}
        for view, column, kind, note in rows:
            views.setdefault(view, []).append((column, kind, note))
    for view, cols in views.items():
        print(f"{view}: {schema.TABLE_DOCS.get(view, '')}")
        width = max(len(c[0]) for c in cols)
        for column, kind, note in cols:
            print(f"  {column:<{width}}  {kind:<8}  {note}")
    return 0


def _sweep(o: SweepOptions) -> int:
    from pipeline.sweep import BUDGETS, READINGS, parse_budget, reading_configs, run_sweep
    from planner.world import check_id

    readings = o.readings or list(READINGS)
    for name in readings:  # a reading names configs/<reading>.toml, never another path
        if problem := check_id(name):
            raise ConfigError(f"--readings: {problem}")
    budgets = [parse_budget(b) for b in o.budgets] if o.budgets else list(BUDGETS)
    path = run_sweep(Path(o.out), reading_configs(readings), budgets, o.runs,
                     executor=o.executor, workers=o.workers)
    print(f"sweep: {path}")
    return 0


def _index(o: IndexOptions) -> int:
    from pipeline.family import build_index

    path, ix = build_index(Path(o.dir))
    print(f"index: {path} ({len(ix.studies)} studies: {', '.join(s.name for s in ix.studies)})")
    return 0


def _report(o: ReportOptions) -> int:
    from pipeline.report import GIF_FRAMES, build_reports

    paths = [Path(d) for d in o.dir]
    if o.out and (len(paths) > 1 or not paths[0].is_file()):
        raise ConfigError("--out: only for one archive (a study folder's report goes in it)")
    for path in paths:  # every folder checked before any report is built
        if not path.exists():
            raise ConfigError(f"{path}: no such study folder; run `python -m pipeline run "
                              f"CONFIG --out {path}` first")
    roots = []
    for root in paths:
        if root.is_file():  # an archive: the report goes beside it, in a working copy
            from pipeline.bundle import SUFFIX, working_copy
            from pipeline.catalog import check_root

            out = Path(o.out) if o.out else root.with_name(root.name.removesuffix(SUFFIX))
            check_root(out)  # a folder DuckDB would misread: refused before a file is copied
            root = working_copy(root, out)
        roots.append(root)
    # an empty folder, or one that holds no study, raises ConfigError
    for path, status in build_reports(roots, GIF_FRAMES if o.gif else 0):
        print(f"report: {path} and report.html ({status})")
    return 0


COMMANDS: dict[str, tuple[type, Callable[..., int]]] = {  # name -> (options, function)
    "mission": (MissionOptions, mission),
    "run": (RunOptions, _run),
    "sql": (SqlOptions, _sql),
    "verify": (VerifyOptions, _verify),
    "schema": (SchemaOptions, _schema),
    "sweep": (SweepOptions, _sweep),
    "index": (IndexOptions, _index),
    "report": (ReportOptions, _report),
    "compare": (CompareOptions, _compare),
    "archive": (ArchiveOptions, _archive),
}
