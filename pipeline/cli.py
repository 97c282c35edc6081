"""The command line: ``python -m pipeline COMMAND ...`` (docs/design.md section 3.1)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from planner.world import ConfigError

DEFAULT_CONFIG = "configs/paper.toml"


def _mission(args: argparse.Namespace) -> int:
    from pipeline.config import load_config
    from pipeline.tasks import MissionSpec, plan_for
    from planner.optimizers import REGISTRY

    cfg = load_config(args.config)
    if args.algorithm not in REGISTRY:
        raise ConfigError(f"algorithm: unknown id {args.algorithm!r} "
                          f"(known: {', '.join(REGISTRY)})")
    if args.run < 0:
        raise ConfigError(f"--run: must be >= 0, got {args.run}")
    scenario = cfg.scenario(args.scenario)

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
    from pipeline.runner import run_study

    cfg = load_config(args.config)
    if args.workers < 1:
        raise ConfigError(f"--workers: must be >= 1, got {args.workers}")
    out = Path(args.out) if args.out else Path("results") / cfg.name
    summary = run_study(cfg, out, executor=args.executor, workers=args.workers,
                        ray_address=args.ray_address)
    for label, error in summary.failed:
        print(f"FAILED {label}: {error}", file=sys.stderr)
    print(f"{summary.done} run, {summary.skipped} skipped, {len(summary.failed)} failed "
          f"of {summary.total} missions in {summary.wall_s:.1f} s; results in {out}/ "
          f"(content_sha256 {summary.content_sha256[:16]}...)")
    print(f"query: python -m pipeline sql {out} \"SELECT * FROM missions LIMIT 5\"")
    return 1 if summary.failed else 0


def _sql(args: argparse.Namespace) -> int:
    import duckdb

    from pipeline.catalog import format_table, query

    root = Path(args.dir)
    if not (root / "study.duckdb").exists():
        raise ConfigError(f"{root}: no study here (no study.duckdb); run `python -m pipeline "
                          "run CONFIG --out DIR` first")
    try:
        cols, rows = query(root, args.query)
    except duckdb.Error as e:
        first = str(e).strip().splitlines()[0]
        raise ConfigError(f"sql: {first}") from None
    print(format_table(cols, rows, args.max_rows))
    return 0


def _verify(args: argparse.Namespace) -> int:
    from pipeline.verify import verify

    problems = verify(Path(args.dir))
    for line in problems:
        print(line)
    if problems:
        print(f"verify: {len(problems)} problem(s) in {args.dir}; `python -m pipeline run` "
              "redoes the damaged missions", file=sys.stderr)
        return 1
    from pipeline.verify import outcomes

    for line in outcomes(Path(args.dir)):
        print(f"  {line}")
    print(f"verify: {args.dir} is sound (files, digests, clearances, content_sha256)")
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
        root = Path(args.dir)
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
    from pipeline.sweep import parse_budget, reading_configs, run_sweep

    budgets = [parse_budget(b) for b in args.budgets]
    if args.runs is not None and args.runs < 1:
        raise ConfigError(f"--runs: must be >= 1, got {args.runs}")
    path = run_sweep(Path(args.out), reading_configs(args.readings), budgets, args.runs,
                     executor=args.executor, workers=args.workers)
    print(f"sweep: {path}")
    return 0


def _index(args: argparse.Namespace) -> int:
    from pipeline.family import build_index

    path, ix = build_index(Path(args.dir))
    print(f"index: {path} ({len(ix.studies)} studies: {', '.join(s.name for s in ix.studies)})")
    return 0


def _report(args: argparse.Namespace) -> int:
    from pipeline.report import GIF_FRAMES, build_report

    # a missing or empty folder raises ConfigError
    built = build_report(Path(args.dir), gif_frames=GIF_FRAMES if args.gif else 0)
    print(f"report: {built.path} and {built.html.name} ({built.status})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m pipeline", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    m = sub.add_parser("mission", help="plan one mission and print a summary")
    m.add_argument("scenario", help="scenario id, e.g. s5")
    m.add_argument("algorithm", help="momvo, mssa, mogwo, mopso or nsga2")
    m.add_argument("--run", type=int, default=0, help="run number (seeds are keyed by it)")
    m.add_argument("--config", default=DEFAULT_CONFIG, help="study config for the protocol")
    m.add_argument("--paper-literal", action="store_true",
                   help="fly with the pure cascade PID of Eq. 27-31 (no feed-forward)")
    m.add_argument("--waypoint-step", action="store_true",
                   help="step the position setpoint from waypoint to waypoint (ablation)")
    m.add_argument("--no-flight", action="store_true", help="plan only")
    m.set_defaults(func=_mission)
    r = sub.add_parser("run", help="run every mission of a study config not yet complete")
    r.add_argument("config", help="study config, e.g. configs/paper.toml")
    r.add_argument("--out", help="study folder (default results/<config name>)")
    r.add_argument("--executor", choices=["ray", "serial"], default="ray")
    r.add_argument("--workers", type=int, default=2, help="local Ray CPUs (default 2)")
    r.add_argument("--ray-address", help="an existing Ray cluster, e.g. 10.0.0.5:6379")
    r.set_defaults(func=_run)
    q = sub.add_parser("sql", help="run one read-only SQL query over a study's views")
    q.add_argument("dir", help="study folder")
    q.add_argument("query", help='e.g. "SELECT algorithm, avg(path_length_km) FROM missions '
                   'GROUP BY ALL ORDER BY ALL"')
    q.add_argument("--max-rows", type=int, default=200)
    q.set_defaults(func=_sql)
    v = sub.add_parser("verify", help="re-check a finished study from its files")
    v.add_argument("dir", help="study folder")
    v.set_defaults(func=_verify)
    d = sub.add_parser("schema", help="print the data dictionary: every view's columns, types, "
                       "units and meanings")
    d.add_argument("dir", nargs="?", help="study folder (default: the declared tables)")
    d.add_argument("--markdown", action="store_true", help="as Markdown (declared tables only)")
    d.set_defaults(func=_schema)
    from pipeline.sweep import BUDGETS, READINGS

    w = sub.add_parser("sweep", help="the budget sweep: readings x budgets, then the sweep's "
                       "report OUT/README.md")
    w.add_argument("--out", default="results/sweep")
    w.add_argument("--readings", nargs="+", default=list(READINGS),
                   help="configs/<reading>.toml (default: paper closest)")
    w.add_argument("--budgets", nargs="+", default=[f"{n}x{t}" for n, t in BUDGETS],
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
    p.add_argument("dir", help="study folder")
    p.add_argument("--gif", action="store_true",
                   help="also draw the animated GIF of a mission (most of the build time)")
    p.set_defaults(func=_report)
    from pipeline.scenarios_cli import register  # scenarios generate | show | list

    register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ConfigError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
