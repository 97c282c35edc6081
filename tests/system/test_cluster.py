"""A real multi-node Ray cluster on loopback that loses a node mid-study and loses nothing.

A head without CPUs and two worker nodes of one CPU each (Ray's own ``cluster_utils.Cluster``:
separate raylet processes, each with its own object store and workers), all on 127.0.0.1.  The
study runs against it with ``ray_address`` and a shared store (every node sees the folder).  As
soon as the first mission has landed, every process of the node that ran it is SIGKILLed while
the other missions are in flight (usually one of them on that node: Ray then runs it again on
the surviving node, attempt 1 in the provenance table).  The study must
complete with no failed mission and the serial run's ``content_sha256``, and the provenance
table must show missions from both nodes.
"""

from __future__ import annotations

import os
import signal
import threading
import time

import pytest
from hostile import config

from pipeline.catalog import query
from pipeline.rayproc import descendants
from pipeline.runner import run_study

LOOPBACK = "127.0.0.1"
# The surviving raylets and the driver learn of the dead node within about a second.
SYSTEM = {"health_check_initial_delay_ms": 0, "health_check_period_ms": 300,
          "health_check_failure_threshold": 3, "health_check_timeout_ms": 300}


def _raylet_pid(node) -> int:
    from ray._private import ray_constants

    return node.all_processes[ray_constants.PROCESS_TYPE_RAYLET][0].process.pid


def _kill_node(node) -> list[int]:
    """SIGKILL the node's raylet and everything it started (its workers); return the pids."""
    raylet = _raylet_pid(node)
    pids = [raylet] + [pid for pid, _ in descendants(raylet)]
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    return pids


# After a mission's files appear its task still has to hand its result back; a node killed
# within those milliseconds has its task run again elsewhere, which rewrites the mission's
# files as the other node's. The killer waits this long first, well under a mission.
REPLY_S = 0.2


def _killer(out, nodes, done: threading.Event, killed: dict) -> None:
    """Wait for the first mission's provenance, then kill the node that ran it."""
    import pyarrow.parquet as pq

    folder = out / "tables" / "provenance"
    while not done.is_set():
        files = sorted(folder.rglob("*.parquet")) if folder.is_dir() else []
        if files:
            node_id = pq.read_table(files[0])["node"][0].as_py()
            time.sleep(REPLY_S)
            killed["landed"] = len(list(folder.rglob("*.parquet")))
            victim = next(n for n in nodes if n.node_id == node_id)
            killed["node"], killed["pids"] = node_id, _kill_node(victim)
            return
        time.sleep(0.05)


@pytest.fixture
def cluster(monkeypatch):
    from ray.cluster_utils import Cluster

    for k, v in {"RAY_USAGE_STATS_ENABLED": "0", "RAY_AUTH_MODE": "disabled",
                 "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}.items():
        monkeypatch.setenv(k, v)
    c = Cluster(initialize_head=True, connect=False, head_node_args={
        "num_cpus": 0, "node_ip_address": LOOPBACK, "include_dashboard": False,
        "object_store_memory": 80 * 2**20, "_system_config": SYSTEM})
    try:
        nodes = [c.add_node(num_cpus=1, node_ip_address=LOOPBACK,
                            object_store_memory=80 * 2**20) for _ in range(2)]
        c.wait_for_nodes()
        yield c, nodes
    finally:
        pids = [p for n in [c.head_node, *c.worker_nodes] if n for p in
                [_raylet_pid(n)] + [q for q, _ in descendants(_raylet_pid(n))]]
        c.shutdown()
        for pid in pids:  # anything the shutdown missed
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


STUDY_LIMIT_S = 600  # about 30 s on a quiet 2-core machine


def test_a_cluster_that_loses_a_node_mid_study_loses_no_mission(cluster, tmp_path):
    c, nodes = cluster
    # tiny's six missions with budgets that keep each on its worker for about a second (the
    # compiled solves made 20 x 30 a 50 ms mission, over before the kill), long enough for
    # the kill to find one in flight
    cfg = config(runs=6, pop_size=50, iterations=1000)
    serial = run_study(cfg, tmp_path / "serial", executor="serial")
    out = tmp_path / "cluster"
    done, killed = threading.Event(), {}
    thread = threading.Thread(target=_killer, args=(out, nodes, done, killed), daemon=True)
    thread.start()
    def too_long(signum, frame):  # a study that hangs fails the test instead of the suite
        raise TimeoutError(f"the cluster study took over {STUDY_LIMIT_S} s")

    previous = signal.signal(signal.SIGALRM, too_long)
    signal.alarm(STUDY_LIMIT_S)
    try:
        summary = run_study(cfg, out, ray_address=c.address, shared_store=True)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
        done.set()
        thread.join(10)
    assert killed, "no node was killed: the study ended before its first mission was seen"
    assert not any(os.path.exists(f"/proc/{pid}") and _alive(pid) for pid in killed["pids"])
    assert summary.failed == [] and summary.done == 6
    assert summary.content_sha256 == serial.content_sha256
    _, rows = query(out, "SELECT node, count(*), max(attempt), min(executor) FROM provenance "
                         "GROUP BY node ORDER BY node")
    assert len(rows) == 2 and sum(r[1] for r in rows) == 6, rows  # both nodes ran missions
    assert killed["node"] in {r[0] for r in rows}
    # the kill came while missions were in flight: it found fewer than all of them on disk
    assert killed["landed"] < 6, killed
    assert {r[3] for r in rows} == {"ray-worker-writes"}


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False
