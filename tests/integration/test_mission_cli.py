"""The mission command in a subprocess: one mission planned and flown, its summary printed. The
mission loop itself is checked in-process in tests/test_mission.py."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_mission_command_prints_a_summary():
    r = subprocess.run([sys.executable, "-m", "pipeline", "mission", "s1", "momvo", "--run", "0"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    for needle in ("path length", "straight line 12.042 km", "planned min clearance",
                   "infeasible steps", "planning time", "status                done",
                   "tracking RMS", "flown min clearance", "mission time (ET)"):
        assert needle in r.stdout
