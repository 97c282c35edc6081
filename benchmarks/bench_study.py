"""Wall time, missions per second and the 1 -> 2 worker speed-up of a whole study.

    .venv/bin/python benchmarks/bench_study.py            # configs/smoke.toml
    .venv/bin/python benchmarks/bench_study.py --paper    # configs/paper.toml (250 missions)

Each configuration runs from an empty folder with Ray on 1 and then 2 local workers (and, with
--serial, in-process too), warm (the kernels already cached), and the content hashes are
compared.  Each run's fixed cost (its wall time less the missions phase) is split into the wait
for Ray's start (what the checks before the fan-out did not cover) and the rest: the checks,
fingerprints, manifests, catalog and Ray's stop.  Targets on the 2-core machine (issue 27): the
paper study at most 10 s on 2 workers, the missions phase at least 1.9x faster on 2 workers than
on 1, no fixed cost of a study above 0.5 s besides Ray's start; smoke under 60 s (issue 15).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

from pipeline.config import load_config
from pipeline.runner import run_study

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--paper", action="store_true", help="the paper config instead of smoke")
    ap.add_argument("--serial", action="store_true", help="also time the serial executor")
    args = ap.parse_args()
    cfg = load_config(ROOT / "configs" / ("paper.toml" if args.paper else "smoke.toml"))
    n = len(cfg.scenarios) * len(cfg.algorithms) * cfg.runs
    runs = [("ray", 1), ("ray", 2)] + ([("serial", 1)] if args.serial else [])
    results = {}
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="bench-study-") as tmp:
        for executor, workers in runs:
            out = Path(tmp) / f"{executor}{workers}"
            t0 = time.perf_counter()
            summary = run_study(cfg, out, executor=executor, workers=workers,
                                stream=open(os.devnull, "w"))
            wall = time.perf_counter() - t0
            if summary.failed:
                sys.exit(f"{len(summary.failed)} missions failed: {summary.failed[0]}")
            ex = json.loads((out / "manifest.json").read_text())["execution"]
            results[(executor, workers)] = (wall, summary.content_sha256,
                                            summary.missions_wall_s,
                                            ex.get("ray_wait_wall_s", 0.0),
                                            ex.get("compile_wall_s", 0.0))
    print(f"study {cfg.name}: {n} missions, N={cfg.pop_size}, T={cfg.iterations}, with flights; "
          f"load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end")
    print(f"{'executor':<10}{'workers':>8}{'wall s':>9}{'missions/s':>12}{'missions s':>12}"
          f"{'Ray wait s':>12}{'fixed s':>9}  content_sha256")
    fixed = {}
    for (executor, workers), (wall, sha, busy, ray_wait, compile_s) in results.items():
        fixed[(executor, workers)] = wall - busy - ray_wait - compile_s
        print(f"{executor:<10}{workers:>8}{wall:>9.1f}{n / wall:>12.2f}{busy:>12.1f}"
              f"{ray_wait:>12.2f}{fixed[(executor, workers)]:>9.2f}  {sha[:16]}")
    speedup = results[("ray", 1)][0] / results[("ray", 2)][0]
    busy_speedup = results[("ray", 1)][2] / results[("ray", 2)][2]
    same = len({r[1] for r in results.values()}) == 1
    target = 10.0 if args.paper else 60.0
    wall2 = results[("ray", 2)][0]
    worst = max(fixed.values())
    print("'missions s' runs from the first submission to the last result; 'Ray wait s' is the "
          "part of Ray's start the checks before the fan-out did not cover; 'fixed s' the rest "
          "of the wall time (checks, fingerprints, manifests, catalog, Ray's stop)")
    print(f"issue 27: speed-up 1 -> 2 workers {busy_speedup:.2f}x missions ({speedup:.2f}x whole "
          f"run; target >= 1.9x: {_met(busy_speedup >= 1.9)}); 2-worker wall {wall2:.1f} s "
          f"(target <= {target:.0f} s: {_met(wall2 <= target)}); fixed cost besides Ray's start "
          f"at most {worst:.2f} s (target <= 0.5 s: {_met(worst <= 0.5)}); "
          f"hashes {'identical' if same else 'DIFFER'}")


def _met(ok: bool) -> str:
    return "met" if ok else "MISSED"


if __name__ == "__main__":
    main()
