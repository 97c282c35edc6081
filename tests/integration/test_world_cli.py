"""Scenarios on the command line (a subprocess): a bad algorithm or scenario id is one line and a
non-zero exit. Table 1, obstacle motion and the loaders' errors are checked in
tests/test_world.py."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_cli_bad_input_is_one_line_and_nonzero():
    for argv, needle in ((["mission", "s5", "momvox"], "unknown id 'momvox'"),
                         (["mission", "s9", "momvo"], "unknown scenario 's9'")):
        r = subprocess.run([sys.executable, "-m", "pipeline", *argv], capture_output=True,
                           text=True, cwd=ROOT)
        assert r.returncode == 2
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0] and "Traceback" not in r.stderr
