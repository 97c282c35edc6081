"""The penalty study: what the static penalty's mu does under both TOPSIS readings.

    .venv/bin/python benchmarks/sweep_penalty.py [--runs 3] [--mu 1e3 1e5 1e7 1e9] [--out DIR]

For each reading (Eq. 21's sum normalisation, min-max) and each mu, a study of the paper's
protocol (reference variants, 50 x 100, the least-violation step, all five scenarios and
algorithms) with ``--runs`` runs per cell is run with the ordinary pipeline (Ray, the store,
DuckDB), and one line per (reading, mu) says: the share of runs whose first-step archive holds a
feasible member, the share of steps whose archive held none, the mean path length over the
straight line, and the planned and flown collisions.  The stores are kept under ``--out``
(default: a temporary folder), so a rerun with the same folder only reports.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

from pipeline.catalog import query
from pipeline.config import load_config
from pipeline.runner import run_study

ROOT = Path(__file__).resolve().parent.parent
READINGS = {"sum (paper)": "sum", "min-max": "minmax"}

SUMMARY = """
WITH first AS (
    SELECT scenario, algorithm, run, max(front_feasible) > 0 AS feasible_front
    FROM steps WHERE step = 1 GROUP BY ALL
), all_steps AS (
    SELECT avg((NOT forced AND front_feasible = 0)::int) FILTER (NOT forced) AS no_feasible
    FROM steps
)
SELECT
    (SELECT avg(feasible_front::int) FROM first) AS feasible_first_front,
    (SELECT no_feasible FROM all_steps) AS steps_without_feasible,
    avg(path_length_km / straight_line_km - 1) AS pl_over_line,
    count(*) FILTER (planned_min_clearance_km < 0) AS planned_collisions,
    count(*) FILTER (collisions_flown > 0) AS flown_collisions,
    count(*) AS missions
FROM missions
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--mu", type=float, nargs="+", default=[1e3, 1e5, 1e7, 1e9])
    ap.add_argument("--out", help="keep the stores here (default: a temporary folder)")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    base = load_config(ROOT / "configs" / "paper.toml")
    with tempfile.TemporaryDirectory(prefix="sweep-penalty-") as tmp:
        root = Path(args.out or tmp)
        print(f"{'reading':<12} {'mu':>7}  {'feasible 1st front':>18}  {'steps w/o feasible':>18}"
              f"  {'PL over line':>12}  {'planned hits':>12}  {'flown hits':>10}")
        for label, normalization in READINGS.items():
            for mu in args.mu:
                tag = f"{mu:.0e}".replace("+", "")
                cfg = replace(base, name=f"penalty-{normalization}-{tag}", runs=args.runs,
                              world={**base.world, "penalty_mu": mu,
                                     "topsis_normalization": normalization})
                out = root / cfg.name
                run_study(cfg, out, workers=args.workers, stream=open(os.devnull, "w"))
                _, rows = query(out, SUMMARY)
                front, none, pl, planned, flown, n = rows[0]
                print(f"{label:<12} {mu:>7.0e}  {front:>18.0%}  {none:>18.1%}  {pl:>12.1%}  "
                      f"{planned:>8} / {n:<3} {flown:>6} / {n:<3}", flush=True)
    sys.stdout.flush()


if __name__ == "__main__":
    main()
