"""The bounded reader of user files (configmodel.readfile, issue 26): only a regular file, at
most its bound, and every other case one line naming the file, for every reader that uses it
(configs and scenarios, manifests, archive indexes, failure records, solvability records)."""

from __future__ import annotations

import json
import os
import signal
import zipfile
from contextlib import contextmanager
from pathlib import Path

import pytest

from configmodel import ConfigError
from configmodel.readfile import load_json, parse_json, read_bytes
from pipeline import bundle, store, suite_files
from pipeline.config import load_config
from planner.world import load_scenario, read_toml

DEEP = "[" * 200_000 + "]" * 200_000  # the parser recurses once a bracket


@contextmanager
def deadline(seconds: float):
    """Fail instead of hanging if a read blocks (a FIFO opened for reading waits for a
    writer): SIGALRM interrupts the blocked call with an exception."""
    def expire(signum, frame):
        raise TimeoutError(f"the read blocked for {seconds} s")

    old = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@pytest.fixture
def fifo(tmp_path) -> Path:
    path = tmp_path / "study.toml"
    os.mkfifo(path)
    return path


def test_a_device_is_refused_before_a_byte_is_read():
    # /dev/zero's st_size is 0: the old size check passed it, and the read never ended
    with deadline(10), pytest.raises(ConfigError) as e:
        read_bytes("/dev/zero", "config", 1024)
    assert str(e.value) == ("/dev/zero: not a regular file (a character device); a config "
                            "file must be one")


def test_a_fifo_is_refused_without_waiting_for_a_writer(fifo):
    with deadline(10), pytest.raises(ConfigError, match=r"not a regular file \(a FIFO\)"):
        read_bytes(fifo, "config", 1024)


@pytest.mark.parametrize("reader", [lambda p: read_toml(p, "config"), load_config,
                                    load_scenario])
def test_config_and_scenario_readers_refuse_devices_and_fifos(reader, fifo):
    for path in ("/dev/zero", "/dev/urandom", fifo):
        with deadline(10), pytest.raises(ConfigError, match=f"^{path}: not a regular file"):
            reader(path)


def test_a_file_over_the_bound_is_refused_having_read_one_byte_more(tmp_path):
    path = tmp_path / "big.json"
    path.write_bytes(b"1" * 101)
    assert read_bytes(path, "x", 101) == b"1" * 101
    with pytest.raises(ConfigError, match=r"big.json: larger than 100 bytes; a x file holds at "
                                          r"most 100 bytes"):
        read_bytes(path, "x", 100)


def test_missing_folder_and_unreadable_are_one_line(tmp_path):
    with pytest.raises(ConfigError, match="nope.toml: no such config file"):
        read_bytes(tmp_path / "nope.toml", "config", 10)
    with pytest.raises(ConfigError, match="is a folder, not a config file"):
        read_bytes(tmp_path, "config", 10)
    if os.geteuid() != 0:  # root reads a mode-000 file
        locked = tmp_path / "locked.toml"
        locked.write_text("x = 1")
        locked.chmod(0)
        with pytest.raises(ConfigError, match="cannot read the config file"):
            read_bytes(locked, "config", 10)


def test_deep_json_is_one_line_naming_the_file(tmp_path):
    path = tmp_path / "manifest.json"
    path.write_text(DEEP)
    with pytest.raises(ConfigError, match=f"^{path}: nested too deeply to be read$"):
        load_json(path, "manifest")
    with pytest.raises(ConfigError, match="^x: not valid JSON"):
        parse_json(b"{", "x")
    with pytest.raises(ConfigError, match="^x: not UTF-8 text"):
        parse_json(b'"\xff"', "x")


def test_a_manifest_that_is_a_fifo_deep_or_huge_reads_as_unreadable(tmp_path, monkeypatch):
    target = tmp_path / "elsewhere"
    os.mkfifo(target)
    (tmp_path / "manifest.json").symlink_to(target)
    with deadline(10):
        assert store.read_manifest(tmp_path) is None
    (tmp_path / "manifest.json").unlink()
    (tmp_path / "manifest.json").write_text(DEEP)
    assert store.read_manifest(tmp_path) is None
    (tmp_path / "manifest.json").write_text(json.dumps({"a": "x" * 200}))
    assert store.read_manifest(tmp_path) == {"a": "x" * 200}
    monkeypatch.setattr(load_json, "__defaults__", (100,))  # the bound, made small
    assert store.read_manifest(tmp_path) is None


def test_a_deep_archive_index_is_one_line_naming_the_archive(tmp_path):
    path = tmp_path / "study.zip"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr(bundle.INDEX, DEEP)
    with pytest.raises(ConfigError, match=f"^{path}: ARCHIVE.json: nested too deeply"):
        bundle.read_index(path)


def test_a_solvability_record_that_is_a_fifo_or_not_one_is_one_line(tmp_path):
    record = tmp_path / suite_files.CHECK_FILE
    os.mkfifo(record)
    with deadline(10), pytest.raises(ConfigError, match="not a regular file"):
        suite_files.read_checks(record)
    record.unlink()
    record.write_text("id,sha256\ns1,abc\n")
    with pytest.raises(ConfigError, match="not a solvability record with the columns"):
        suite_files.read_checks(record)


def test_a_lock_record_nested_too_deeply_reads_as_no_record(tmp_path):
    from pipeline.lock import LOCK, StudyLock

    (tmp_path / LOCK).write_text("[" * 65536)  # the most the lock's reader reads
    with StudyLock(tmp_path, "run") as lock:
        assert lock.previous == {}
