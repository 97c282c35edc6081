"""Issue 26: a run's lifecycle under hostile events.  The local Ray instance dying under a
running study stops it with one line and a rerun resumes; SIGTERM in the second after Ray
started is the normal interrupted exit, not a C++ abort; a Ctrl-C that a library took in
during the pre-run checks still stops the run.  The helpers are test_hostile_signals'."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hostile import ENV, ROOT, TINY, cli, config, content, last_line
from test_hostile_signals import _descendants, _start, long_study  # noqa: F401 (a fixture)

import pipeline.checks as checks
from pipeline.rayproc import descendants, named
from pipeline.runner import run_study
from pipeline.signals import Interrupted
from pipeline.verify import verify


@pytest.mark.parametrize("process", ["raylet", "gcs_server"])
def test_a_dead_local_ray_stops_the_study_with_one_line_and_a_rerun_resumes(
        long_study, tmp_path, process):  # noqa: F811
    """It was: the in-flight missions were recorded as failed (LocalRayletDiedError) and the
    driver then exited from inside Ray ("Failed to connect to GCS within 60 seconds") without
    the study's summary."""
    study, clean = long_study
    out = tmp_path / process
    proc = _start(out, "--workers", "2", study=study)
    vital = named(descendants(proc.pid), (process,))
    assert vital, f"no {process} among the driver's processes"
    seen = _descendants(proc.pid)
    os.kill(vital[0][1][0], signal.SIGKILL)  # as the kernel's out-of-memory killer would
    _, err = proc.communicate(timeout=120)
    r = subprocess.CompletedProcess(proc.args, proc.returncode, "", err)
    line = last_line(r, f"error: the local Ray instance is gone (its {process} process exited",
                     2)
    assert line.endswith("missions complete, the manifest says which; run again to resume")
    assert "Failed to connect to GCS" not in err
    assert not (out / "failed").exists(), "Ray's failures were booked as the missions'"
    deadline = time.time() + 30  # the guardian reaps what the dead instance left
    while time.time() < deadline and any(Path(f"/proc/{p}").exists() for p in seen):
        time.sleep(0.2)
    assert not [p for p in seen if Path(f"/proc/{p}").exists()]
    r = cli("run", study, "--out", out, "--executor", "serial")
    assert r.returncode == 0 and content(out) == clean and verify(out) == []


def _run_until(out: Path, needle: str) -> tuple[subprocess.Popen, list[str]]:
    """A Ray run of tiny.toml, returned once ``needle`` is on its stderr."""
    proc = subprocess.Popen([sys.executable, "-m", "pipeline", "run", str(TINY), "--out",
                             str(out)], cwd=ROOT, env=ENV, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines = []
    for line in proc.stderr:
        lines.append(line)
        if needle in line:
            return proc, lines
    raise AssertionError(f"never printed {needle!r}: {''.join(lines)}")


@pytest.mark.parametrize("delay_s", [0.1, 0.4])
def test_sigterm_in_the_second_after_ray_started_is_the_normal_interrupted_exit(tmp_path,
                                                                                 delay_s):
    """It was: Ray's C++ failure handler took the SIGTERM, printed a stack dump ("*** SIGTERM
    received at time=...") and aborted the driver, rc 134 (3 of 3 tries at these delays)."""
    out = tmp_path / "o"
    proc, lines = _run_until(out, "Started a local Ray instance")
    time.sleep(delay_s)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    r = subprocess.CompletedProcess(proc.args, proc.returncode, "", "".join(lines) + err)
    last_line(r, "interrupted by SIGTERM", 143)
    assert "SIGTERM received" not in r.stderr and "logging.cc" not in r.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    assert not manifest["complete"]


def test_a_ctrl_c_a_library_takes_in_during_the_checks_stops_the_run(tmp_path, monkeypatch):
    """It was: a serial Ctrl-C during the pre-run checks was lost in 5 of 49 tries and the run
    finished with exit 0.  A signal that lands in a numba kernel (the clearance check) or in
    pyarrow comes back as another exception, which the check reads as damage: the mission was
    removed, and redone, and the run went on."""
    out = tmp_path / "k"
    run_study(config(), out, executor="serial")
    before = sorted(p.relative_to(out) for p in (out / "tables").rglob("*.parquet"))
    real = checks.check_mission
    calls = []

    def taken_in(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            try:
                signal.raise_signal(signal.SIGINT)
            except KeyboardInterrupt:
                pass  # as a kernel or a C extension that took the interrupt in
        return real(*args, **kwargs)

    monkeypatch.setattr(checks, "check_mission", taken_in)
    with pytest.raises(Interrupted) as e:
        run_study(config(), out, executor="serial")
    assert e.value.signum == signal.SIGINT
    assert sorted(p.relative_to(out) for p in (out / "tables").rglob("*.parquet")) == before


def test_ray_that_cannot_start_under_a_file_size_limit_is_one_line(tmp_path):
    """It was: `ulimit -f 200` gave a 38-line traceback ending in Ray's bare Exception "The
    current node timed out during startup" (its object store's file cannot be made)."""
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (200 * 1024, resource.RLIM_INFINITY))

    r = subprocess.run([sys.executable, "-m", "pipeline", "run", str(TINY), "--out",
                        str(tmp_path / "o")], cwd=ROOT, env=ENV, capture_output=True, text=True,
                       preexec_fn=limit, timeout=300)
    last_line(r, "error: ray: starting a local Ray instance failed (", 2)
