"""The command line: ``python -m pipeline COMMAND ...`` (docs/design.md section 3.1)."""

from __future__ import annotations

import argparse
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from configmodel import Validated, build, describe, param
from planner.world import ConfigError

DEFAULT_CONFIG = "configs/paper.toml"


# The numeric options, declared like every other configuration: each has a finite domain and a
# mistake is one line naming the option ("--max-rows: must be in [0, 1e+06], got -1").

@dataclass(frozen=True)
class MissionOptions(Validated):
    run: int = param(0, range=(0, 1_000_000), doc="run number (seeds are keyed by it)")


@dataclass(frozen=True)
class RunOptions(Validated):
    workers: int = param(2, range=(1, 1024), doc="local Ray CPUs")


@dataclass(frozen=True)
class SqlOptions(Validated):
    max_rows: int = param(200, range=(0, 1_000_000), doc="rows printed")
    timeout: float | None = param(None, positive=True, range=(0.0, 86_400.0), unit="s",
                                  doc="interrupt the query after this long")


@dataclass(frozen=True)
class SweepOptions(Validated):
    runs: int | None = param(None, range=(1, 10_000), doc="runs per cell")
    workers: int = param(2, range=(1, 1024), doc="local Ray CPUs")


def _options(cls: type, args: argparse.Namespace):
    """The declared options of ``cls`` from the parsed arguments, validated."""
    given = {f.name: getattr(args, f.name) for f in describe(cls)
             if getattr(args, f.name, None) is not None}
    try:
        return build(cls, given, kind="option")
    except ConfigError as e:  # "max_rows: ..." -> "--max-rows: ..."
        name, _, rest = str(e).partition(": ")
        raise ConfigError(f"--{name.replace('_', '-')}: {rest}") from None


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage mistake is one line like every other refusal."""

    def error(self, message: str):
        print(f"error: {self.prog}: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


def _mission(args: argparse.Namespace) -> int:
    from pipeline import budget
    from pipeline.config import load_config
    from pipeline.tasks import MissionSpec, plan_for
    from planner.optimizers import REGISTRY, plugins
    from planner.plugin_ids import algorithm_id

    opts = _options(MissionOptions, args)
    cfg = load_config(args.config)
    from planner.world import check_id

    problem = check_id(args.scenario)  # an id, never a path to some other file
    if problem:
        raise ConfigError(f"scenario: {problem}")
    if problem := plugins.check_name(args.algorithm, REGISTRY):
        raise ConfigError(f"algorithm: {problem}")
    if args.algorithm not in REGISTRY:  # a plugin: load it now, one line if it cannot be
        try:
            plugins.resolve(args.algorithm)
        except plugins.PluginError as e:
            raise ConfigError(f"algorithm: {e}") from None
    args.algorithm = algorithm_id(args.algorithm)
    scenario = cfg.scenario(args.scenario)
    e, steps, gib = budget.mission_size(cfg, scenario, args.algorithm)
    too_big = budget.check(budget.Size(1, e, e, steps, gib))
    if too_big and not args.force:
        raise ConfigError(f"mission: {too_big}")
    args.run = opts.run

    def progress(done: int, total: int) -> None:
        if sys.stderr.isatty():
            print(f"\rplanning {done}/{total} steps", end="", file=sys.stderr, flush=True)

    plan = plan_for(MissionSpec(cfg, scenario, args.algorithm, args.run), progress)
    if sys.stderr.isatty():
        print(file=sys.stderr)
    lower = scenario.straight_line_km()
    print(f"mission {scenario.id} {args.algorithm} run {args.run} "
          f"({cfg.name}: {cfg.variant}, N={cfg.pop_size}, T={cfg.iterations}, "
          f"constraint={scenario.world.constraint})")
    print(f"  reached goal          {'yes' if plan.reached_goal else 'no'}")
    print(f"  path length           {plan.path_length_km:.3f} km "
          f"(straight line {lower:.3f} km, +{100 * (plan.path_length_km / lower - 1):.1f} %)")
    print(f"  planned min clearance {plan.planned_min_clearance_km:.3f} km "
          f"(swept, radius R = {scenario.world.radius_km} km, no margin)")
    print(f"  infeasible steps      {plan.infeasible_steps} of {len(plan.steps)} "
          f"(margin {scenario.world.margin_km} km)")
    print(f"  evaluations           {plan.n_evals}")
    print(f"  planning time         {plan.planning_wall_s:.2f} s "
          f"({1e3 * plan.planning_wall_s / max(len(plan.steps) - 1, 1):.1f} ms per step)")
    print(f"  planned arrival       {plan.times_s[-1]:.1f} s at "
          f"{scenario.world.cruise_speed_mps} m/s")
    if np.any(plan.clearance_km < 0):
        print("  WARNING: the planned path enters an obstacle")
    if args.no_flight:
        return 0
    from pipeline.tasks import fly_plan

    options = {**cfg.flight}
    if args.paper_literal:
        options["paper_literal"] = True
    if args.waypoint_step:
        options["reference"] = "waypoint_step"
    flight = fly_plan(cfg, plan, **options)
    m = flight.metrics
    mode = ("paper-literal PID" if options.get("paper_literal") else "PID + feed-forward") + \
        f", {flight.options['reference']} reference"
    print(f"flight ({mode})")
    print(f"  status                {m['status']}")
    print(f"  flight time           {m['flight_time_s']:.1f} s "
          f"(planned arrival {plan.times_s[-1]:.1f} s, largest schedule lag "
          f"{m['schedule_lag_max_s']:.1f} s)")
    print(f"  path length flown     {m['path_length_flown_km']:.3f} km")
    print(f"  tracking RMS x/y/z    {m['rms_x_m']:.2f} / {m['rms_y_m']:.2f} / "
          f"{m['rms_z_m']:.2f} m (max {m['max_err_x_m']:.2f} / {m['max_err_y_m']:.2f} / "
          f"{m['max_err_z_m']:.2f} m)")
    print(f"  cross-track RMS / max {m['xtrack_rms_m']:.2f} / {m['xtrack_max_m']:.2f} m")
    print(f"  flown min clearance   {m['flown_min_clearance_km']:.3f} km "
          f"({m['collisions_flown']} obstacles entered)")
    print(f"  energy, peak tilt     {m['energy_J'] / 1e3:.1f} kJ, {m['tilt_max_deg']:.1f} deg")
    print(f"  mission time (ET)     {m['flight_time_s'] + plan.planning_wall_s:.1f} s "
          "(flight + planning)")
    entered = m["collisions_flown"] > 0 or plan.planned_min_clearance_km < 0
    if entered:
        print("  COLLISION: the planned path or the flight enters an obstacle")
    return 0 if m["status"] == "done" and not entered else 1


def _run(args: argparse.Namespace) -> int:
    from pipeline.config import load_config
    from pipeline.runner import run_studies

    opts = _options(RunOptions, args)
    configs = [load_config(c) for c in args.config]  # every config checked before any runs
    if args.out and len(configs) > 1:
        raise ConfigError("--out: one folder for one config; several configs each go to "
                          "results/<config name>")
    studies = [(cfg, Path(args.out) if args.out else Path("results") / cfg.name)
               for cfg in configs]
    seen: dict[Path, str] = {}
    for (cfg, out), path in zip(studies, args.config, strict=True):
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
    summaries = run_studies(studies, executor=args.executor, workers=opts.workers,
                            ray_address=args.ray_address, redo=args.redo, force=args.force,
                            shared_store=args.shared_store, done=done)
    return 1 if any(s.failed for s in summaries) else 0


def _sql(args: argparse.Namespace) -> int:
    from pipeline import sqlguard
    from pipeline.bundle import study_folder
    from pipeline.catalog import connect, format_table
    from pipeline.signals import RECEIVED

    opts = _options(SqlOptions, args)
    stmt = sqlguard.statement(args.query)  # refused before the study is even opened
    root = study_folder(args.dir)
    if not (root / "manifest.json").is_file():
        raise ConfigError(f"{root}: no study here (no manifest.json); run `python -m pipeline "
                          "run CONFIG --out DIR` first")
    con = connect(root)
    try:
        res = sqlguard.run(con, stmt, opts.max_rows, opts.timeout,
                           lambda: RECEIVED[-1] if RECEIVED else None)
    finally:
        con.close()
    print(format_table(res.columns, res.rows, opts.max_rows, res.more))
    return 0


def _verify(args: argparse.Namespace) -> int:
    from pipeline.verify import verify

    path = Path(args.dir)
    if path.is_file():
        from pipeline.bundle import verify_archive

        problems, root, sha = verify_archive(path)
        what = f"archive sha256 {sha}; members, "
    else:
        problems, root, what = verify(path), path, ""
    for line in problems:
        print(line)
    if problems:
        redo = ("pack it again from a sound study folder" if path.is_file() else
                f"`python -m pipeline run CONFIG --out {args.dir}` redoes the damaged missions "
                "and records the unrecorded ones")
        print(f"verify: {len(problems)} problem(s) in {args.dir}; {redo}", file=sys.stderr)
        return 1
    from pipeline.verify import outcomes

    for line in outcomes(root):
        print(f"  {line}")
    print(f"verify: {args.dir} is sound ({what}files, digests, clearances, content_sha256)")
    return 0


def _compare(args: argparse.Namespace) -> int:
    from pipeline.compare import compare_stores

    done = compare_stores(args.mine, args.reference, Path(args.out) if args.out else None)
    print(f"compare: {done.path} and {done.html.name} ({', '.join(done.new)} beside "
          f"{', '.join(done.reference)})")
    return 0


def _archive(args: argparse.Namespace) -> int:
    from pipeline.bundle import pack

    packed = pack(Path(args.dir), Path(args.out) if args.out else None)
    print(f"archive: {packed.path} ({packed.members} members, {packed.bytes / 1e6:.1f} MB, "
          f"content_sha256 {packed.content_sha256[:16]}...)")
    print(f"sha256 {packed.sha256}")
    return 0


def _schema(args: argparse.Namespace) -> int:
    from pipeline import schema
    from pipeline.catalog import connect

    if args.dir is None:
        if args.markdown:
            print(schema.markdown(), end="")
            return 0
        views = {name: [(c.name, str(c.type), f"{c.doc} [{c.unit}]" if c.unit else c.doc)
                        for c in cols] for name, cols in schema.dictionary().items()}
    else:
        from pipeline.bundle import study_folder

        root = study_folder(args.dir)
        if not (root / "study.duckdb").exists():
            raise ConfigError(f"{root}: no study here (no study.duckdb)")
        con = connect(root)
        try:
            rows = con.execute("SELECT table_name, column_name, data_type, coalesce(comment, '') "
                               "FROM duckdb_columns() WHERE NOT internal "
                               "ORDER BY table_name, column_index").fetchall()
        finally:
            con.close()
        views: dict[str, list] = {}
        for view, column, kind, note in rows:
            views.setdefault(view, []).append((column, kind, note))
    for view, cols in views.items():
        print(f"{view}: {schema.TABLE_DOCS.get(view, '')}")
        width = max(len(c[0]) for c in cols)
        for column, kind, note in cols:
            print(f"  {column:<{width}}  {kind:<8}  {note}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from pipeline.sweep import BUDGETS, READINGS, parse_budget, reading_configs, run_sweep
    from planner.world import check_id

    opts = _options(SweepOptions, args)
    readings = args.readings or list(READINGS)
    for name in readings:  # a reading names configs/<reading>.toml, never another path
        if problem := check_id(name):
            raise ConfigError(f"--readings: {problem}")
    budgets = [parse_budget(b) for b in args.budgets] if args.budgets else list(BUDGETS)
    path = run_sweep(Path(args.out), reading_configs(readings), budgets, opts.runs,
                     executor=args.executor, workers=opts.workers)
    print(f"sweep: {path}")
    return 0


def _index(args: argparse.Namespace) -> int:
    from pipeline.family import build_index

    path, ix = build_index(Path(args.dir))
    print(f"index: {path} ({len(ix.studies)} studies: {', '.join(s.name for s in ix.studies)})")
    return 0


def _report(args: argparse.Namespace) -> int:
    from pipeline.report import GIF_FRAMES, build_reports

    paths = [Path(d) for d in args.dir]
    if args.out and (len(paths) > 1 or not paths[0].is_file()):
        raise ConfigError("--out: only for one archive (a study folder's report goes in it)")
    for path in paths:  # every folder checked before any report is built
        if not path.exists():
            raise ConfigError(f"{path}: no such study folder; run `python -m pipeline run "
                              f"CONFIG --out {path}` first")
    roots = []
    for root in paths:
        if root.is_file():  # an archive: the report goes beside it, in a working copy
            from pipeline.bundle import SUFFIX, working_copy

            out = Path(args.out) if args.out else root.with_name(root.name.removesuffix(SUFFIX))
            root = working_copy(root, out)
        roots.append(root)
    # an empty folder, or one that holds no study, raises ConfigError
    for path, status in build_reports(roots, GIF_FRAMES if args.gif else 0):
        print(f"report: {path} and report.html ({status})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="python -m pipeline", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    m = sub.add_parser("mission", help="plan one mission and print a summary")
    m.add_argument("scenario", help="scenario id, e.g. s5")
    m.add_argument("algorithm", help="momvo, mssa, mogwo, mopso, nsga2, or a plugin "
                   "('package.module:function' or an entry point of quadmvo.optimizers)")
    m.add_argument("--run", type=int, default=0, help="run number (seeds are keyed by it)")
    m.add_argument("--config", default=DEFAULT_CONFIG, help="study config for the protocol")
    m.add_argument("--paper-literal", action="store_true",
                   help="fly with the pure cascade PID of Eq. 27-31 (no feed-forward)")
    m.add_argument("--waypoint-step", action="store_true",
                   help="step the position setpoint from waypoint to waypoint (ablation)")
    m.add_argument("--no-flight", action="store_true", help="plan only")
    m.add_argument("--force", action="store_true",
                   help="plan a mission larger than the stated bounds (pipeline/budget.py)")
    m.set_defaults(func=_mission)
    r = sub.add_parser("run", help="run every mission of a study config not yet complete")
    r.add_argument("config", nargs="+", help="study config, e.g. configs/paper.toml; several "
                   "run one after another in one Ray session")
    r.add_argument("--out", help="study folder (default results/<config name>; one config "
                   "only)")
    r.add_argument("--executor", choices=["ray", "serial"], default="ray")
    r.add_argument("--workers", type=int, default=2, help="local Ray CPUs (default 2)")
    r.add_argument("--ray-address", help="an existing Ray cluster, e.g. 10.0.0.5:6379")
    r.add_argument("--shared-store", action="store_true",
                   help="every node of --ray-address sees --out at the same path (NFS, a "
                        "parallel filesystem): workers write their own missions' files")
    r.add_argument("--redo", action="store_true",
                   help="recompute the missions DIR holds from other inputs (config, "
                        "scenarios or code); without it such a DIR is refused")
    r.add_argument("--force", action="store_true",
                   help="run a study larger than the stated bounds (pipeline/budget.py)")
    r.set_defaults(func=_run)
    q = sub.add_parser("sql", help="run one read-only SQL query over a study's views")
    q.add_argument("dir", help="study folder or archive")
    q.add_argument("query", help='e.g. "SELECT algorithm, avg(path_length_km) FROM missions '
                   'GROUP BY ALL ORDER BY ALL"')
    q.add_argument("--max-rows", type=int, default=200, help="rows printed (default 200)")
    q.add_argument("--timeout", type=float, help="seconds before the query is interrupted")
    q.set_defaults(func=_sql)
    v = sub.add_parser("verify", help="re-check a finished study from its files")
    v.add_argument("dir", help="study folder or archive (also checks the archive's members)")
    v.set_defaults(func=_verify)
    d = sub.add_parser("schema", help="print the data dictionary: every view's columns, types, "
                       "units and meanings")
    d.add_argument("dir", nargs="?", help="study folder or archive (default: the declared "
                   "tables)")
    d.add_argument("--markdown", action="store_true", help="as Markdown (declared tables only)")
    d.set_defaults(func=_schema)
    # the sweep's defaults are read when it runs: importing pipeline.sweep costs seconds
    # (pandas, matplotlib), which every other command would pay
    w = sub.add_parser("sweep", help="the budget sweep: readings x budgets, then the sweep's "
                       "report OUT/README.md")
    w.add_argument("--out", default="results/sweep")
    w.add_argument("--readings", nargs="+",
                   help="configs/<reading>.toml (default: paper closest)")
    w.add_argument("--budgets", nargs="+",
                   help="POPxITERATIONS each (default: 10x10 20x25 30x50 50x100 100x200)")
    w.add_argument("--runs", type=int, help="runs per cell (default: the config's)")
    w.add_argument("--executor", choices=["ray", "serial"], default="ray")
    w.add_argument("--workers", type=int, default=2)
    w.set_defaults(func=_sweep)
    x = sub.add_parser("index", help="write DIR/README.md, the index of the studies in DIR "
                       "(the reading family)")
    x.add_argument("dir", nargs="?", default="results", help="folder of studies (default "
                   "results)")
    x.set_defaults(func=_index)
    p = sub.add_parser("report", help="build DIR/report/ (report.md, report.html, tables, "
                       "figures)")
    p.add_argument("dir", nargs="+", help="study folder or archive; several are built two "
                   "at a time")
    p.add_argument("--gif", action="store_true",
                   help="also draw the animated GIF of a mission (most of the build time)")
    p.add_argument("--out", help="for an archive: the study folder the report is built in "
                   "(default: the archive's path without .zip)")
    p.set_defaults(func=_report)
    c = sub.add_parser("compare", help="new algorithms beside reference stores that ran the "
                       "same protocol: OUT/compare.md and compare.html")
    c.add_argument("mine", help="study folder or archive of the new algorithm(s)")
    c.add_argument("reference", nargs="+", help="reference study folders or archives")
    c.add_argument("--out", help="report folder (default MINE/compare, or beside an archive)")
    c.set_defaults(func=_compare)
    a = sub.add_parser("archive", help="pack a finished study into one file (DIR.zip) that "
                       "sql, verify, report and compare read as they read the folder")
    a.add_argument("dir", help="study folder")
    a.add_argument("--out", help="archive file (default DIR.zip)")
    a.set_defaults(func=_archive)
    from pipeline.scenarios_cli import register  # scenarios generate | show | list

    register(sub)
    return parser


def _interrupted(e: KeyboardInterrupt) -> int:
    from pipeline.signals import Interrupted

    signum = e.signum if isinstance(e, Interrupted) else 2
    name = {2: "SIGINT (Ctrl-C)", 15: "SIGTERM"}.get(signum, f"signal {signum}")
    s = getattr(e, "summary", None)
    held = (f": {s.skipped + s.done} of {s.total} missions complete, the manifest says which; "
            "run again to resume") if s is not None else ""
    print(f"interrupted by {name}{held}", file=sys.stderr)
    return 128 + signum


def main(argv: list[str] | None = None) -> int:
    """Every refusal and every environment failure is one line on stderr: ``error: ...`` and
    exit code 2; an interruption is one line and 128 + the signal; a failed mission is
    listed and the exit code is 1."""
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except (ConfigError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:
        return _interrupted(e)
    except OSError as e:  # a full or read-only disk, a file where a folder should be, ...
        where = f"{e.filename}: " if e.filename else ""
        print(f"error: {where}{e.strerror or e}", file=sys.stderr)
        return 2
    except Exception as e:
        from pipeline.signals import interrupt_of

        stopped = interrupt_of(e)  # a signal that landed inside DuckDB
        if stopped is None:
            raise
        return _interrupted(stopped)
