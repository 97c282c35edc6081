"""Issue 26, the input-handling defects on the command line: a config that is a device or a
FIFO, hostile --out paths, colliding suite ids, a bad NUMBA_CACHE_DIR, an index over a user's
README: each one line naming the file, field or variable, before any work. The bounded reader
itself is tested in tests/test_readfile.py."""

from __future__ import annotations

import os
import resource

import pytest
from hostile import cli, one_line

GIB = 2**30


def _capped() -> None:
    """The child's address space is capped, so a read without bound fails in seconds with a
    MemoryError instead of filling the machine's memory (the old `run /dev/zero`: 22 GB)."""
    resource.setrlimit(resource.RLIMIT_AS, (8 * GIB, 8 * GIB))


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
