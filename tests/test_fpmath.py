"""planner.fpmath: close to the C library's functions, and the same bits however it runs.

The oracle for accuracy is Python's ``math`` (the C library, within an ulp of the true value);
the oracle for reproducibility is the same functions run as plain Python (``NUMBA_DISABLE_JIT``)
and under a C library forced onto its other code path (glibc without FMA), in subprocesses:
every result must be the same double.
"""

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from planner import fpmath

RNG = np.random.default_rng(26)
CASES = {  # name: (ours, the C library's, arguments)
    "sin": (fpmath.sin, math.sin, RNG.uniform(-60.0, 60.0, 4000)),
    "cos": (fpmath.cos, math.cos, RNG.uniform(-60.0, 60.0, 4000)),
    "tan": (fpmath.tan, math.tan, RNG.uniform(-1.5, 1.5, 4000)),
    "atan": (fpmath.atan, math.atan,
             RNG.choice([-1.0, 1.0], 4000) * 10 ** RNG.uniform(-9, 9, 4000)),
    "asin": (fpmath.asin, math.asin, RNG.uniform(-1.0, 1.0, 4000)),
    "acos": (fpmath.acos, math.acos, np.concatenate([RNG.uniform(-1.0, 1.0, 3000),
                                                     1.0 - 10 ** RNG.uniform(-15, -1, 1000)])),
    "exp": (fpmath.exp, math.exp, RNG.uniform(-740.0, 709.0, 4000)),
    "log": (fpmath.log, math.log, np.concatenate([10 ** RNG.uniform(-300, 300, 3000),
                                                  1.0 + RNG.uniform(-0.3, 0.3, 1000)])),
}
ULPS = {"sin": 1, "cos": 1, "tan": 3, "atan": 1, "asin": 2, "acos": 2, "exp": 1, "log": 1}


def ulp_error(got: float, want: float) -> float:
    return 0.0 if got == want else abs(got - want) / math.ulp(want)


@pytest.mark.parametrize("name", sorted(CASES))
def test_within_a_few_ulp_of_the_c_library(name):
    ours, theirs, xs = CASES[name]
    worst = max(ulp_error(ours(float(x)), theirs(float(x))) for x in xs)
    assert worst <= ULPS[name]


def test_atan2_in_every_quadrant_and_at_the_signed_zeros_and_infinities():
    ys, xs = RNG.uniform(-5, 5, 3000), RNG.uniform(-5, 5, 3000)
    errors = [ulp_error(fpmath.atan2(y, x), math.atan2(y, x)) for y, x in zip(ys, xs, strict=True)]
    assert max(errors) <= 2
    special = [0.0, -0.0, 1.0, -1.0, math.inf, -math.inf]
    for y in special:
        for x in special:
            got, want = fpmath.atan2(y, x), math.atan2(y, x)
            assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), (y, x)
    assert math.isnan(fpmath.atan2(math.nan, 1.0)) and math.isnan(fpmath.atan2(1.0, math.nan))


def test_pow_for_the_optimizers_exponents():
    """exp(y log x): a few ulp where ``|y log x|`` is small, as in the schedules and grids."""
    for x, y in zip(RNG.uniform(0.0, 20.0, 3000), RNG.uniform(-3.0, 3.0, 3000),
                    strict=True):
        assert ulp_error(fpmath.pow(x, y), math.pow(x, y)) <= 16
    assert fpmath.pow(0.0, 2.0) == 0.0 and fpmath.pow(0.0, -1.0) == math.inf
    assert fpmath.pow(5.0, 0.0) == 1.0 and fpmath.pow(1.0, math.nan) == 1.0
    assert fpmath.pow(-2.0, 3.0) == pytest.approx(-8.0, rel=1e-15)
    assert math.isnan(fpmath.pow(-2.0, 0.5))


def test_edges():
    assert fpmath.exp(0.0) == 1.0 and fpmath.log(1.0) == 0.0
    assert fpmath.exp(710.0) == math.inf and fpmath.exp(-746.0) == 0.0
    assert fpmath.log(0.0) == -math.inf and math.isnan(fpmath.log(-1.0))
    assert fpmath.log(5e-324) == pytest.approx(math.log(5e-324), rel=1e-15)
    assert fpmath.acos(1.0) == 0.0 and fpmath.acos(-1.0) == math.pi
    assert fpmath.asin(1.0) == math.pi / 2 and math.isnan(fpmath.acos(1.0 + 1e-15))
    assert fpmath.sincos(0.0) == (0.0, 1.0) and math.isnan(fpmath.sin(math.inf))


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

