"""Wall time, missions per second and the 1 -> 2 worker speed-up of a whole study.

    .venv/bin/python benchmarks/bench_study.py            # configs/smoke.toml
    .venv/bin/python benchmarks/bench_study.py --paper    # configs/paper.toml (250 missions)

Each configuration runs from an empty folder with Ray on 1 and then 2 local workers (and, with
--serial, in-process too), warm (the kernels already cached), and the content hashes are
compared. Targets on the 2-core machine (issue 15): the paper study at most 20 s on 2 workers,
the missions phase at least 1.9x faster on 2 workers than on 1; smoke under 60 s.
"""

from __future__ import annotations

import argparse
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
    with tempfile.TemporaryDirectory(prefix="bench-study-") as tmp:
        for executor, workers in runs:
            out = Path(tmp) / f"{executor}{workers}"
            t0 = time.perf_counter()
            summary = run_study(cfg, out, executor=executor, workers=workers,
                                stream=open(os.devnull, "w"))
            wall = time.perf_counter() - t0
            if summary.failed:
                sys.exit(f"{len(summary.failed)} missions failed: {summary.failed[0]}")
            results[(executor, workers)] = (wall, summary.content_sha256,
                                            summary.missions_wall_s)
    print(f"study {cfg.name}: {n} missions, N={cfg.pop_size}, T={cfg.iterations}, with flights")
    print(f"{'executor':<10}{'workers':>8}{'wall s':>9}{'missions/s':>12}{'missions s':>12}"
          "  content_sha256")
    for (executor, workers), (wall, sha, busy) in results.items():
        print(f"{executor:<10}{workers:>8}{wall:>9.1f}{n / wall:>12.2f}{busy:>12.1f}  "
              f"{sha[:16]}")
    speedup = results[("ray", 1)][0] / results[("ray", 2)][0]
    busy_speedup = results[("ray", 1)][2] / results[("ray", 2)][2]
    same = len({r[1] for r in results.values()}) == 1
    target = 20.0 if args.paper else 60.0
    wall2 = results[("ray", 2)][0]
    print("'missions s' runs from the first submission to the last result, without the "
          "executor's start and stop")
    print(f"speed-up 1 -> 2 workers: {speedup:.2f}x whole run, {busy_speedup:.2f}x missions "
          f"(target >= 1.9x: {'met' if busy_speedup >= 1.9 else 'MISSED'}); "
          f"2-worker wall {wall2:.1f} s (target <= {target:.0f} s: "
          f"{'met' if wall2 <= target else 'MISSED'}); "
          f"hashes {'identical' if same else 'DIFFER'}")


if __name__ == "__main__":
    main()
