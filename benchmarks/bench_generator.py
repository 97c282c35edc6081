"""Time to generate scenario candidates with their features, acceptance, and the tier sizes.

    .venv/bin/python benchmarks/bench_generator.py               # 1000 candidates of dyn3d
    .venv/bin/python benchmarks/bench_generator.py --candidates 3000

Target (issue 13): 1000 candidates with their features in <= 30 s on the 2-core machine.
Prints the wall time, candidates per second, why candidates were refused, how many accepted
candidates each tier rule admits, and the feature ranges of the admitted ones.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

from pipeline.suite_files import COLUMNS, fmt
from planner.suite import SUITES, generate_pool

TARGET_S = 30.0


def _span(head: str, values: list, spec: str) -> str:
    return f"{head} {fmt(min(values), spec)}..{fmt(max(values), spec)}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", default="dyn3d", choices=sorted(SUITES))
    ap.add_argument("--candidates", type=int, default=1000)
    args = ap.parse_args()
    spec = SUITES[args.suite]
    t0 = time.perf_counter()
    pool = generate_pool(spec, args.candidates)
    wall = time.perf_counter() - t0
    n = len(pool)
    print(f"suite {spec.name}: {n} candidates with features in {wall:.2f} s "
          f"({n / wall:.0f} per s, {1e3 * wall / n:.2f} ms each); target <= {TARGET_S:.0f} s "
          f"per 1000: {'met' if wall * 1000 / n <= TARGET_S else 'MISSED'}")
    reasons = Counter(c.reason or "accepted" for c in pool)
    print("outcome: " + ", ".join(f"{k} {v} ({100 * v / n:.1f} %)"
                                  for k, v in sorted(reasons.items())))
    accepted = [c for c in pool if c.accepted]
    print(f"{'tier':<8}{'admitted':>9}{'needed':>8}  ranges of the admitted candidates")
    for tier in spec.tiers:
        fs = [c.features for c in accepted if tier.admits(c.features)]
        ranges = "  ".join(_span(head, [getattr(f, key) for f in fs], s)
                           for head, key, s in COLUMNS[:6]) if fs else "-"
        print(f"{tier.name:<8}{len(fs):>9}{spec.per_tier:>8}  {ranges}")
    other = sum(not any(t.admits(c.features) for t in spec.tiers) for c in accepted)
    print(f"{'none':<8}{other:>9}{'':>8}  (accepted, in no tier: zero hits, or hits and "
          "blocked share in different tiers)")


if __name__ == "__main__":
    main()
