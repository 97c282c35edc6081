"""Wall time of the flight simulation: numba kernel, pure-Python fallback, one-off compile.

    python benchmarks/bench_flight.py [--repeat 3] [--python-window 60]

Prints wall seconds per 1000 s of simulated flight for the numba kernel (a planner-like
scenario-5 path, about 1350 s simulated, best of --repeat), for the same source run as plain
Python (QUADMVO_NO_JIT=1, a --python-window s window of the same path, scaled), and the numba
compile time (cold, into an empty temporary cache) and cached-load time.  Single thread: the
kernel is serial.  Target (docs/dynamics.md 4.8): <= 0.5 s per 1000 s with numba at dt = 5 ms.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

# the golden path of tests/test_dynamics_flight.py: start [0, 4, 0], goal [16, 15, 0] km
PATH_KM = json.loads((REPO / "tests" / "data" / "golden_path_km.json").read_text())[
    "waypoints_km"]

_CHILD = """
import json, sys, time
t0 = time.perf_counter()
import dynamics
t1 = time.perf_counter()
path, opts, repeat = json.loads(sys.argv[1])
walls = []
for _ in range(repeat):
    t2 = time.perf_counter()
    r = dynamics.fly(path, **opts)
    walls.append(time.perf_counter() - t2)
print(json.dumps({"jit": dynamics.JIT_ENABLED, "import_s": t1 - t0, "walls": walls,
                  "sim_s": r.metrics["flight_time_s"], "status": r.metrics["status"]}))
"""


def _child(opts: dict, repeat: int, env: dict[str, str]) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, json.dumps([PATH_KM, opts, repeat])],
        cwd=REPO, env={**os.environ, **env}, check=True, capture_output=True, text=True,
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--python-window", type=float, default=60.0, help="simulated s, pure Python")
    args = ap.parse_args()
    one_core = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}

    with tempfile.TemporaryDirectory() as cache:
        env = {**one_core, "NUMBA_CACHE_DIR": cache}
        cold = _child({"t_max_s": 1.0}, 2, env)  # first call compiles, second is the flight
        warm = _child({"t_max_s": 1.0}, 2, env)  # first call loads the cache
    compile_s = cold["walls"][0] - cold["walls"][1]
    load_s = warm["walls"][0] - warm["walls"][1]
    if not cold["jit"]:
        print("numba is not available or QUADMVO_NO_JIT is set: only the Python figure is real")
    print(f"numba compile (cold, empty cache): {compile_s:6.2f} s   "
          f"(import of dynamics {cold['import_s']:.2f} s)")
    print(f"numba cached load:                 {load_s:6.2f} s")

    env = {**one_core}
    for dt in (0.005, 0.01):
        r = _child({"dt_s": dt}, args.repeat + 1, env)  # the first run loads or compiles
        best = min(r["walls"][1:])
        per = best / r["sim_s"] * 1000
        print(f"numba  dt={dt * 1000:4.1f} ms: {per:7.3f} s per 1000 s simulated "
              f"({best:.3f} s for a {r['sim_s']:.0f} s mission, status {r['status']})")

    t0 = time.perf_counter()
    py = _child({"t_max_s": args.python_window}, 1, {**one_core, "QUADMVO_NO_JIT": "1"})
    assert not py["jit"]
    wall = py["walls"][0]
    total = time.perf_counter() - t0
    print(f"python dt= 5.0 ms: {wall / py['sim_s'] * 1000:7.2f} s per 1000 s simulated "
          f"({wall:.2f} s for a {py['sim_s']:.0f} s window; total {total:.1f} s)")


if __name__ == "__main__":
    main()
