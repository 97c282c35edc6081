"""Optional numba compilation with one source for both engines.

`maybe_njit` compiles a function with ``numba.njit`` when numba imports and the environment
variable ``QUADMVO_NO_JIT`` is unset (or "0"); otherwise it returns the function unchanged, so the
very same source runs as plain Python.  The decision is taken once, at import time: set the
variable before importing `dynamics` (tests run the pure-Python engine in a subprocess).

Compiled functions use ``cache=True``; numba reads its cache folder from ``NUMBA_CACHE_DIR`` (the
Makefile points it at ``build/numba-cache``), so no path is written here.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from typing import Any

_DISABLED = os.environ.get("QUADMVO_NO_JIT", "").strip() not in ("", "0")

try:  # numba is a declared dependency, but the fallback keeps the package usable without it
    import numba as _numba
except ImportError:  # pragma: no cover - exercised only on machines without numba
    _numba = None

#: True when kernels are compiled by numba, False when they run as plain Python.
JIT_ENABLED: bool = _numba is not None and not _DISABLED

# error_model="numpy": a division by zero gives inf/nan instead of raising, as plain numpy
# would; the kernels guard their divisions anyway, and skipping the check makes loops faster.
_DEFAULTS: dict[str, Any] = {"cache": True, "error_model": "numpy"}


def maybe_njit(fn: Callable | None = None, **options: Any) -> Callable:
    """Decorate ``fn`` with ``numba.njit(cache=True, **options)`` if JIT is enabled, else no-op.

    Usable bare (``@maybe_njit``) or with options (``@maybe_njit(inline="always")``).
    """

    def wrap(f: Callable) -> Callable:
        if not JIT_ENABLED:
            return f
        return _numba.njit(**{**_DEFAULTS, **options})(f)

    return wrap(fn) if fn is not None else wrap


if JIT_ENABLED:
    from llvmlite import ir as _ir
    from numba import types as _types
    from numba.core import cgutils as _cgutils
    from numba.extending import intrinsic as _intrinsic

    @_intrinsic
    def _read_cycle_counter(typingctx):
        def codegen(context, builder, signature, args):
            fn = _cgutils.get_or_insert_function(
                builder.module, _ir.FunctionType(_ir.IntType(64), []), "llvm.readcyclecounter")
            return builder.call(fn, [])

        return _types.int64(), codegen

    @_numba.njit(cache=True)
    def cycle_counter():
        """The CPU's cycle counter (x86 ``rdtsc``): a clock for the profiling builds that costs
        a few ns, where a system clock call would cost more than the phases it times."""
        return _read_cycle_counter()

else:
    cycle_counter = time.perf_counter_ns  # the plain-Python engine: nanoseconds will do
