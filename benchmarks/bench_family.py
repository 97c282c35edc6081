"""Wall time of `make study`'s work: the reading family run, reported and indexed from scratch.

    .venv/bin/python benchmarks/bench_family.py

Runs the three commands of the Makefile's `study` target, as the Makefile runs them (one
`run` of every config of its FAMILY, one `report` of the seven folders, the `index`), in a
temporary folder, with warm kernels (`make install` warmed them), and prints each command's
wall time, each study's run time and content hash, and the total against the target of issue
15: the reproduction family in at most 2.5 minutes on the 2-core machine.  `make study` on a
fresh clone adds make's own start, a second or two.  Prints; asserts nothing.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pipeline.environment import child_env

ROOT = Path(__file__).resolve().parent.parent
TARGET_S = 150.0


def family() -> list[str]:
    """The config names of the Makefile's FAMILY (the one list `make study` runs)."""
    found = re.search(r"^FAMILY\s*:=\s*(.+)$", (ROOT / "Makefile").read_text(), re.M)
    if found is None:
        sys.exit(f"{ROOT / 'Makefile'}: no FAMILY line")
    return found.group(1).split("#")[0].split()


def timed(cmd: list[str], cwd: Path, env: dict) -> float:
    t0 = time.perf_counter()
    done = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, text=True)
    if done.returncode:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        sys.exit(f"{' '.join(cmd[2:4])} failed: {last}")
    return time.perf_counter() - t0


def main() -> None:
    names = family()
    env = child_env({"PYTHONPATH": str(ROOT)})
    env.setdefault("NUMBA_CACHE_DIR", str(ROOT / "build" / "numba-cache"))
    py = sys.executable
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="bench-family-") as tmp:
        here = Path(tmp)
        folders = [f"results/{n}" for n in names]
        phases = {
            "run": timed([py, "-m", "pipeline", "run",
                          *[str(ROOT / "configs" / f"{n}.toml") for n in names]], here, env),
            "report": timed([py, "-m", "pipeline", "report", *folders], here, env),
            "index": timed([py, "-m", "pipeline", "index", "results"], here, env),
        }
        manifests = {n: json.loads((here / f / "manifest.json").read_text())
                     for n, f in zip(names, folders, strict=True)}
    total = sum(phases.values())
    print(f"reading family: {len(names)} studies, warm kernels; load average {load0:.1f} at "
          f"the start, {os.getloadavg()[0]:.1f} at the end")
    print(f"{'study':<20}{'missions':>9}{'run s':>8}  content_sha256")
    for n, m in manifests.items():
        ex = m.get("execution", {})
        print(f"{n:<20}{ex.get('missions_run', 0):>9}{ex.get('wall_s', float('nan')):>8.1f}  "
              f"{m['content_sha256'][:16]}")
    print("   ".join(f"{k} {v:.1f} s" for k, v in phases.items())
          + f"   total {total:.1f} s = {total / 60:.2f} min (target <= {TARGET_S / 60:.1f} min: "
          f"{'met' if total <= TARGET_S else 'MISSED'})")


if __name__ == "__main__":
    main()
