"""The flight: CPU time per paper mission, the step-size study, compile and plain-Python times.

    python benchmarks/bench_flight.py [--store results/paper] [--repeat 3] [--no-study]

1. **Per paper mission**: ten paper missions (run 0 of ten scenario x algorithm pairs, their
   waypoints and planned schedule read from the ``steps`` of a paper store given by
   ``--store``, else planned here, which gives the same plans) and the golden path of the
   tests, flown with the default options: median CPU ms (``process_time``) and wall ms per
   mission, best of ``--repeat``.  Targets: <= 40 ms CPU per paper mission (median, issue
   15) and <= 12 ms (issue 27), each printed met or MISSED.
2. **Step-size study** (docs/dynamics.md 3.5): the same eleven paths flown with each integrator
   and step against classic RK4 at dt = 1 ms, for the default controller and the pure cascade
   PID (``paper_literal``): the largest differences over the paths in tracking RMS (3-D, m),
   flown clearance (m), arrival (s) and the RMS and largest distance between the two flown
   trajectories at the 10 Hz log rows.  The criteria: within 0.05 m RMS, 1 m of clearance and
   0.1 s of arrival.
3. numba's compile time (cold, into an empty cache) and cached load; the plain-Python engine
   (``QUADMVO_NO_JIT=1``) on a --python-window s window, scaled.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pipeline.environment import child_env
from pipeline.warm import fresh_cache

REPO = Path(__file__).resolve().parents[1]
TARGET_MS = 40.0  # issue 15
TARGET_27_MS = 12.0  # issue 27: a cheaper flight at the same accuracy (the study's bounds)
# run 0 of these (scenario, algorithm) pairs of configs/paper.toml: every scenario and
# algorithm twice
MISSIONS = [("s1", "momvo"), ("s1", "mssa"), ("s2", "mogwo"), ("s2", "mopso"), ("s3", "nsga2"),
            ("s3", "momvo"), ("s4", "mssa"), ("s4", "mogwo"), ("s5", "mopso"), ("s5", "nsga2")]
REFERENCE = {"integrator": "rk4", "dt_s": 0.001}
CANDIDATES = [("rk4", 0.0025), ("rk4", 0.005), ("rk4", 0.01), ("rk4", 0.0125), ("rk4", 0.02),
              ("rk2", 0.005), ("rk2", 0.01), ("rk2", 0.0125), ("rk2", 0.02),
              ("euler", 0.005), ("euler", 0.01)]
CRITERIA = {"rms": 0.05, "clearance": 1.0, "arrival": 0.1, "traj": 0.05}
# the golden path of tests/test_dynamics_flight.py: start [0, 4, 0], goal [16, 15, 0] km
GOLDEN_KM = json.loads((REPO / "tests" / "data" / "golden_path_km.json").read_text())[
    "waypoints_km"]


def paper_flights(store: str | None) -> list[tuple[str, np.ndarray, dict | None, dict]]:
    """(name, waypoints_km, obstacles, fly options) of the golden path and the ten missions."""
    from pipeline.config import load_config
    from pipeline.tasks import mission_specs, plan_for

    cfg = load_config(REPO / "configs" / "paper.toml")
    specs = {(s.scenario.id, s.algorithm): s for s in mission_specs(cfg) if s.run == 0}
    flights = [("golden", np.array(GOLDEN_KM), None, {})]
    for key in MISSIONS:
        spec = specs[key]
        sc = spec.scenario
        if store:
            import pyarrow.parquet as pq

            steps = pq.read_table(Path(store) / "tables" / "steps" / f"scenario={key[0]}"
                                  / f"algorithm={key[1]}" / "run=000.parquet").to_pandas()
            waypoints = np.vstack([sc.start_km, steps[["x_km", "y_km", "z_km"]].to_numpy()])
            times = np.concatenate([[0.0], steps["t_s"].to_numpy()])
            # steps.hold_s is the hover before each leg, at the waypoint it leaves
            holds = np.concatenate([steps["hold_s"].to_numpy()[:-1], [0.0, 0.0]])
        else:
            plan = plan_for(spec)
            waypoints, times, holds = plan.waypoints_km, plan.times_s, plan.holds_s
        options = {**cfg.flight_options(sc), "schedule_s": times, "hold_s": holds}
        flights.append((f"{key[0]}/{key[1]}", waypoints, sc.obstacles(), options))
    return flights


def fly_all(flights, **options) -> list[dict]:
    """Fly every path; per flight the compared quantities and the CPU and wall seconds."""
    import dynamics

    out = []
    for _, waypoints, obstacles, base in flights:
        c0, w0 = time.process_time(), time.perf_counter()
        r = dynamics.fly(waypoints, obstacles, **base, **options)
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        m = r.metrics
        out.append({
            "rms": float(np.sqrt(m["rms_x_m"] ** 2 + m["rms_y_m"] ** 2 + m["rms_z_m"] ** 2)),
            "clearance": m["flown_min_clearance_km"] * 1e3,
            "arrival": m["flight_time_s"],
            "xyz": np.column_stack([r.log["x_m"], r.log["y_m"], r.log["z_m"]]),
            "status": m["status"], "cpu": cpu, "wall": wall})
    return out


def compare(runs: list[dict], reference: list[dict]) -> dict[str, float]:
    """The largest difference over the paths of each compared quantity."""
    worst = {"rms": 0.0, "clearance": 0.0, "arrival": 0.0, "traj": 0.0, "traj_max": 0.0}
    for r, ref in zip(runs, reference, strict=True):
        worst["rms"] = max(worst["rms"], abs(r["rms"] - ref["rms"]))
        if np.isfinite(ref["clearance"]):
            worst["clearance"] = max(worst["clearance"], abs(r["clearance"] - ref["clearance"]))
        worst["arrival"] = max(worst["arrival"], abs(r["arrival"] - ref["arrival"]))
        n = min(len(r["xyz"]), len(ref["xyz"])) - 1  # the 10 Hz rows before the final state
        d = np.linalg.norm(r["xyz"][:n] - ref["xyz"][:n], axis=1)
        worst["traj"] = max(worst["traj"], float(np.sqrt(np.mean(d**2))))
        worst["traj_max"] = max(worst["traj_max"], float(d.max()))
    return worst


def bench_missions(flights, repeat: int) -> None:
    import dynamics

    fly_all(flights[:1], t_max_s=1.0)  # load the kernel
    runs = [fly_all(flights) for _ in range(repeat)]
    cpu = [min(r[i]["cpu"] for r in runs) for i in range(len(flights))]
    wall = [min(r[i]["wall"] for r in runs) for i in range(len(flights))]
    sim_s = [r["arrival"] for r in runs[0]]
    options = dynamics.SimConfig()
    print(f"flight per paper mission: default options (dt = {options.dt_s * 1e3:g} ms, "
          f"{options.integrator}), best of {repeat}, CPU and wall ms; load average "
          f"{os.getloadavg()[0]:.1f}")
    print(f"{'path':<12}{'flown s':>9}{'CPU ms':>9}{'wall ms':>9}")
    for (name, *_), s, c, w in zip(flights, sim_s, cpu, wall, strict=True):
        print(f"{name:<12}{s:>9.1f}{1e3 * c:>9.1f}{1e3 * w:>9.1f}")
    median = 1e3 * statistics.median(cpu[1:])
    per_ks = 1e3 * sum(cpu[1:]) / sum(sim_s[1:])
    print(f"median of the ten missions: {median:.1f} ms CPU ({per_ks:.3f} s per 1000 s flown)"
          f", wall {1e3 * statistics.median(wall[1:]):.1f} ms; target <= {TARGET_MS:.0f} ms: "
          + ("met" if median <= TARGET_MS else "MISSED"))
    print(f"issue 27 target: flight <= {TARGET_27_MS:.0f} ms CPU per paper mission (median): "
          f"{median:.1f} ms, " + ("met" if median <= TARGET_27_MS else "MISSED"))


def bench_study(flights) -> None:
    print("\nstep-size study: the eleven paths against RK4 at dt = 1 ms; the largest "
          "difference over the paths (criteria: tracking RMS and trajectory RMS 0.05 m, "
          "clearance 1 m, arrival 0.1 s)")
    for label, extra in (("default controller", {}), ("paper_literal (pure cascade PID)",
                                                       {"paper_literal": True})):
        reference = fly_all(flights, **REFERENCE, **extra)
        print(f"\n{label}: reference CPU {1e3 * statistics.median(r['cpu'] for r in reference):.0f}"
              " ms per mission (median)")
        print(f"{'scheme':<7}{'dt ms':>6}{'track RMS':>10}{'clear m':>9}{'arrive s':>9}"
              f"{'traj RMS':>9}{'traj max':>9}{'CPU ms':>8}  within")
        for scheme, dt in CANDIDATES:
            runs = fly_all(flights, integrator=scheme, dt_s=dt, **extra)
            w = compare(runs, reference)
            ok = all(w[k] <= v for k, v in CRITERIA.items()) and all(
                r["status"] == "done" for r in runs)
            print(f"{scheme:<7}{dt * 1e3:>6.1f}{w['rms']:>10.4f}{w['clearance']:>9.4f}"
                  f"{w['arrival']:>9.3f}{w['traj']:>9.4f}{w['traj_max']:>9.4f}"
                  f"{1e3 * statistics.median(r['cpu'] for r in runs):>8.1f}  "
                  + ("yes" if ok else "no"))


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
        [sys.executable, "-c", _CHILD, json.dumps([GOLDEN_KM, opts, repeat])],
        cwd=REPO, env=child_env(env), check=True, capture_output=True, text=True,
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_engines(python_window: float) -> None:
    one_core = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    with tempfile.TemporaryDirectory() as cache:
        env = {**one_core, "NUMBA_CACHE_DIR": cache}
        cold = _child({"t_max_s": 1.0}, 2, env)  # first call compiles, second is the flight
        warm = _child({"t_max_s": 1.0}, 2, env)  # first call loads the cache
    print(f"\nnumba compile (cold, empty cache): {cold['walls'][0] - cold['walls'][1]:6.2f} s "
          f"wall (import of dynamics {cold['import_s']:.2f} s); cached load "
          f"{warm['walls'][0] - warm['walls'][1]:.2f} s")
    py = _child({"t_max_s": python_window}, 1, {**one_core, "QUADMVO_NO_JIT": "1"})
    assert not py["jit"]
    wall = py["walls"][0]
    print(f"plain Python: {wall / py['sim_s'] * 1000:.2f} s wall per 1000 s flown "
          f"({wall:.2f} s for a {py['sim_s']:.0f} s window of the golden path)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--store", help="a paper store to read the missions' plans from")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-study", action="store_true", help="skip the step-size study")
    ap.add_argument("--python-window", type=float, default=60.0, help="simulated s, pure Python")
    args = ap.parse_args()
    fresh_cache()  # never time stale kernels (pipeline.warm)
    flights = paper_flights(args.store)
    bench_missions(flights, args.repeat)
    if not args.no_study:
        bench_study(flights)
    bench_engines(args.python_window)


if __name__ == "__main__":
    main()
