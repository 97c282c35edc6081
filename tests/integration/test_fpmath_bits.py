"""planner.fpmath gives the same bits however it runs: compiled, as plain Python
(``NUMBA_DISABLE_JIT``) and under a C library forced onto its other code path (glibc without
FMA), each in a subprocess; and the same probe over ``math`` does move there, so the check can
fail.  The accuracy half is tests/test_fpmath.py."""

import os
import subprocess
import sys

import pytest

PROBE = """
import hashlib, struct, sys
import numpy as np
from planner import fpmath
rng = np.random.default_rng(5)
xs = [float(x) for x in rng.uniform(-30.0, 30.0, 3000)]
us = [float(x) for x in rng.uniform(-1.0, 1.0, 3000)]
h = hashlib.sha256()
for x, u in zip(xs, us):
    for v in (*fpmath.sincos(x), fpmath.tan(x), fpmath.atan(x), fpmath.atan2(u, x),
              fpmath.asin(u), fpmath.acos(u), fpmath.exp(x), fpmath.log(abs(x)),
              fpmath.pow(abs(x), u)):
        h.update(struct.pack("<d", v))
print(h.hexdigest())
"""


def _probe(**env) -> str:
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                         env={**os.environ, **env}, timeout=600, check=True)
    return out.stdout.strip()


def test_compiled_interpreted_and_any_libm_path_give_the_same_bits():
    compiled = _probe()
    assert _probe(NUMBA_DISABLE_JIT="1") == compiled  # plain Python floats
    assert _probe(GLIBC_TUNABLES="glibc.cpu.hwcaps=-AVX2,-FMA") == compiled  # no libm inside


def test_the_probe_sees_what_the_c_library_does_differently():
    """The check above can fail: the same probe over ``math`` moves when glibc drops FMA (on a
    glibc x86-64 machine with FMA; elsewhere there is nothing to force)."""
    if not sys.platform.startswith("linux") or "fma" not in _cpu_flags():
        pytest.skip("needs glibc on an x86-64 CPU with FMA to force libm's other path")
    code = PROBE.replace("from planner import fpmath", "import math as fpmath").replace(
        "*fpmath.sincos(x)", "fpmath.sin(x), fpmath.cos(x)")
    run = [sys.executable, "-c", code]
    default = subprocess.run(run, capture_output=True, text=True, check=True).stdout
    forced = subprocess.run(run, capture_output=True, text=True, check=True, env={
        **os.environ, "GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA"}).stdout
    assert default != forced


def _cpu_flags() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            return next((line for line in fh if line.startswith("flags")), "")
    except OSError:
        return ""

