"""``python -m pipeline scenarios generate | show | list``: the generated suites (docs/suite.md).

* ``generate [--suite NAME] [--candidates N] [--seed S] [--out DIR]`` rebuilds a suite's folder
  from the generator; with the default arguments the bytes equal the committed files.
* ``show ID`` prints one scenario (any, the paper's included) and its difficulty features.
* ``list [SUITE]`` lists scenario ids with tier and features.

Bad input is one ``error: ...`` line and exit code 2 (pipeline/cli.py).
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

from configmodel import ConfigError
from pipeline import suite_files
from planner.difficulty import Features, features
from planner.suite import SUITES, generate_pool, select
from planner.world import (
    SCENARIO_DIR,
    VELOCITY_UNITS,
    Scenario,
    find_scenario,
    load_scenario,
    scenario_files,
)


def _integer(text: str | None, name: str, low: int, high: int, default: int) -> int:
    if text is None:
        return default
    try:
        value = int(text)
    except ValueError:
        raise ConfigError(f"{name}: expected an integer, got {text!r}") from None
    if not low <= value <= high:
        raise ConfigError(f"{name}: must be in [{low}, {high}], got {value}")
    return value


def _spec(name: str):
    if name not in SUITES:
        raise ConfigError(f"--suite: unknown suite {name!r} (known: {', '.join(SUITES)})")
    return SUITES[name]


def _generate(args: argparse.Namespace) -> int:
    spec = _spec(args.suite)
    n = _integer(args.candidates, "--candidates", 1, 1_000_000, spec.candidates)
    seed = _integer(args.seed, "--seed", 0, 2**63 - 1, spec.seed)
    home = suite_files.suite_dir(spec.name)
    if (n, seed) != (spec.candidates, spec.seed) and args.out is None:
        raise ConfigError(f"--seed/--candidates: another suite than the committed {spec.name}; "
                          "write it elsewhere with --out DIR")
    out = Path(args.out) if args.out else home
    _check_unique(out, spec.name)  # before the pool is generated
    t0 = time.perf_counter()
    pool = generate_pool(spec, n, seed, _progress if sys.stderr.isatty() else None)
    entries = select(pool, spec)
    accepted = sum(c.accepted for c in pool)
    # the solvability record of the folder (else the committed one) is kept for unchanged files
    source = out if (out / suite_files.CHECK_FILE).exists() else home
    checks = suite_files.read_checks(source / suite_files.CHECK_FILE)
    files = suite_files.render_suite(entries, spec, seed, n, accepted, checks)
    suite_files.write_folder(out, files, spec.name)
    tiers = ", ".join(f"{sum(e.tier == t.name for e in entries)} {t.name}" for t in spec.tiers)
    print(f"suite {spec.name}: {len(entries)} instances ({tiers}) from {n} candidates "
          f"({accepted} accepted), seed {seed}, in {time.perf_counter() - t0:.1f} s; "
          f"wrote {len(files)} files to {out}/")
    return 0


def _check_unique(out: Path, suite: str) -> None:
    """Refuse a suite folder under scenarios/ while another scenario file there has one of
    its ids, ``<suite>-...`` (a second copy of a suite, ``--out scenarios/<x>``): every later
    load would find the id twice and refuse every study.  A folder elsewhere is never read
    by a study and may hold any ids."""
    out, home = out.resolve(), SCENARIO_DIR.resolve()
    if out.parent != home and out != home:
        return
    clash = sorted((sid, p) for sid, p in scenario_files().items()
                   if sid.startswith(f"{suite}-") and p.resolve().parent != out)
    if clash:
        raise ConfigError(f"--out {out}: the suite's ids ({suite}-...) are also in "
                          f"{clash[0][1].parent} ({len(clash)} files, first {clash[0][1].name});"
                          f" scenario ids must be unique under {SCENARIO_DIR}, so write this "
                          "suite outside it")


def _progress(done: int, total: int) -> None:
    print(f"\rgenerated {done}/{total} candidates", end="\n" if done == total else "",
          file=sys.stderr, flush=True)


def tier_of(sc_id: str, path: Path) -> str:
    """The tier in a suite id ``<suite>-<tier>-NN``; "-" for a scenario outside a suite."""
    if path.parent == SCENARIO_DIR:
        return "-"
    m = re.fullmatch(rf"{re.escape(path.parent.name)}-(\w+)-\d+", sc_id)
    return m.group(1) if m else "-"


def _show(args: argparse.Namespace) -> int:
    sc = find_scenario(args.id)
    path = Path(sc.source)
    f = features(sc)
    unit = sc.world.velocity_unit
    scale = 1.0 / VELOCITY_UNITS[unit]
    print(f"scenario {sc.id}  ({path.relative_to(SCENARIO_DIR.parent)}, tier "
          f"{tier_of(sc.id, path)})")
    print(f"  start_km  {_vec(sc.start_km)}")
    print(f"  goal_km   {_vec(sc.goal_km)}   (straight line {sc.straight_line_km():.3f} km)")
    w = sc.world
    print(f"  world     R = {w.radius_km} km, margin {w.margin_km} km, cruise "
          f"{w.cruise_speed_mps} m/s, n = {w.n_waypoints}, box y +-{w.box_margin_km} km, "
          f"z {list(w.z_range_km)} km")
    print(f"  obstacles {sc.n_obstacles} (centre at t = 0 in km; velocity and acceleration in "
          f"{unit}, {unit} per s)")
    for j in range(sc.n_obstacles):
        print(f"    {j:>2}  centre {_vec(sc.center_km[j])}  v {_vec(sc.velocity_kmps[j] * scale)}"
              f"  a {_vec(sc.accel_kmps2[j] * scale)}  R {sc.radius_km[j]}")
    print("  features (straight line at cruise speed; docs/suite.md section 3)")
    _print_features(f)
    return 0


def _vec(v) -> str:
    return "[" + ", ".join(f"{x:9.4f}" for x in v) + "]"


def _print_features(f: Features) -> None:
    d = f.as_dict()
    width = max(len(k) for k in d)
    for k, v in d.items():
        print(f"    {k:<{width}}  {suite_files.fmt(v, 'd' if isinstance(v, int) else '.4f')}")


def _list(args: argparse.Namespace) -> int:
    files = scenario_files()
    if args.suite:
        suites = sorted({p.parent.name for p in files.values() if p.parent != SCENARIO_DIR})
        if args.suite not in suites:
            raise ConfigError(f"{args.suite}: unknown suite (known: {', '.join(suites)}; "
                              "`scenarios list` without a suite lists every scenario)")
        files = {k: p for k, p in files.items()
                 if p.parent.name == args.suite and p.parent != SCENARIO_DIR}
    rows = []
    for sid, path in files.items():
        sc: Scenario = load_scenario(path)
        f = features(sc).as_dict()
        rows.append([sid, tier_of(sid, path)] + [suite_files.fmt(f[key], spec)
                                                 for _, key, spec in suite_files.COLUMNS])
    header = ["id", "tier"] + [c[0] for c in suite_files.COLUMNS]
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    for r in [header, *rows]:
        print("  ".join(c.ljust(w) if i < 2 else c.rjust(w)
                        for i, (c, w) in enumerate(zip(r, widths, strict=True))).rstrip())
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``scenarios`` and its three commands to the top-level parser's subcommands."""
    s = sub.add_parser("scenarios", help="generated benchmark suites: generate, show, list")
    cmds = s.add_subparsers(dest="scenarios_command", required=True)
    g = cmds.add_parser("generate", help="regenerate a suite's files (bit for bit by default)")
    g.add_argument("--suite", default="dyn3d", help=f"suite name (known: {', '.join(SUITES)})")
    g.add_argument("--candidates", help="candidates to generate (default: the suite's)")
    g.add_argument("--seed", help="generator seed (default: the suite's)")
    g.add_argument("--out", help="folder to write (default scenarios/<suite>/)")
    g.set_defaults(func=_generate)
    h = cmds.add_parser("show", help="print a scenario and its difficulty features")
    h.add_argument("id", help="scenario id, e.g. dyn3d-easy-01 or s5")
    h.set_defaults(func=_show)
    ls = cmds.add_parser("list", help="list scenario ids with tier and features")
    ls.add_argument("suite", nargs="?", help="a suite folder, e.g. dyn3d (default: all)")
    ls.set_defaults(func=_list)
