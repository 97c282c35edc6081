"""One content hash whatever code paths the CPU's libraries pick (integration; issue 26).

numpy dispatches float64 functions by SIMD level, OpenBLAS picks its kernels by core type and
glibc's libm has an FMA and a plain build of every function; any of them reaching a mission
moves a last bit and then a plan.  Here a small study that exercises every kernel (all
built-in algorithms, accelerating spheres, the wait and resolve fallbacks, the flight) runs in
subprocesses under the machine's default and under each forced setting, and every run must
give the same ``content_sha256``: the one tests/data/golden_hashes.toml records.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"
GOLDEN = DATA / "golden_hashes.toml"
CONFIG = "tests/data/dispatch.toml"

# every x86-64 machine has the baseline numpy requires (X86_V2): dispatch pinned to it; libm
# without FMA (what a CPU without it runs); OpenBLAS's kernels for a core without AVX
FORCED = {
    "numpy-baseline": {"NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"},
    "libm-no-fma": {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA"},
    "openblas-prescott": {"OPENBLAS_CORETYPE": "Prescott"},
}


def golden() -> dict[str, dict]:
    """The committed table: config path -> {content_sha256, ...}."""
    table = tomllib.loads(GOLDEN.read_text(encoding="utf-8"))
    return {entry["config"]: entry for entry in table["study"]}


def run_study(config: str, out: Path, **env: str) -> dict:
    """``python -m pipeline run CONFIG --executor serial`` in a fresh interpreter; its
    manifest."""
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline", "run", config, "--executor", "serial",
         "--out", str(out)],
        cwd=ROOT, capture_output=True, text=True, timeout=900,
        env={**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", **env})
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads((out / "manifest.json").read_text())


@pytest.fixture(scope="module")
def default_run(tmp_path_factory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("default") / "study"
    return out, run_study(CONFIG, out)


def test_the_study_exercises_every_kernel(default_run):
    """What the hash covers: every algorithm, an accelerating sphere, both fallbacks (a wait
    that found a feasible waypoint, and steps where the waits and the re-solves found none)."""
    import pyarrow.parquet as pq

    root, manifest = default_run
    assert set(manifest["config"]["algorithms"]) == {"momvo", "mssa", "mogwo", "mopso",
                                                     "nsga2", "random"}
    assert any(any(any(row) for row in sc["accel_kmps2"])
               for sc in manifest["scenarios"].values())
    fallbacks = set()
    for rel in manifest["files"]:
        if rel.startswith("tables/steps/"):
            fallbacks |= set(pq.read_table(root / rel, columns=["fallback"])["fallback"]
                             .to_pylist())
    # with fallback = [wait, resolve], a least_violation step has run both strategies out
    assert {"wait", "least_violation"} <= fallbacks, fallbacks


@pytest.mark.parametrize("setting", sorted(FORCED))
def test_a_forced_dispatch_setting_gives_the_same_hash(setting, default_run, tmp_path):
    forced = run_study(CONFIG, tmp_path / "study", **FORCED[setting])
    recorded = forced["machine"]["dispatch_env"]  # the manifest says what was forced
    assert {k: recorded.get(k) for k in FORCED[setting]} == FORCED[setting]
    assert forced["content_sha256"] == default_run[1]["content_sha256"]


def test_the_hash_is_the_golden_one(default_run):
    assert default_run[1]["content_sha256"] == golden()[CONFIG]["content_sha256"]


def test_the_forced_settings_are_in_force():
    """The settings above really change what runs (else the test could not fail): numpy's
    float64 exp leaves its AVX2 loop, OpenBLAS reports another core."""
    probe = ("from pipeline import machine; import json; "
             "from numpy._core import _multiarray_umath as m; "
             "print(json.dumps([m.__cpu_targets_info__['exp']['dd']['current'], "
             "machine.blas()['core']]))")

    def ask(**env):
        out = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True,
                             text=True, check=True, env={**os.environ, **env})
        return json.loads(out.stdout)

    default = ask()
    if default[0].startswith("baseline"):
        pytest.skip("this CPU runs numpy's baseline already: nothing to force")
    assert ask(**FORCED["numpy-baseline"])[0].startswith("baseline")
    if default[1] is not None:  # (OpenBLAS names the kernels it took for Prescott "Katmai")
        assert ask(**FORCED["openblas-prescott"])[1] not in (None, default[1])
