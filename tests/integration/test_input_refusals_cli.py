"""Issue 26, the input-handling defects on the command line: a config that is a device or a
FIFO, hostile --out paths, colliding suite ids, a bad NUMBA_CACHE_DIR, an index over a user's
README: each one line naming the file, field or variable, before any work. The bounded reader
itself is tested in tests/test_readfile.py."""

from __future__ import annotations

import os
import resource
import shutil

import pytest
from hostile import ENV, ROOT, cli, one_line, tiny, write_config

GIB = 2**30


def _capped() -> None:
    """The child's address space is capped, so a read without bound fails in seconds with a
    MemoryError instead of filling the machine's memory (the old `run /dev/zero`: 22 GB)."""
    resource.setrlimit(resource.RLIMIT_AS, (3 * GIB, 3 * GIB))


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_run_refuses_a_device_as_its_config(device, tmp_path):
    r = cli("run", device, "--out", tmp_path / "o", timeout=120, preexec_fn=_capped)
    one_line(r, f"error: {device}: not a regular file (a character device); a config file "
             "must be one")
    assert not (tmp_path / "o").exists()


def test_run_refuses_a_fifo_without_waiting_for_a_writer(tmp_path):
    fifo = tmp_path / "study.toml"
    os.mkfifo(fifo)
    r = cli("run", fifo, "--out", tmp_path / "o", timeout=120, preexec_fn=_capped)
    one_line(r, f"error: {fifo}: not a regular file (a FIFO)")


def test_run_refuses_a_config_over_the_bound(tmp_path):
    big = tmp_path / "big.toml"
    big.write_bytes(b"# " + b"x" * (5 * 2**20) + b"\n")
    one_line(cli("run", big, "--out", tmp_path / "o", timeout=120),
             f"error: {big}: larger than 4194304 bytes; a config file holds at most")


@pytest.mark.parametrize("command", [["run", "tests/data/tiny.toml", "--executor", "serial"],
                                     ["mission", "s1", "momvo", "--config",
                                      "tests/data/tiny.toml", "--no-flight"]])
def test_a_kernel_cache_that_cannot_be_made_is_one_line_naming_the_variable(command, tmp_path):
    env = {**ENV, "NUMBA_CACHE_DIR": "/proc/nope"}
    out = ["--out", tmp_path / "o"] if command[0] == "run" else []
    r = cli(*command, *out, env=env, timeout=300)
    one_line(r, "error: NUMBA_CACHE_DIR=/proc/nope: cannot make the kernel cache folder")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("name", ["out[1]", "o*", "what?", "a{b}", "back\\slash"])
def test_an_out_duckdb_would_read_as_a_pattern_is_refused_before_any_work(name, tmp_path):
    r = cli("run", "tests/data/tiny.toml", "--out", tmp_path / name, "--executor", "serial",
            timeout=300)
    one_line(r, "a study folder's path may not contain")
    assert not (tmp_path / name).exists()  # not a mission computed, not a folder made


def test_generating_a_second_copy_of_a_suite_under_scenarios_is_refused_at_once():
    copy = ROOT / "scenarios" / "inputs-test-copy"
    try:
        r = cli("scenarios", "generate", "--out", copy, timeout=120)
        one_line(r, f"error: --out {copy}: the suite's ids (dyn3d-...) are also in")
        assert not copy.exists()
    finally:  # a regression would break every study of this checkout
        shutil.rmtree(copy, ignore_errors=True)


def test_a_cruise_speed_past_the_references_is_refused_and_the_fastest_flies(tmp_path):
    fast = write_config(tmp_path / "fast.toml", tiny(runs=1, world={"cruise_speed_mps": 1000.0}))
    one_line(cli("run", fast, "--out", tmp_path / "o", timeout=300),
             f"error: {fast}: world.cruise_speed_mps: 1000.0 m/s (scenario s1) is more than the "
             "flight can be timed with")
    edge = write_config(tmp_path / "edge.toml", tiny(runs=1, world={"cruise_speed_mps": 800.0}))
    r = cli("run", edge, "--out", tmp_path / "o", "--executor", "serial", timeout=600)
    assert r.returncode == 0 and "1 run, 0 skipped, 0 failed" in r.stdout, r.stderr
