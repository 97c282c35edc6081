"""Issue 27's defect: the numba kernel cache is found the same way however the project is started.
`make install` warms build/numba-cache; a command started directly (`.venv/bin/python -m
pipeline run ...`, no NUMBA_CACHE_DIR in its environment) must read that folder too, as must its
Ray workers and a plugin mission's own process (planner/kernel_cache.py); a folder the user
names still wins."""

from __future__ import annotations

import json
import subprocess
import sys

from hostile import ENV, ROOT

PROJECT_CACHE = ROOT / "build" / "numba-cache"

# What a process sees once it has imported the project: the variable, numba's own setting, the
# folder of one kernel's cache files and the warm-up stamp's path
PROBE = """
import json, os, sys
import pipeline.worker  # what a Ray worker imports first
import numba.core.config
from numba.core.registry import CPUDispatcher
from pipeline import warm
from planner import kernel
compiled = next(f for f in vars(kernel).values() if isinstance(f, CPUDispatcher))
print(json.dumps({"env": os.environ.get("NUMBA_CACHE_DIR"),
                  "numba": numba.core.config.CACHE_DIR,
                  "kernel": compiled._cache._cache_path,
                  "stamp": str(warm._stamp_path())}))
"""

# A driver that starts a local Ray instance and asks a worker, and a plugin mission's process
# (pipeline.isolated), which cache folder they see
FANOUT = """
import json, os
import ray
from pipeline import isolated
from pipeline.ray_session import LOCAL_RAY_ENV

def seen():
    import numba.core.config
    import pipeline.worker  # noqa: F401
    return os.environ.get("NUMBA_CACHE_DIR"), numba.core.config.CACHE_DIR

for k, v in LOCAL_RAY_ENV.items():
    os.environ.setdefault(k, v)
ray.init(address="local", num_cpus=1, include_dashboard=False, log_to_driver=False,
         object_store_memory=80 * 2**20)
try:
    local = ray.get(ray.remote(seen).remote())
    # a node started without the variable (a cluster's `ray start`): the worker's own import
    # of the project chooses the folder
    bare = ray.get(ray.remote(seen).options(
        runtime_env={"env_vars": {"NUMBA_CACHE_DIR": ""}}).remote())
finally:
    ray.shutdown()
child = isolated.run("probe", (os.getenv, ("NUMBA_CACHE_DIR",)), 120)
print(json.dumps({"local": local, "bare": bare, "isolated": child}))
"""


def _run(code: str, **env_change: str | None) -> dict:
    env = {k: v for k, v in {**ENV, **env_change}.items() if v is not None}
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_a_process_without_numba_cache_dir_finds_the_projects_cache():
    seen = _run(PROBE, NUMBA_CACHE_DIR=None)
    assert seen["env"] == seen["numba"] == str(PROJECT_CACHE)
    assert seen["kernel"].startswith(str(PROJECT_CACHE))
    assert seen["stamp"] == str(PROJECT_CACHE / "quadmvo-warm.json")


def test_a_folder_the_user_names_still_wins(tmp_path):
    seen = _run(PROBE, NUMBA_CACHE_DIR=str(tmp_path / "mine"))
    assert seen["env"] == seen["numba"] == str(tmp_path / "mine")
    assert seen["kernel"].startswith(str(tmp_path / "mine"))


def test_ray_workers_and_plugin_processes_find_the_projects_cache():
    seen = _run(FANOUT, NUMBA_CACHE_DIR=None)
    assert seen["local"] == [str(PROJECT_CACHE)] * 2
    assert seen["bare"] == [str(PROJECT_CACHE)] * 2
    assert seen["isolated"] == str(PROJECT_CACHE)
