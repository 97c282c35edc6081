"""Issue 10, defects 14-17: signals and Ray. SIGTERM stops a study like Ctrl-C in both
executors and the manifest is written; an interrupt inside a compiled kernel stops the study
instead of failing a mission; a killed driver's Ray processes do not outlive it; an
unreachable --ray-address fails fast with one line."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hostile import ENV, ROOT, TINY, cli, config, content, one_line, tiny, write_config

import pipeline.runner as runner
from pipeline.config import load_config
from pipeline.runner import run_study
from pipeline.signals import Interrupted
from pipeline.verify import verify


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    out = tmp_path_factory.mktemp("signals") / "clean"
    return run_study(config(runs=6), out, executor="serial").content_sha256


# A Ray study long enough to be stopped in the middle: after the workers' first two missions
# (loading the kernels) the other four of tiny.toml land within about 0.2 s, less than a scan
# of /proc can take on a loaded machine; 60 runs take about 2.5 s more.
LONG_RUNS = 60


@pytest.fixture(scope="module")
def long_study(tmp_path_factory) -> tuple[Path, str]:
    """A 60-run tiny.toml and its serial content hash."""
    where = tmp_path_factory.mktemp("signals-long")
    path = write_config(where / "tiny60.toml", tiny(runs=LONG_RUNS))
    return path, run_study(load_config(path), where / "serial", executor="serial").content_sha256


def _start(out: Path, *extra, study: Path = TINY) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-m", "pipeline", "run", str(study), "--out",
                             str(out), *extra], cwd=ROOT, env=ENV, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = out / "tables/missions/scenario=s1/algorithm=momvo"
    deadline = time.time() + 180
    while time.time() < deadline and proc.poll() is None:
        if first.is_dir() and any(first.glob("*.parquet")):
            return proc
        time.sleep(0.05)
    raise AssertionError(f"no mission finished: {proc.communicate()}")


def _descendants(root: int) -> set[int]:
    from pipeline.rayproc import descendants

    return {pid for pid, _ in descendants(root)}


def test_sigterm_in_serial_writes_the_manifest_and_resumes_to_the_clean_hash(clean, tmp_path):
    """It was: serial SIGTERM exits 143 silently with no manifest."""
    out = tmp_path / "serial"
    proc = _start(out, "--executor", "serial")
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    last = err.strip().splitlines()[-1]
    assert proc.returncode == 143 and "Traceback" not in err
    assert last.startswith("interrupted by SIGTERM: ") and last.endswith(
        "missions complete, the manifest says which; run again to resume")
    manifest = json.loads((out / "manifest.json").read_text())
    assert not manifest["complete"] and manifest["files"]
    assert run_study(config(runs=6), out, executor="serial").content_sha256 == clean


def test_an_interrupt_inside_a_kernel_stops_the_study(tmp_path, monkeypatch):
    """It was: about one serial Ctrl-C in ten landed inside numba and was recorded as a failed
    mission while the study ran on.  numba surfaces it as another exception (SystemError)."""
    def interrupted_in_kernel(spec):
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt as e:
            raise SystemError("returned a result with an exception set") from e

    monkeypatch.setattr(runner, "run_mission", interrupted_in_kernel)
    with pytest.raises(Interrupted) as e:
        run_study(config(), tmp_path / "k", executor="serial")
    assert e.value.signum == signal.SIGINT and e.value.summary.failed == []
    assert not (tmp_path / "k" / "failed").exists()
    assert not json.loads((tmp_path / "k" / "manifest.json").read_text())["complete"]


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL])
def test_a_stopped_ray_driver_leaves_no_ray_process(long_study, tmp_path, signum):
    """It was: a killed Ray driver left Ray agents listening on loopback."""
    study, clean = long_study
    out = tmp_path / f"ray{signum}"
    proc = _start(out, "--workers", "2", study=study)
    seen = _descendants(proc.pid)
    assert len(seen) >= 3, "no Ray processes were found"
    os.kill(proc.pid, signum)  # the driver only, as a scheduler or the OOM killer would
    _, err = proc.communicate(timeout=60)
    if signum == signal.SIGTERM:
        assert proc.returncode == 143 and "interrupted by SIGTERM" in err.splitlines()[-1]
    deadline = time.time() + 30
    while time.time() < deadline and any(Path(f"/proc/{p}").exists() for p in seen):
        time.sleep(0.2)
    left = [p for p in seen if Path(f"/proc/{p}").exists()]
    assert not left, f"still running: {left}"
    r = cli("run", study, "--out", out, "--executor", "serial")
    assert r.returncode == 0 and content(out) == clean and verify(out) == []


def test_an_unreachable_ray_address_fails_fast_with_one_line(tmp_path):
    """It was: --ray-address 127.0.0.1:1 hung over 100 s and ignored SIGTERM."""
    t0 = time.time()
    r = cli("run", TINY, "--out", tmp_path / "o", "--ray-address", "127.0.0.1:1")
    one_line(r, "error: --ray-address 127.0.0.1:1: not reachable within 10 s (Connection "
                "refused)")
    assert time.time() - t0 < 60 and not (tmp_path / "o").exists()
    one_line(cli("run", TINY, "--out", tmp_path / "o", "--ray-address", "no-port"),
             "error: --ray-address: expected HOST:PORT, got 'no-port'")


def test_a_call_blocked_in_c_has_a_hard_deadline_and_hears_sigterm():
    """ray.init waiting on something that is not a Ray cluster blocks in C code, where no
    Python signal handler runs: the deadline ends it with one line, SIGTERM too."""
    code = ("import ctypes, signal\nimport pipeline.signals\nfrom pipeline.signals import "
            "hard_deadline\npipeline.signals.HARD_EXIT = True  # as python -m pipeline sets\n"
            "signal.signal(signal.SIGTERM, lambda *a: None)  # as python -m pipeline has\n"
            "print('ready', flush=True)\n"
            "with hard_deadline({t}, 'waiting in C', 'nothing answered within {t} s'):\n"
            "    signal.pthread_sigmask(signal.SIG_BLOCK, {{signal.SIGTERM}})  # as if stuck\n"
            "    ctypes.CDLL(None).sleep(30)\n")
    for t, signum, expect in ((1.0, None, (2, "error: nothing answered within 1.0 s")),
                              (60.0, signal.SIGTERM,
                               (143, "interrupted by SIGTERM while waiting in C"))):
        proc = subprocess.Popen([sys.executable, "-c", code.format(t=t)], cwd=ROOT, env=ENV,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert proc.stdout.readline().strip() == "ready"
        if signum:
            time.sleep(0.5)
            proc.send_signal(signum)
        _, err = proc.communicate(timeout=30)
        assert (proc.returncode, err.strip()) == expect
