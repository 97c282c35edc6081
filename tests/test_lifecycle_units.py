"""Issue 26, a run's lifecycle, the parts that need no process: Ray failing to start is one
line; the readers (sql, schema, verify) refuse a folder a run holds, naming it; report.md
carries a failure record's text as code, not as Markdown."""

from __future__ import annotations

import fcntl
import json
import os
import socket
import sys
import types
from pathlib import Path

import pytest

from analysis.html.markup import inline
from analysis.inventory import Inventory
from analysis.markdown.provenance import status_lines
from pipeline import lock
from pipeline.cli import main
from pipeline.ray_session import _ray_init
from planner.world import ConfigError


def test_ray_failing_at_startup_is_one_line(monkeypatch):
    """It was: Ray's bare ``Exception("The current node timed out during startup...")`` (a raylet
    that could not start, e.g. under ``ulimit -f``) came out as a 40-line traceback."""
    def init(**kwargs):
        raise Exception("The current node timed out during startup. This could happen "
                        "because some of the raylet failed to startup or the GCS has become "
                        "overloaded.\nmore detail")

    monkeypatch.setitem(sys.modules, "ray", types.SimpleNamespace(init=init))
    with pytest.raises(ConfigError) as e:
        _ray_init(None, 2)
    assert str(e.value) == ("ray: starting a local Ray instance failed (Exception: The current "
                            "node timed out during startup. This could happen because some of "
                            "the raylet failed to startup or the GCS has become overloaded.)")


@pytest.fixture
def held(tmp_path):
    """A study folder whose lock a run (this process, through its own file description, as
    another process would) holds, with its record."""
    root = tmp_path / "study"
    root.mkdir()
    fd = os.open(root / lock.LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    os.write(fd, json.dumps({"command": "run", "pid": os.getpid(),
                             "host": socket.gethostname()}).encode())
    yield root, fd
    os.close(fd)


@pytest.mark.parametrize("argv", [["sql", "{root}", "SELECT 1"], ["schema", "{root}"],
                                  ["verify", "{root}"]])
def test_a_reader_during_a_run_says_the_run_holds_the_folder(held, capsys, argv):
    """It was: "no study here (no manifest.json)", "no study.duckdb", or verify's list of
    missing files, while the run was still writing them."""
    root, _ = held
    assert main([a.format(root=root) for a in argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {root.resolve()}: a run (pid {os.getpid()}) holds this folder; run "
                   f"`{argv[0]}` again when it has finished"]


def test_a_dead_runs_record_does_not_refuse_a_reader(held, capsys):
    """A record left by a run that died (its pid alive again, by chance): the lock is free,
    so the reader goes on to its own answer."""
    root, fd = held
    fcntl.flock(fd, fcntl.LOCK_UN)
    lock.refuse_if_held(root, "sql")  # no refusal
    assert main(["sql", str(root), "SELECT 1"]) == 2
    assert "no manifest.json" in capsys.readouterr().err


def _inventory(error: str) -> Inventory:
    manifest = {"config": {"runs": 1, "scenarios": ["s1"], "algorithms": ["momvo"]},
                "complete": False}
    return Inventory(Path("study"), manifest, [], [{"mission": "s1/x/run=000", "error": error}],
                     None)


def test_report_carries_a_plugins_exception_text_as_code():
    """It was: the text went into report.md as Markdown: a plugin's error could add a heading,
    a link or raw HTML to the report."""
    error = "ValueError: <img src=x onerror=alert(1)> **loud** [x](javascript:y) `q`\n# Owned"
    line = status_lines(_inventory(error))[-1]
    assert line == ("Failed mission `s1/x/run=000`: `ValueError: <img src=x onerror=alert(1)> "
                    "**loud** [x](javascript:y) 'q' # Owned`")
    html = inline(line)  # the HTML report renders the same line
    assert "<img" not in html and "<strong>" not in html
    assert "&lt;img src=x onerror=alert(1)&gt; **loud**" in html
