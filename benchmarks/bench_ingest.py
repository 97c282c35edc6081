"""How many missions per second one driver absorbs, and how much memory it needs for it.

A synthetic study of N missions (two scenarios, one algorithm, N/2 runs) goes through the
driver's real path: fingerprints for every mission, the manifest, the bounded fan-out
(pipeline.fanout) on a local Ray instance, the bookkeeping (``_Study.land``), the final
manifest.  Each task replays one real tiny-budget mission with its flight cut to ten rows (no
planning, no flight), so what is measured is the pipeline, not the missions:

* ``shared``: workers write their own files (pipeline.worker), the driver only books digests;
* ``driver``: workers return the tables and the driver writes them, a batch per filesystem sync;
* ``driver-fsync``: the same without grouping, one fsync per file (the store before).

Printed per run: missions/s end to end, the driver's CPU seconds per mission and the rate that
implies (what one driver could absorb with enough workers), and its peak RSS.  Each run is its
own process, so the peaks do not mix.  The store goes to ``--dir`` (default /dev/shm, so the
workers' own fsyncs do not hide the driver; pass a disk folder to include them).

    python benchmarks/bench_ingest.py                  # 20,000 shared, 2,000 per driver mode
    python benchmarks/bench_ingest.py --one shared 2000
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow as pa

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from pipeline import fanout, store, worker  # noqa: E402
from pipeline.config import config_from_dict  # noqa: E402
from pipeline.environment import child_env  # noqa: E402
from pipeline.landing import Study as _Study  # noqa: E402
from pipeline.manifest import study_inputs, write_manifest  # noqa: E402
from pipeline.tasks import MissionSpec, mission_specs, run_mission  # noqa: E402


def synthetic(n: int):
    return config_from_dict({"name": "ingest", "seed": 1, "scenarios": ["s1", "s2"],
                             "algorithms": ["momvo"], "runs": n // 2, "pop_size": 4,
                             "iterations": 2}, "ingest")


def sample_tables(cfg) -> dict[str, pa.Table]:
    """One real tiny mission's tables, its flight cut to ten rows."""
    tables = run_mission(MissionSpec(cfg, cfg.scenario("s1"), "momvo", 0))
    tables["trajectories"] = tables["trajectories"].slice(0, 10)
    return tables


def _with_run(table: pa.Table, run: int) -> pa.Table:
    i = table.column_names.index("run")
    return table.set_column(i, "run", pa.array(np.full(len(table), run, np.int32)))


def replay(orders: list[worker.Order], tables: dict) -> list:
    """worker.execute_many with the sample standing in for each mission."""
    out = []
    for order in orders:
        try:
            out.append(worker.execute(order, lambda spec: {k: _with_run(t, spec.run)
                                                           for k, t in tables.items()}))
        except Exception as e:
            out.append(e)
    return out


def land_each(study: _Study, batch: list) -> list:
    """The driver's writes as the store did them before groups: one fsync per file."""
    failed = []
    for spec, result, error in batch:
        if error is not None:
            failed.append((spec.label, error))
            continue
        fp, inputs = study.stamp(spec)
        worker.write_files(study.root, spec.key, result.tables, fp, inputs, result.digests,
                           result.provenance, time.time())
        rel = store.relative_paths(spec.key)
        study.digests.update({rel[t]: d for t, d in result.digests.items()})
    return failed


class lambda_remote:  # noqa: N801 - stands where a Ray remote function stands
    """``remote`` with the sample's reference as its second argument."""

    def __init__(self, remote, ref):
        self.fn, self.ref = remote, ref

    def remote(self, orders):
        return self.fn.remote(orders, self.ref)


def cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def one(mode: str, n: int, folder: Path) -> dict:
    import ray

    cfg = synthetic(n)
    tables = sample_tables(cfg)
    root = Path(tempfile.mkdtemp(prefix="ingest-", dir=folder))
    try:
        t0, c0 = time.perf_counter(), cpu_s()
        specs = mission_specs(cfg)
        inputs = study_inputs(cfg, specs)
        study = _Study(root, inputs["stamps"], inputs["inputs_of"], inputs["code"]["source"])
        write_manifest(cfg, root, specs, study.digests, inputs)
        prep_s = time.perf_counter() - t0
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False,
                 object_store_memory=256 * 2**20)
        ref = ray.put(tables)
        remote = ray.remote(num_cpus=1, max_retries=3)(replay)
        workers_write = mode == "shared"
        land = land_each if mode == "driver-fsync" else study.land
        t1, c1 = time.perf_counter(), cpu_s()
        orders = ((s, study.order(s, "bench", workers_write)) for s in specs)
        failed = []
        for batch in fanout.stream(ray, lambda_remote(remote, ref), orders,
                                   fanout.in_flight_limit(ray), worker.duration):
            failed += land(study, [(s, v, None if e is None else repr(e)) for s, v, e in batch]) \
                if land is land_each else land([(s, v, None if e is None else repr(e))
                                                for s, v, e in batch])
        if failed:
            print("first failure:", failed[0], file=sys.stderr)
        fan_s, fan_cpu = time.perf_counter() - t1, cpu_s() - c1
        ray.shutdown()
        write_manifest(cfg, root, specs, study.digests, inputs)
        return {"mode": mode, "missions": n, "failed": len(failed), "prepare_s": prep_s,
                "fanout_s": fan_s, "driver_cpu_s": fan_cpu, "total_cpu_s": cpu_s() - c0,
                "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    finally:
        shutil.rmtree(root, ignore_errors=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--one", nargs=2, metavar=("MODE", "N"), help="one run, JSON out")
    ap.add_argument("--dir", default="/dev/shm" if os.path.isdir("/dev/shm") else None)
    args = ap.parse_args()
    folder = Path(args.dir or tempfile.gettempdir())
    if args.one:
        print(json.dumps(one(args.one[0], int(args.one[1]), folder)))
        return 0
    env = child_env()
    print("| mode | missions | end to end missions/s | driver CPU ms/mission | driver can absorb "
          "missions/s | fingerprints+manifest s | driver peak RSS MB | failed |")
    print("|---|---|---|---|---|---|---|---|")
    for mode, n in (("shared", 2000), ("shared", 20000), ("driver", 2000),
                    ("driver-fsync", 2000)):
        out = subprocess.run([sys.executable, __file__, "--one", mode, str(n), "--dir",
                              str(folder)], capture_output=True, text=True, env=env)
        if out.returncode:
            print(f"| {mode} | {n} | failed: {out.stderr.strip().splitlines()[-1]} |")
            continue
        r = json.loads(out.stdout.strip().splitlines()[-1])
        ms = 1000 * r["driver_cpu_s"] / n
        print(f"| {mode} | {n} | {n / r['fanout_s']:.0f} | {ms:.2f} | {1000 / ms:.0f} | "
              f"{r['prepare_s']:.1f} | {r['peak_rss_mb']:.0f} | {r['failed']} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
