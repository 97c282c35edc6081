"""The flight engine's kernels as plain Python (QUADMVO_NO_JIT=1, in a subprocess) against the
compiled ones: the same log and metrics. The missions flown in-process are in
tests/test_dynamics_flight.py."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import dynamics
from dynamics import fly

REPO = Path(__file__).resolve().parents[2]


def _python_engine(tmp_path: Path, script: str) -> dict:
    """Run ``script`` with the kernels as plain Python (QUADMVO_NO_JIT=1) in a subprocess."""
    out = tmp_path / "py.npz"
    code = textwrap.dedent(script).format(out=str(out))
    env = {**os.environ, "QUADMVO_NO_JIT": "1"}
    subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, check=True, timeout=120)
    with np.load(out) as z:
        return {k: z[k] for k in z.files}


SAME_SOURCE_SCRIPT = """
    import numpy as np, dynamics
    assert not dynamics.JIT_ENABLED
    wp = np.array([[0, 0, 0], [0.08, 0.03, 0.02], [0.12, -0.02, 0.03]])
    obs = dict(center_km=[[0.05, 0.0, 0.01]], velocity_kmps=[[0.0, 0.001, 0.0]],
               accel_kmps2=[[0.0, 0.0, 0.0]], radius_km=[0.004])
    r = dynamics.fly(wp, obs, t_max_s=10.0, hold_s=[0.5, 0.0, 0.0])
    np.savez({out!r}, **r.log, **{{"m_" + k: v for k, v in r.metrics.items()}})
"""


@pytest.mark.skipif(not dynamics.JIT_ENABLED, reason="numba not available: nothing to compare")
def test_numba_and_pure_python_agree(tmp_path):
    py = _python_engine(tmp_path, SAME_SOURCE_SCRIPT)
    wp = np.array([[0, 0, 0], [0.08, 0.03, 0.02], [0.12, -0.02, 0.03]])
    obs = dict(center_km=[[0.05, 0.0, 0.01]], velocity_kmps=[[0.0, 0.001, 0.0]],
               accel_kmps2=[[0.0, 0.0, 0.0]], radius_km=[0.004])
    r = fly(wp, obs, t_max_s=10.0, hold_s=[0.5, 0.0, 0.0])
    assert r.metrics["status"] == "timeout" and r.log["t_s"][-1] == pytest.approx(10.0)
    for k, v in r.log.items():
        np.testing.assert_allclose(py[k], v, rtol=0, atol=1e-9, err_msg=k)
    for k, v in r.metrics.items():
        if isinstance(v, str):
            assert str(py["m_" + k]) == v
        else:
            np.testing.assert_allclose(py["m_" + k], v, rtol=1e-9, atol=1e-12, err_msg=k)
