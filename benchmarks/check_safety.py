"""Safe and faithful planning, measured: collisions, clearance kept in flight, schedule lag,
first-step fronts, steps without a feasible member, and what the fallbacks cost.

    .venv/bin/python benchmarks/check_safety.py [--out DIR] [--skip-paper] [--skip-clean]

Runs (or reuses, under ``--out``, default ``results/safety``) four studies with the ordinary
pipeline and prints one block each:

* ``paper``: configs/paper.toml (least-violation steps, the paper's protocol);
* ``clean``: configs/clean.toml (constraint-domination archives, wait then resolve);
* ``smoke-wait`` and ``smoke-least-violation``: 20 x 20 budgets on all five scenarios, five
  algorithms, 10 runs, with ``fallback = ["wait"]`` and with ``["least_violation"]``.

The targets it prints beside each figure: no planned and no flown collision; flown clearance at
least the planned one minus 5 m; waypoint lag at most 2 s; first-step fronts feasible in at
least 9 of 10 runs per algorithm and scenario (clean); steps without a feasible member after
the fallbacks at most 1 % (clean); evaluations at most 10 % above the no-fallback budget.
"""

from __future__ import annotations

import argparse
import os
from dataclasses import replace
from pathlib import Path

from pipeline.catalog import query
from pipeline.config import load_config
from pipeline.runner import run_study

ROOT = Path(__file__).resolve().parent.parent

MISSIONS = """
SELECT count(*) AS missions,
       count(*) FILTER (planned_min_clearance_km < 0) AS planned_hits,
       count(*) FILTER (collisions_flown > 0) AS flown_hits,
       count(*) FILTER (status = 'collision') AS status_collision,
       count(*) FILTER (success) AS successes,
       min(1e3 * (flown_min_clearance_km - planned_min_clearance_km)) AS worst_clearance_loss_m,
       max(schedule_lag_max_s) AS lag_max_s,
       quantile_cont(schedule_lag_max_s, 0.5) AS lag_median_s,
       max(goal_lag_s) AS goal_lag_max_s
FROM missions
"""
STEPS = """
SELECT avg((fallback <> 'none')::int) FILTER (NOT forced) AS before_fallback,
       avg((NOT feasible)::int) FILTER (NOT forced) AS after_fallback,
       count(*) FILTER (fallback = 'wait') AS waits,
       count(*) FILTER (fallback = 'resolve') AS resolves,
       sum(hold_s) AS hold_total_s
FROM steps
"""
FRONTS = """
SELECT scenario, algorithm, count(*) AS runs, count(*) FILTER (front_feasible > 0) AS feasible
FROM steps WHERE step = 1 GROUP BY ALL ORDER BY ALL
"""
COST = "SELECT sum(fallback_evals) / sum(n_evals - fallback_evals) FROM steps WHERE NOT forced"


def _one(root: Path, sql: str) -> dict:
    cols, rows = query(root, sql)
    return dict(zip(cols, rows[0], strict=True))


def report(name: str, root: Path, wants_clean: bool) -> None:
    m, s = _one(root, MISSIONS), _one(root, STEPS)
    _, fronts = query(root, FRONTS)
    _, ((extra,),) = query(root, COST)
    print(f"\n== {name} ({m['missions']} missions) ==")
    print(f"planned collisions            {m['planned_hits']:>8}    (target 0)")
    print(f"flown collisions              {m['flown_hits']:>8}    (target 0; status 'collision' "
          f"{m['status_collision']}, successes {m['successes']})")
    print(f"worst flown - planned clear.  {m['worst_clearance_loss_m']:>8.1f} m  (target >= -5)")
    print(f"waypoint lag, max / median    {m['lag_max_s']:>8.2f} / {m['lag_median_s']:.2f} s "
          f"(target <= 2; goal lag max {m['goal_lag_max_s']:.1f} s, the final stop)")
    print(f"steps without feasible member {s['before_fallback']:>8.1%} before fallbacks, "
          f"{s['after_fallback']:.1%} after" + ("  (target <= 1 %)" if wants_clean else ""))
    print(f"fallbacks used                {s['waits']:>8} waits, {s['resolves']} re-solves, "
          f"{s['hold_total_s']:.0f} s of hover")
    print(f"evaluations of the fallbacks  {extra:>8.1%}    of the first solves' (target <= 10 %)")
    short = [(sc, alg, ok, n) for sc, alg, n, ok in fronts if ok < 0.9 * n]
    print("feasible first-step fronts    " + ("every algorithm and scenario >= 90 %" if not short
                                             else ", ".join(f"{sc}/{alg} {ok}/{n}"
                                                            for sc, alg, ok, n in short)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "results" / "safety"))
    ap.add_argument("--skip-paper", action="store_true")
    ap.add_argument("--skip-clean", action="store_true")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    smoke = load_config(ROOT / "configs" / "smoke.toml")
    smoke = replace(smoke, scenarios=("s1", "s2", "s3", "s4", "s5"), runs=10)
    studies = []
    if not args.skip_paper:
        studies.append(("paper", load_config(ROOT / "configs" / "paper.toml"), False))
    if not args.skip_clean:
        studies.append(("clean", load_config(ROOT / "configs" / "clean.toml"), True))
    for fallback in (["wait"], ["least_violation"]):
        name = f"smoke-{fallback[0].replace('_', '-')}"
        studies.append((name, replace(smoke, name=name, world={**smoke.world,
                                                               "fallback": fallback}), False))
    for name, cfg, wants_clean in studies:
        out = Path(args.out) / name
        run_study(cfg, out, workers=args.workers, stream=open(os.devnull, "w"))
        report(name, out, wants_clean)


if __name__ == "__main__":
    main()
