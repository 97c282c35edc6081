"""Issue 10, defects 4, 10, 11 and 12: one writer at a time, and a hostile environment (a file
where a folder should be, a read-only or full disk, a folder where a mission file should be,
foreign files under tables/) gives one line naming the path and leaves no temp file."""

import errno
import json
import os
import shutil
import subprocess
import sys
import time

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hostile import (
    ENV,
    MISSION,
    ROOT,
    TINY,
    cli,
    config,
    last_line,
    one_line,
    temp_files,
    tiny,
    write_config,
)

from pipeline import store
from pipeline.lock import StudyLock
from pipeline.runner import run_study
from pipeline.verify import verify
from planner.world import ConfigError


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("writers") / "tiny"
    summary = run_study(config(), out, executor="serial")
    assert summary.done == 3
    return out, summary.content_sha256


@pytest.fixture
def copy(study, tmp_path):
    dst = tmp_path / "copy"
    shutil.copytree(study[0], dst)
    return dst


# ------------------------------------------------------------------------- one writer (4)

def test_a_second_writer_is_refused_naming_the_holder(copy, tmp_path):
    cfg = write_config(tmp_path / "c.toml", tiny())
    with StudyLock(copy, "run"):
        r = cli("run", cfg, "--out", copy, "--executor", "serial")
        line = one_line(r, f"error: {copy.resolve()}: in use by `run` (pid {os.getpid()} on ")
        assert "since" in line
        one_line(cli("report", copy), "in use by `run`")
    assert json.loads((copy / ".lock").read_text() or "{}") == {}  # released


