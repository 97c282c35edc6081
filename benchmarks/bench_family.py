"""Wall time of `make study`'s work: the reading family run, reported and indexed from scratch.

    .venv/bin/python benchmarks/bench_family.py

Runs the three commands of the Makefile's `study` target, as the Makefile runs them (one
`run` of every config of its FAMILY, one `report` of the seven folders, the `index`), in a
temporary folder, with warm kernels (`make install` warmed them), and prints each command's
wall time, each study's run time, missions phase and fixed cost (its run time less its missions
phase, its compilation and its wait for Ray's start, plus its catalog's build, timed again
here) and content hash, how many Ray instances
the run started, and the total against the targets of issue 27: `make study` in at most 90 s on
the 2-core machine, one Ray session for the whole run, no fixed cost of a study above 0.5 s.
`make study` on a fresh clone adds make's own start, a second or two.  Prints; asserts nothing.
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

from pipeline.derived_writer import rebuild_catalog
from pipeline.environment import child_env

ROOT = Path(__file__).resolve().parent.parent
TARGET_S = 90.0
FIXED_TARGET_S = 0.5


def family() -> list[str]:
    """The config names of the Makefile's FAMILY (the one list `make study` runs)."""
    found = re.search(r"^FAMILY\s*:=\s*(.+)$", (ROOT / "Makefile").read_text(), re.M)
    if found is None:
        sys.exit(f"{ROOT / 'Makefile'}: no FAMILY line")
    return found.group(1).split("#")[0].split()


def timed(cmd: list[str], cwd: Path, env: dict) -> tuple[float, str]:
    """The command's wall time and its stderr."""
    t0 = time.perf_counter()
    done = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, text=True)
    if done.returncode:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        sys.exit(f"{' '.join(cmd[2:4])} failed: {last}")
    return time.perf_counter() - t0, done.stderr


def _met(ok: bool) -> str:
    return "met" if ok else "MISSED"


def main() -> None:
    names = family()
    env = child_env({"PYTHONPATH": str(ROOT)})  # the kernel cache: the project's own choice
    py = sys.executable
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="bench-family-") as tmp:
        here = Path(tmp)
        folders = [f"results/{n}" for n in names]
        commands = {
            "run": [py, "-m", "pipeline", "run",
                    *[str(ROOT / "configs" / f"{n}.toml") for n in names]],
            "report": [py, "-m", "pipeline", "report", *folders],
            "index": [py, "-m", "pipeline", "index", "results"],
        }
        phases, errs = {}, {}
        for k, cmd in commands.items():
            phases[k], errs[k] = timed(cmd, here, env)
        manifests = {n: json.loads((here / f / "manifest.json").read_text())
                     for n, f in zip(names, folders, strict=True)}
        catalog = {}  # the run's last step for each study, after its manifest's wall time
        for n, f in zip(names, folders, strict=True):
            t0 = time.perf_counter()
            rebuild_catalog(here / f)
            catalog[n] = time.perf_counter() - t0
    total = sum(phases.values())
    print(f"reading family: {len(names)} studies, warm kernels; load average {load0:.1f} at "
          f"the start, {os.getloadavg()[0]:.1f} at the end")
    print(f"{'study':<20}{'missions':>9}{'run s':>8}{'missions s':>12}{'Ray wait s':>12}"
          f"{'fixed s':>9}  content_sha256")
    fixed = []
    for n, m in manifests.items():
        ex = m.get("execution", {})
        nan = float("nan")
        wall, busy = ex.get("wall_s", nan), ex.get("missions_wall_s", nan)
        wait = ex.get("ray_wait_wall_s", 0.0)
        fixed.append(wall - busy - wait - ex.get("compile_wall_s", 0.0) + catalog[n])
        print(f"{n:<20}{ex.get('missions_run', 0):>9}{wall:>8.1f}{busy:>12.1f}{wait:>12.2f}"
              f"{fixed[-1]:>9.2f}  {m['content_sha256'][:16]}")
    starts = errs["run"].count("Started a local Ray instance")
    outside = phases["run"] - sum(m.get("execution", {}).get("wall_s", 0.0)
                                  for m in manifests.values())
    print(f"the run command: {outside:.1f} s outside its studies (imports, configs, Ray's stop); "
          f"{starts} local Ray instance(s) started")
    print("   ".join(f"{k} {v:.1f} s" for k, v in phases.items())
          + f"   total {total:.1f} s = {total / 60:.2f} min")
    print(f"issue 27: make study's commands {total:.1f} s (target <= {TARGET_S:.0f} s: "
          f"{_met(total <= TARGET_S)}); one Ray session ({starts} started: "
          f"{_met(starts == 1)}); largest fixed cost of a study {max(fixed):.2f} s (target <= "
          f"{FIXED_TARGET_S} s: {_met(max(fixed) <= FIXED_TARGET_S)})")


if __name__ == "__main__":
    main()
