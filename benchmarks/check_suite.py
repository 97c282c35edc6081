"""Check that every instance of a generated suite is solvable, and record it in the suite.

    .venv/bin/python benchmarks/check_suite.py                    # dyn3d, MOMVO then NSGA-II
    .venv/bin/python benchmarks/check_suite.py --executor ray --workers 2

Each instance is planned and flown once through the normal pipeline (``pipeline.runner.run_study``
on an in-memory study config) at a high budget (default N = 100, T = 200, reference variant),
with ``world.fallback = ["wait", "resolve"]`` when the world model has that field.  An instance
is solvable when a run reached the goal with no flown collision; the instances the first
algorithm fails are tried again with the next one (default MOMVO, then NSGA-II).  The result is
written to ``scenarios/<suite>/solvability.csv`` (keyed by each file's SHA-256) and the suite's
README is re-rendered with its "solvable" column; the scenario files themselves do not change.
An unsolvable instance is replaced by adding its candidate to the suite's ``excluded`` in
planner/suite.py and regenerating (docs/suite.md section 5).

The studies are ordinary stores under ``results/check-<suite>-<algorithm>/`` (resumable).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

from pipeline import suite_files
from pipeline.catalog import query
from pipeline.config import config_from_dict
from pipeline.runner import run_study
from planner.suite import SUITES, generate_pool, select
from planner.world import World, scenario_files

ROOT = Path(__file__).resolve().parent.parent


def world_overrides() -> tuple[dict, str]:
    """The fallback to check with: wait, then resolve, where the world model offers it."""
    if "fallback" in {f.name for f in dataclasses.fields(World)}:
        return {"fallback": ["wait", "resolve"]}, "wait"
    return {}, "least-violation"


def run(suite: str, files: dict[str, Path], algorithm: str, args: argparse.Namespace,
        world: dict) -> dict[str, dict]:
    ids = sorted(files)
    cfg = config_from_dict({
        "name": f"check-{suite}-{algorithm}", "seed": 20260113, "scenarios": ids,
        "algorithms": [algorithm], "runs": 1, "pop_size": args.pop, "iterations": args.iters,
        "variant": "reference", "world": world}, "check_suite")
    # A store is keyed by ids, not by content: name it by the files' digests, so a replaced
    # instance (same id, new content) is planned again instead of read from an old store.
    content = suite_files.sha256("".join(f"{k}\0{digest(files[k])}\n" for k in ids))[:12]
    out = ROOT / "results" / f"check-{suite}-{algorithm}-{args.pop}x{args.iters}-{content}"
    summary = run_study(cfg, out, executor=args.executor, workers=args.workers)
    if summary.failed:
        print(f"{len(summary.failed)} missions raised, e.g. {summary.failed[0]}", file=sys.stderr)
    cols, rows = query(out, "SELECT scenario, reached_goal, collisions_flown, "
                       "flown_min_clearance_km, path_length_km / straight_line_km "
                       "FROM missions ORDER BY scenario")
    return {r[0]: dict(zip(cols, r, strict=True)) | {"ratio": r[4]} for r in rows}


def digest(path: Path) -> str:
    return suite_files.sha256(path.read_text(encoding="utf-8"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", default="dyn3d", choices=sorted(SUITES))
    ap.add_argument("--algorithms", default="momvo,nsga2",
                    help="tried in order on the instances still unsolved")
    ap.add_argument("--pop", type=int, default=100)
    ap.add_argument("--iters", type=int, default=200)
    ap.add_argument("--executor", choices=["serial", "ray"], default="serial")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--ids", help="comma-separated instances to check (default: all); the "
                    "record of the others is kept")
    ap.add_argument("--no-write", action="store_true", help="print only; leave the suite as is")
    args = ap.parse_args()
    spec = SUITES[args.suite]
    folder = suite_files.suite_dir(spec.name)
    files = {k: p for k, p in scenario_files().items() if p.parent == folder}
    world, fallback = world_overrides()
    budget = f"{args.pop} x {args.iters}"
    t0 = time.perf_counter()
    todo = sorted(args.ids.split(",")) if args.ids else sorted(files)
    unknown = [sid for sid in todo if sid not in files]
    if unknown:
        sys.exit(f"--ids: {unknown[0]!r} is not an instance of {spec.name}")
    checks = {} if not args.ids else {
        k: r for k, r in suite_files.read_checks(folder / suite_files.CHECK_FILE).items()
        if k not in todo}
    for algorithm in args.algorithms.split(","):
        if not todo:
            break
        print(f"{algorithm}: {len(todo)} instances at {budget}, {fallback} fallback",
              file=sys.stderr)
        results = run(spec.name, {sid: files[sid] for sid in todo}, algorithm, args, world)
        for sid in todo:
            r = results.get(sid)
            if r is None:
                continue
            ok = bool(r["reached_goal"]) and int(r["collisions_flown"]) == 0
            checks[sid] = suite_files.CheckRow(
                sid, digest(files[sid]), budget,
                fallback, algorithm, bool(r["reached_goal"]), int(r["collisions_flown"]),
                round(float(r["flown_min_clearance_km"]), 4), ok)  # as the record stores it
            print(f"{sid:<18} {algorithm:<6} reached {'yes' if r['reached_goal'] else 'no ':<3}  "
                  f"collisions {int(r['collisions_flown'])}  flown clearance "
                  f"{float(r['flown_min_clearance_km']):7.3f} km  path/line {r['ratio']:.3f}")
        todo = [sid for sid in todo if not (sid in checks and checks[sid].solvable)]
    checked = len(args.ids.split(",")) if args.ids else len(files)
    print(f"{checked - len(todo)} of {checked} solvable at {budget} ({fallback} fallback) "
          f"in {time.perf_counter() - t0:.0f} s" + (f"; NOT: {', '.join(todo)}" if todo else ""))
    if todo:
        cands = {e.id: e.candidate.index for e in select(generate_pool(spec), spec)}
        print(f"to replace them, add to SUITES[{spec.name!r}].excluded: "
              + ", ".join(str(cands[s]) for s in todo if s in cands))
    if args.no_write:
        return
    pool = generate_pool(spec)
    entries = select(pool, spec)
    rendered = suite_files.render_suite(entries, spec, spec.seed, spec.candidates,
                                        sum(c.accepted for c in pool), checks)
    if any(rendered.get(f"{sid}.toml") != p.read_text(encoding="utf-8")
           for sid, p in files.items()):
        sys.exit("the committed suite differs from the generator's; regenerate it first")
    suite_files.write_folder(folder, rendered, spec.name)
    print(f"wrote {folder / suite_files.CHECK_FILE} and the README's solvable column")


if __name__ == "__main__":
    main()
