"""What the plugin guard and the archives cost (docs/plugins.md sections 3 and 5).

    .venv/bin/python benchmarks/bench_plugins.py [--store results/smoke] [--repeat 5]

1. The guard: the (mu + lambda) ES of examples/plugins/mu_lambda.py on the waypoint problem of
   scenario 5's first step at 50 x 100, called directly with the bare objective and through
   ``planner.optimizers.minimize`` (the counted evaluator and the contract's checks); medians.
2. Archives of STORE (a finished study folder): pack, the first read (SHA-256, member checks,
   extraction, catalog) and a cached read, the full ``verify`` of the archive and of the
   folder, and the sizes.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

# examples/ is not an installed package: a plugin spec names it from the repository's root
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from examples.plugins.mu_lambda import optimize  # noqa: E402
from planner.optimizers import minimize  # noqa: E402
from planner.problem import first_step_problem  # noqa: E402
from planner.world import find_scenario  # noqa: E402


def _median(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def bench_guard(repeat: int) -> None:
    problem = first_step_problem(find_scenario("s5"))

    def objectives(U):  # the penalised objectives, what a plugin without the flag sees
        return problem(U)[0]

    def bare():
        optimize(objectives, problem.lower, problem.upper, pop_size=50, iterations=100,
                 rng=np.random.default_rng(0))

    def guarded():
        minimize("examples.plugins.mu_lambda:optimize", problem, problem.lower, problem.upper,
                 pop_size=50, iterations=100, rng=np.random.default_rng(0))

    guarded()  # imports, compiles
    b, g = _median(bare, repeat), _median(guarded, repeat)
    print(f"mu_lambda on s5 step 1 at 50 x 100: bare {1e3 * b:.1f} ms, through the plugin "
          f"guard {1e3 * g:.1f} ms ({100 * (g / b - 1):+.1f} %), median of {repeat}")


def bench_archive(store: Path) -> None:
    from pipeline import bundle as archive
    from pipeline.verify import verify

    with tempfile.TemporaryDirectory() as tmp:
        os.environ["QUADMVO_CACHE"] = str(Path(tmp) / "cache")
        t = time.perf_counter()
        packed = archive.pack(store, Path(tmp) / "store.zip")
        pack_s = time.perf_counter() - t
        t = time.perf_counter()
        archive.study_folder(packed.path)
        first_s = time.perf_counter() - t
        t = time.perf_counter()
        archive.study_folder(packed.path)
        cached_s = time.perf_counter() - t
        t = time.perf_counter()
        problems, _, _ = archive.verify_archive(packed.path)
        verify_zip_s = time.perf_counter() - t
        t = time.perf_counter()
        verify(store)
        verify_dir_s = time.perf_counter() - t
        tree = sum(p.stat().st_size for p in (store / "tables").rglob("*.parquet"))
        print(f"{store}: {packed.members} members, archive {packed.bytes / 1e6:.1f} MB "
              f"(run tables {tree / 1e6:.1f} MB); pack {pack_s:.2f} s, first read "
              f"{first_s:.2f} s, cached read {1e3 * cached_s:.0f} ms, verify archive "
              f"{verify_zip_s:.2f} s ({len(problems)} problems), verify folder "
              f"{verify_dir_s:.2f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--store", type=Path, default=Path("results/smoke"))
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    bench_guard(args.repeat)
    if (args.store / "manifest.json").exists():
        bench_archive(args.store)
    else:
        print(f"{args.store}: no study (run `make smoke` first); archives not measured")


if __name__ == "__main__":
    main()
