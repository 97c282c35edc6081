"""Issue 26: a plugin that hangs in the Ray warm-up (pipeline.warm) no longer keeps `run`
from SIGINT or SIGTERM: the driver stops with 128 + the signal, and the plugin's process
(pipeline.isolated) is gone with it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from hostile import ENV, ROOT, tiny, write_config

from pipeline.rayproc import descendants


def _gone(pids: set[int], within_s: float = 10.0) -> bool:
    end = time.time() + within_s
    while time.time() < end:
        alive = set()
        for pid in pids:
            try:
                os.kill(pid, 0)
                alive.add(pid)
            except ProcessLookupError:
                pass
        if not alive:
            return True
        time.sleep(0.2)
    return False


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_plugin_hanging_in_the_warm_up_does_not_keep_run_from_a_signal(tmp_path, signum):
    cfg = write_config(tmp_path / "hangs.toml", tiny(runs=1, pop_size=4, iterations=2, algorithms=[
        "attack_plugins:sleeps", "attack_plugins:sleeps_too"]))
    env = {**ENV, "PYTHONPATH": str(ROOT / "tests")}
    proc = subprocess.Popen([sys.executable, "-m", "pipeline", "run", str(cfg), "--out",
                             str(tmp_path / "s")], cwd=ROOT, env=env, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(20)  # the warm-up's plugin process is asleep in the plugin by now
        children = {pid for pid, _ in descendants(proc.pid)}
        assert proc.poll() is None and children, "the warm-up should be running"
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        raise AssertionError(f"run did not stop at {signal.Signals(signum).name}") from None
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == 128 + signum, err
    assert "Traceback" not in err, err
    assert _gone(children), "the plugin's process outlived the driver"
