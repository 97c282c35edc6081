"""The study pipeline on real studies (serial, Ray, the command line in a subprocess): the store,
the catalog, executors, resume, faults, shared plans. The fast checks of configs, warming and
plan sharing are in tests/test_pipeline.py."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import duckdb
import pyarrow.parquet as pq
import pytest
from hostile import ENV
from test_pipeline import _tiny

from pipeline import store
from pipeline.catalog import connect, query
from pipeline.config import config_from_dict, load_config
from pipeline.runner import run_study
from pipeline.tasks import FAULT_ENV, RUN_TABLES
from pipeline.verify import verify
from planner.world import ConfigError

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "tests" / "data" / "tiny.toml"


def cli(*argv, cwd=ROOT, env=None, **kw):
    return subprocess.run([sys.executable, "-m", "pipeline", *map(str, argv)], cwd=cwd,
                          capture_output=True, text=True, env=env or ENV, **kw)


@pytest.fixture(scope="module")
def serial_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    summary = run_study(load_config(TINY), out, executor="serial")
    assert summary.done == 6 and not summary.failed
    return out, summary.content_sha256


def test_bad_config_on_the_command_line_writes_nothing(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(TINY.read_text().replace("runs = 6", "runs = 0"))
    r = cli("run", bad, "--out", tmp_path / "out", "--executor", "serial")
    assert r.returncode == 2 and "runs: must be in [1, 10000], got 0" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "out").exists()


# ------------------------------------------------------------------------------------ store

def test_store_layout_and_contents(serial_study):
    out, content = serial_study
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["content_sha256"] == content and manifest["complete"]
    assert manifest["scenarios"]["s1"]["radius_km"] == [1.25] * 5
    assert set(manifest["versions"]) >= {"numpy", "pyarrow", "duckdb", "ray"}
    for t in RUN_TABLES:
        files = sorted((out / "tables" / t).rglob("*.parquet"))
        assert [f.relative_to(out).as_posix() for f in files] == [
            f"tables/{t}/scenario=s1/algorithm=momvo/run={r:03d}.parquet" for r in range(6)]
        table = pq.read_table(files[0])
        assert table.schema.metadata is None or b"pandas" not in table.schema.metadata
        assert "scenario" not in table.column_names and "run" in table.column_names
    m = pq.read_table(out / "tables/missions/scenario=s1/algorithm=momvo/run=000.parquet")
    row = m.to_pylist()[0]
    assert row["status"] == "done" and row["reached_goal"]
    assert row["path_length_km"] >= row["straight_line_km"]
    assert row["planned_min_clearance_km"] > 0 and row["collisions_flown"] == 0
    assert row["mission_time_wall_s"] >= row["flight_time_s"]
    steps = pq.read_table(out / "tables/steps/scenario=s1/algorithm=momvo/run=000.parquet")
    assert steps["step"].to_pylist() == list(range(1, 20))
    assert steps["forced"].to_pylist() == [False] * 18 + [True]


def test_content_hash_ignores_wall_clock_columns(serial_study, tmp_path):
    out, content = serial_study
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    path = copy / "tables/missions/scenario=s1/algorithm=momvo/run=002.parquet"
    t = pq.read_table(path)
    t = t.set_column(t.column_names.index("planning_wall_s"), "planning_wall_s",
                     [[123.0]])
    store.write_table(t, path)
    assert store.combine(store.content_digests(copy)) == content


def test_sql_from_any_directory_and_read_only(serial_study, tmp_path):
    out, _ = serial_study
    r = cli("sql", out, "SELECT algorithm, count(*) AS n, round(avg(path_length_km), 3) AS pl "
            "FROM missions GROUP BY ALL ORDER BY ALL", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "momvo" in r.stdout and "(1 row)" in r.stdout
    cols, rows = query(out, "SELECT count(*) FROM fronts")
    assert rows[0][0] > 0
    for stmt in ("CREATE TABLE x (a INT)", "DROP VIEW missions", "DELETE FROM missions"):
        r = cli("sql", out, stmt, cwd=tmp_path)
        assert r.returncode == 2 and "sql: only queries run here" in r.stderr
        assert "Traceback" not in r.stderr
    with pytest.raises(duckdb.Error, match="file system operations are disabled"):
        connect(out).execute("SELECT * FROM read_text('/etc/hostname')")


def test_a_store_of_another_config_is_refused(serial_study, tmp_path):
    out, _ = serial_study
    other = config_from_dict({**load_config(TINY).to_dict(), "seed": 8}, "other.toml")
    with pytest.raises(ConfigError, match=r"6 complete missions were computed from other inputs "
                       r"\(protocol.seed 7 -> 8\); `--redo` recomputes them"):
        run_study(other, out, executor="serial")


def test_resume_skips_complete_missions(serial_study, tmp_path):
    out, content = serial_study
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    (copy / "tables/steps/scenario=s1/algorithm=momvo/run=004.parquet").unlink()
    stray = copy / "tables/fronts/scenario=s1/algorithm=momvo/run=001.parquet.tmp.999"
    stray.write_bytes(b"partial")
    summary = run_study(load_config(TINY), copy, executor="serial")
    assert (summary.skipped, summary.done) == (5, 1)
    assert summary.content_sha256 == content and not stray.exists()


# --------------------------------------------------------------------------------- verify

def test_verify_names_what_is_wrong_and_run_repairs_it(serial_study, tmp_path):
    out, content = serial_study
    assert verify(out) == []
    bad = tmp_path / "bad"
    shutil.copytree(out, bad)
    base = "tables/{}/scenario=s1/algorithm=momvo/run={:03d}.parquet"
    (bad / base.format("trajectories", 1)).unlink()
    truncated = bad / base.format("fronts", 2)
    truncated.write_bytes(truncated.read_bytes()[:200])
    altered = bad / base.format("missions", 3)
    t = pq.read_table(altered)
    t = t.set_column(t.column_names.index("flown_min_clearance_km"), "flown_min_clearance_km",
                     [[5.0]])
    store.write_table(t, altered)
    problems = verify(bad)
    text = "\n".join(problems)
    assert base.format("trajectories", 1) + ": missing" in text
    assert base.format("fronts", 2) + ": unreadable" in text
    assert base.format("missions", 3) + ": content does not match" in text
    assert "s1/momvo/run=003: flown clearance 5.000000 km" in text
    r = cli("verify", bad)
    assert r.returncode == 1
    summary = run_study(load_config(TINY), bad, executor="serial")
    assert summary.done == 3 and summary.content_sha256 == content and verify(bad) == []


# ------------------------------------------------------------------------------ executors

def test_ray_matches_serial_on_one_and_two_workers(serial_study, tmp_path):
    _, content = serial_study
    r = cli("run", TINY, "--out", tmp_path / "ray1", "--workers", 1)
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "ray1" / "manifest.json").read_text())[
        "content_sha256"] == content
    # two configs in one command share one Ray instance, and each gives its serial hash
    other = tmp_path / "tiny2.toml"
    other.write_text(TINY.read_text().replace('name = "tiny"', 'name = "tiny2"')
                     .replace("seed = 7", "seed = 8"))
    serial2 = run_study(load_config(other), tmp_path / "serial2", executor="serial")
    assert serial2.content_sha256 != content
    r = cli("run", TINY, other, "--workers", 2, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("Started a local Ray instance") == 1, r.stderr
    for name, expected in (("tiny", content), ("tiny2", serial2.content_sha256)):
        manifest = json.loads((tmp_path / "results" / name / "manifest.json").read_text())
        assert manifest["content_sha256"] == expected, name


def _listeners(pids: set[int]) -> list[str]:
    """Local addresses of TCP sockets in LISTEN state owned by ``pids``."""
    inodes = set()
    for pid in pids:
        try:
            for fd in os.listdir(f"/proc/{pid}/fd"):
                link = os.readlink(f"/proc/{pid}/fd/{fd}")
                if link.startswith("socket:["):
                    inodes.add(link[8:-1])
        except OSError:
            continue
    out = []
    for name in ("tcp", "tcp6"):
        for line in Path(f"/proc/net/{name}").read_text().splitlines()[1:]:
            f = line.split()
            if f[3] == "0A" and f[9] in inodes:
                out.append(f"{name}:{f[1]}")
    return out


def _descendants(root: int) -> set[int]:
    parents = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                parents[int(d)] = int(Path(f"/proc/{d}/stat").read_text().rsplit(")", 1)[1]
                                      .split()[1])
            except (OSError, IndexError, ValueError):
                pass
    found, frontier = {root}, [root]
    while frontier:
        p = frontier.pop()
        kids = [c for c, pp in parents.items() if pp == p and c not in found]
        found.update(kids)
        frontier.extend(kids)
    return found


LOOPBACK = ("0100007F", "0000000000000000FFFF00000100007F", "00000000000000000000000001000000")


def test_interrupted_ray_run_resumes_to_the_same_hash_on_loopback_only(tmp_path):
    # 60 tiny missions: after the workers' first two (about 1.5 s, loading the kernels) the
    # rest take about 2.5 s, time enough for the interrupt to land in the middle (with the six
    # of tiny.toml they took 0.2 s, and a slow scan of /proc let them all finish)
    runs = 60
    config = tmp_path / "tiny60.toml"
    config.write_text(TINY.read_text().replace("runs = 6", f"runs = {runs}"))
    content = run_study(load_config(config), tmp_path / "serial", executor="serial"
                        ).content_sha256
    out = tmp_path / "interrupted"
    proc = subprocess.Popen([sys.executable, "-m", "pipeline", "run", str(config), "--out",
                             str(out)], cwd=ROOT, env=ENV, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen: list[str] = []
    deadline = time.time() + 120
    first = out / "tables/missions/scenario=s1/algorithm=momvo"
    scanned = 0.0
    while time.time() < deadline:
        if first.exists() and any(first.glob("*.parquet")):
            break
        if time.time() - scanned > 1.0:  # scanning /proc is slow on a loaded machine
            seen += _listeners(_descendants(proc.pid))
            scanned = time.time()
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    proc.communicate(timeout=60)
    assert seen, "no Ray listener was found while the study ran"
    bad = [s for s in seen if s.split(":")[1] not in LOOPBACK]
    assert not bad, f"non-loopback listeners: {bad}"
    assert proc.returncode != 0
    assert not json.loads((out / "manifest.json").read_text())["complete"]
    done = len(list((out / "tables/missions").rglob("*.parquet")))
    assert 1 <= done < runs, f"{done} missions were complete at the interrupt"
    r = cli("run", config, "--out", out)
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "manifest.json").read_text())["content_sha256"] == content


def test_a_worker_that_dies_is_retried_with_the_same_result(serial_study, tmp_path):
    _, content = serial_study
    marker = tmp_path / "died-once"
    r = cli("run", TINY, "--out", tmp_path / "fault", env={**ENV, FAULT_ENV: str(marker)})
    assert r.returncode == 0, r.stderr
    assert marker.exists()  # a worker really died
    assert json.loads((tmp_path / "fault" / "manifest.json").read_text())[
        "content_sha256"] == content


def test_a_failing_mission_is_recorded_and_the_others_go_on(tmp_path, monkeypatch):
    import pipeline.runner as runner

    real = runner.run_mission

    def flaky(spec):
        if spec.run == 2:
            raise RuntimeError("boom in mission 2")
        return real(spec)

    monkeypatch.setattr(runner, "run_mission", flaky)
    summary = run_study(load_config(TINY), tmp_path / "f", executor="serial")
    assert summary.done == 5 and summary.failed == [("s1/momvo/run=002", "RuntimeError: boom "
                                                     "in mission 2")]
    assert [p.name for p in (tmp_path / "f" / "failed").glob("*.json")] == [
        "s1__momvo__run=002.json"]
    assert not json.loads((tmp_path / "f" / "manifest.json").read_text())["complete"]
    monkeypatch.setattr(runner, "run_mission", real)
    summary = run_study(load_config(TINY), tmp_path / "f", executor="serial")
    assert summary.done == 1 and not (tmp_path / "f" / "failed" / "s1__momvo__run=002.json"
                                      ).exists()


def test_warm_names_a_missing_config_in_one_line(tmp_path):
    out = subprocess.run([sys.executable, "-m", "pipeline.warm", str(tmp_path / "nope.toml")],
                         capture_output=True, text=True, cwd=ROOT)
    assert out.returncode != 0
    assert out.stderr.strip().splitlines() == [f"warm: {tmp_path / 'nope.toml'}: no such "
                                               "config file"]


def _provenance(root: Path) -> dict[int, tuple[float, float]]:
    """run -> (the provenance row's plan_wall_s, the missions row's planning_wall_s)."""
    out = {}
    for r in range(3):
        prov = pq.read_table(store.mission_path(root, store.PROVENANCE, "s1", "momvo", r))
        row = pq.read_table(store.mission_path(root, "missions", "s1", "momvo", r))
        out[r] = (prov["plan_wall_s"][0].as_py(), row["planning_wall_s"][0].as_py())
    return out


def test_studies_that_plan_alike_plan_once_and_store_what_each_alone_stores(tmp_path):
    """The second study (another flight) flies the first one's plans: its files are those of
    the study run alone (the oracle), its provenance says it planned nothing, and its missions
    keep the planning time their plans took."""
    from pipeline.runner import run_studies

    first, second = _tiny("first"), _tiny("second", flight={"paper_literal": True})
    together = run_studies([(first, tmp_path / "first"), (second, tmp_path / "second")],
                           executor="serial")
    alone = run_study(second, tmp_path / "alone", executor="serial")
    assert together[1].content_sha256 == alone.content_sha256
    assert together[0].content_sha256 == run_study(first, tmp_path / "first-alone",
                                                   executor="serial").content_sha256
    shared, made = _provenance(tmp_path / "second"), _provenance(tmp_path / "first")
    assert all(shared[r][0] == 0.0 and shared[r][1] == made[r][1] > 0.0 for r in range(3))
    assert all(p > 0.0 for p, _ in _provenance(tmp_path / "alone").values())