def test_three_concurrent_runs_one_writes_the_others_are_refused(study, tmp_path):
    """It was: in 2 of 6 trials a process crashed on another's temp files."""
    out = tmp_path / "race"
    cfg = write_config(tmp_path / "c.toml", tiny())
    procs = [subprocess.Popen([sys.executable, "-m", "pipeline", "run", str(cfg), "--out",
                               str(out), "--executor", "serial"], cwd=ROOT, env=ENV,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(3)]
    results = [p.communicate(timeout=300) + (p.returncode,) for p in procs]
    codes = sorted(rc for _, _, rc in results)
    assert codes[-1] == 2 and codes.count(0) >= 1, results  # a late one may find it done
    for _, err, rc in results:
        assert "Traceback" not in err
        if rc == 2:
            assert err.strip().splitlines()[-1].startswith(f"error: {out.resolve()}: in use by")
    assert verify(out) == [] and not temp_files(out)
    assert json.loads((out / "manifest.json").read_text())["content_sha256"] == study[1]


def test_a_dead_holders_lock_is_taken_over_and_its_temp_files_swept(copy, study):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    (copy / ".lock").write_text(json.dumps({"command": "run", "pid": int(dead), "host": "x"}))
    stray = [copy / f"{MISSION.format('fronts', 0)}.tmp.{dead}", copy / f".study.duckdb.tmp.{dead}"]
    for p in stray:
        p.write_bytes(b"partial")
    mine = copy / f"{MISSION.format('steps', 0)}.tmp.{os.getpid()}"  # a live other writer's
    mine.write_bytes(b"partial")
    store.sweep_tmp(copy)  # without the lock: only the dead writer's go
    assert mine.exists() and not any(p.exists() for p in stray)
    mine.unlink()
    summary = run_study(config(), copy, executor="serial")
    assert summary.skipped == 3 and summary.content_sha256 == study[1]


def test_the_next_run_reaps_processes_a_killed_driver_left(copy):
    from pipeline.rayproc import descendants

    orphan = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
    try:
        record = [r for r in descendants(os.getpid()) if r[0] == orphan.pid]
        (copy / ".lock").write_text(json.dumps({"command": "run", "pid": 1 << 22,
                                                "ray": record}))
        summary = run_study(config(), copy, executor="serial")
        assert any("reaped 1 Ray processes" in n for n in summary.notes)
        assert orphan.wait(timeout=10) is not None
    finally:
        orphan.kill()


# ------------------------------------------------------------------- the environment (10)

def test_out_that_is_a_file_and_config_that_is_a_folder(tmp_path):
    f = tmp_path / "a-file"
    f.write_text("x")
    one_line(cli("run", TINY, "--out", f), f"error: {f}: is a file, not a study folder")
    one_line(cli("run", tmp_path, "--out", tmp_path / "o"), f"error: {tmp_path}: is a folder, "
                                                            "not a config file")
    under = f / "study"
    one_line(cli("run", TINY, "--out", under, "--executor", "serial"), "error: ")
    assert f.read_text() == "x"


def test_a_read_only_folder_is_one_line(copy, tmp_path, monkeypatch):
    real = os.open

    def read_only(path, flags, *a, **kw):
        if str(path).endswith(".lock"):
            raise OSError(errno.EROFS, "Read-only file system", str(path))
        return real(path, flags, *a, **kw)

    monkeypatch.setattr(os, "open", read_only)
    with pytest.raises(ConfigError) as e:
        run_study(config(), copy, executor="serial")
    assert str(e.value) == f"{copy.resolve() / '.lock'}: cannot create the study's lock " \
                           "(Read-only file system)"


def test_a_full_disk_names_the_path_and_leaves_no_temp_file(copy, study, monkeypatch):
    """It was a traceback, and a full disk left manifest.json.tmp.* behind."""
    (copy / MISSION.format("missions", 2)).unlink()
    real = store.open_new

    class Full:  # a file on a full disk: the first bytes go, then ENOSPC
        def __init__(self, tmp):
            self.fh = real(tmp)

        def write(self, data):  # a few bytes land, then the disk is full
            self.fh.write(bytes(data)[:10])
            raise OSError(errno.ENOSPC, "No space left on device")

        def __getattr__(self, name):
            return getattr(self.fh, name)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

    def full_for(match):
        return lambda tmp: Full(tmp) if match(tmp.name) else real(tmp)

    monkeypatch.setattr(store, "open_new", full_for(lambda name: ".parquet" in name))
    with pytest.raises(OSError) as e:
        run_study(config(), copy, executor="serial")
    assert "run=002.parquet.tmp." in e.value.filename and "No space left" in str(e.value)
    assert not temp_files(copy)
    monkeypatch.setattr(store, "open_new", full_for(lambda name: "manifest" in name))
    with pytest.raises(OSError) as e:
        run_study(config(), copy, executor="serial")
    assert e.value.filename.endswith("manifest.json") or "manifest.json.tmp." in \
        e.value.filename
    assert not temp_files(copy)
    monkeypatch.setattr(store, "open_new", real)
    summary = run_study(config(), copy, executor="serial")  # the disk was cleared
    assert summary.content_sha256 == study[1] and verify(copy) == []


def test_a_full_disk_on_the_command_line_is_one_line(tmp_path):
    """The same through the CLI (pyarrow's own error, with the path added)."""
    code = ("import sys, pyarrow.parquet as pq\n"
            "def full(*a, **k): raise OSError('Error writing bytes to file. Detail: "
            "[errno 28] No space left on device')\n"
            "pq.ParquetWriter = full\n"  # the store writes through it
            "from pipeline.cli import main\n"
            f"sys.exit(main(['run', {str(TINY)!r}, '--out', {str(tmp_path / 'o')!r}, "
            "'--executor', 'serial']))\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=ENV, capture_output=True,
                       text=True)
    line = last_line(r, "No space left on device", 2)
    assert line.startswith(f"error: {tmp_path / 'o'}/tables/steps/") and ".tmp." in line
    assert not temp_files(tmp_path / "o")


def test_a_file_where_the_store_needs_a_folder(copy):
    shutil.rmtree(copy / "tables" / "fronts")
    (copy / "tables" / "fronts").write_text("not a folder")
    with pytest.raises(ConfigError) as e:
        run_study(config(), copy, executor="serial")
    assert str(e.value) == (f"{copy.resolve() / 'tables' / 'fronts'}: is a file where the "
                            "study needs a folder; move it away")


# -------------------------------------------------------------- a folder for a file (11)

def test_a_mission_file_replaced_by_a_folder_does_not_wedge_the_study(copy, tmp_path, study):
    path = copy / MISSION.format("missions", 1)
    path.unlink()
    path.mkdir()
    (path / "inside").write_text("someone's")
    cfg = write_config(tmp_path / "c.toml", tiny(runs=4))
    r = cli("run", cfg, "--out", copy, "--executor", "serial")
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert f"FAILED s1/momvo/run=001: {path.resolve()}: a folder where the mission's file " \
           "belongs; move it" in r.stderr
    assert "1 run, 2 skipped, 1 failed of 4 missions" in r.stdout  # the others went on
    assert (path / "inside").read_text() == "someone's"
    assert f"{MISSION.format('missions', 1)}: is a folder, not a mission file" in "\n".join(
        verify(copy))
    shutil.rmtree(path)
    assert cli("run", cfg, "--out", copy, "--executor", "serial").returncode == 0
    assert verify(copy) == []


# ------------------------------------------------------------------ foreign files (12)

def test_foreign_files_break_neither_the_catalog_nor_queries_and_verify_names_them(copy):
    """It was: a foreign Parquet file in tables/ broke every query or the catalog, and
    verify called the folder sound."""
    foreign = {
        "tables/missions/stray.parquet": "parquet",
        "tables/missions/scenario=s1/algorithm=momvo/run=999.parquet": "parquet",
        "tables/missions/scenario=s1/algorithm=momvo/notes.txt": "text",
        "tables/fronts/scenario=s1/algorithm=momvo/run=000.parquet.bak": "garbage",
        "tables/evil/scenario=s1/algorithm=momvo/run=000.parquet": "parquet",
        'tables/x"; DROP VIEW missions; --/part.parquet': "parquet",
        "tables/metrics/scenario=s1/algorithm=momvo/part.parquet": "parquet",
    }
    for rel, kind in foreign.items():
        p = copy / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        if kind == "parquet":
            pq.write_table(pa.table({"run": ["not a number"], "colour": [1.5]}), p)
        else:
            p.write_bytes(b"\x00\xff not parquet")
    summary = run_study(config(), copy, executor="serial")
    assert summary.skipped == 3
    assert any(n.startswith("warning: 7 file(s) under tables/ are not this study's")
               for n in summary.notes)
    r = cli("sql", copy, "SELECT count(*) AS n, sum(run) AS s FROM missions")
    assert r.returncode == 0 and r.stdout.split("\n")[2].split() == ["3", "3"], r.stderr
    assert cli("sql", copy, "SELECT count(*) FROM metrics").returncode == 2  # not a view
    problems = verify(copy)
    assert sorted(p.split(": ")[0] for p in problems) == sorted(foreign)
    assert all(p.endswith("not a file of this study (queries ignore it; move it away)")
               for p in problems)
    r = cli("verify", copy)
    assert r.returncode == 1 and "7 problem(s)" in r.stderr


def test_temp_files_are_per_process(copy):
    pid = os.getpid()
    assert store.tmp_path(copy / "manifest.json").name == f"manifest.json.tmp.{pid}"
    assert store.tmp_owner(copy / f".study.duckdb.tmp.{pid}.wal") == pid
    assert store.tmp_owner(copy / "run=000.parquet") is None
    t0 = time.time()
    assert store.sweep_tmp(copy) == 0 and time.time() - t0 < 5
