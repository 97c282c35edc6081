"""The machine a study ran on, for its manifest: what could move a result's last bit.

None of it enters ``content_sha256``: the missions compute with CPU-independent arithmetic
(planner.fpmath; no BLAS, LAPACK or CPU-dispatched numpy function on a mission's path,
docs/reproducibility.md), so two machines that differ here give the same hash.  The facts say
which machine it was when a comparison is needed: the CPU model, the SIMD features numpy found
(and any it was told to ignore), the BLAS library and the kernel core it chose, numba's target
CPU, the C library and the dispatch settings in the environment.
"""

from __future__ import annotations

import ctypes
import functools
import os
import platform
from pathlib import Path
from typing import Any

# the variables that force a dispatch choice, recorded when set
DISPATCH_ENV = ("NPY_DISABLE_CPU_FEATURES", "NPY_ENABLE_CPU_FEATURES", "OPENBLAS_CORETYPE",
                "GLIBC_TUNABLES", "NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES",
                "NUMBA_DISABLE_INTEL_SVML")
# OpenBLAS's "which kernels did you pick" call, by the names its builds export
_CORENAME_SYMBOLS = ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename",
                     "openblas_get_corename64_", "openblas_get_corename")


def cpu_model() -> str:
    """The CPU's model name (Linux's /proc/cpuinfo), else what the platform module says."""
    try:
        for line in Path("/proc/cpuinfo").read_text(errors="replace").splitlines():
            if line.startswith("model name"):
                return line.partition(":")[2].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def numpy_simd() -> dict[str, Any]:
    """numpy's SIMD baseline and the dispatch targets it found and did not find."""
    from numpy._core import _multiarray_umath as umath

    features = umath.__cpu_features__
    dispatch = list(umath.__cpu_dispatch__)
    return {"baseline": list(umath.__cpu_baseline__),
            "found": [f for f in dispatch if features.get(f)],
            "not_found": [f for f in dispatch if not features.get(f)]}


def blas() -> dict[str, str | None]:
    """numpy's BLAS library and, for OpenBLAS, the core its kernels were chosen for."""
    import numpy as np

    try:
        name = np.show_config(mode="dicts")["Build Dependencies"]["blas"].get("name")
    except (KeyError, TypeError, AttributeError):
        name = None
    return {"library": name, "core": _openblas_core()}


def _openblas_core() -> str | None:
    import numpy as np

    libs = Path(np.__file__).resolve().parent.parent / "numpy.libs"
    for lib in sorted(libs.glob("lib*openblas*.so*")) if libs.is_dir() else ():
        try:
            handle = ctypes.CDLL(str(lib))  # the copy numpy loaded: the same handle
        except OSError:
            continue
        for symbol in _CORENAME_SYMBOLS:
            fn = getattr(handle, symbol, None)
            if fn is not None:
                fn.restype = ctypes.c_char_p
                value = fn()
                return value.decode(errors="replace").strip() if value else None
    return None


def numba_target() -> dict[str, Any]:
    """The CPU numba compiles for (its name and features unless the environment pins them) and
    whether it vectorises math calls with Intel's SVML."""
    import llvmlite.binding as llvm
    from numba.core import config

    return {"cpu_name": config.CPU_NAME or llvm.get_host_cpu_name(),
            "cpu_features_pinned": config.CPU_FEATURES, "svml": bool(config.USING_SVML)}


@functools.cache
def facts() -> dict[str, Any]:
    """Everything above, once per process."""
    libc, libc_version = platform.libc_ver()
    return {
        "cpu_model": cpu_model(),
        "arch": platform.machine(),
        "system": platform.system(),
        "libc": f"{libc} {libc_version}".strip() or None,
        "numpy_simd": numpy_simd(),
        "blas": blas(),
        "numba": numba_target(),
        "dispatch_env": {k: os.environ[k] for k in DISPATCH_ENV if k in os.environ},
    }
