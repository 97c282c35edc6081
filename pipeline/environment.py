"""The environment of a child process that runs the project (``python -m pipeline ...``, a
benchmark's or a test's subprocess): the parent's, with the settings the Makefile exports for
reproducible runs (docs/pipeline.md): a local Ray on loopback addresses with no usage report,
one BLAS thread (Ray sets one in its workers; a serial run matches it) and a fixed hash seed.
The kernel cache (``NUMBA_CACHE_DIR``) is the parent's, so a child reuses its compiled kernels:
the user's, or the one the project chose when it was imported (planner.kernel_cache);
:func:`check_kernel_cache` refuses one that cannot be a folder, naming the variable.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from configmodel import ConfigError
from pipeline.ray_session import LOCAL_RAY_ENV
from planner.kernel_cache import VARIABLE as CACHE_VARIABLE
from planner.kernel_cache import default_folder

REPRODUCIBLE_ENV: dict[str, str] = {**LOCAL_RAY_ENV, "MKL_NUM_THREADS": "1",
                                    "PYTHONHASHSEED": "0"}


def child_env(extra: Mapping[str, str] | None = None) -> dict[str, str]:
    """``os.environ`` with :data:`REPRODUCIBLE_ENV` over it, then ``extra`` (a test hook, a
    kernel cache of its own) over both: the ``env`` of a subprocess."""
    return {**os.environ, **REPRODUCIBLE_ENV, **(extra or {})}


def check_kernel_cache() -> Path | None:
    """The kernel cache folder ``NUMBA_CACHE_DIR`` names, made if missing (None when unset,
    which happens only when planner.kernel_cache could name no folder: numba caches beside
    the sources).  A path that cannot be a writable folder is one ConfigError line naming
    the variable and the path (and saying when it is the project's default, for a user who
    never set it): otherwise ``run`` failed on the path alone (``/proc/nope: No such file or
    directory``) and ``mission`` silently cached its kernels beside the sources instead,
    where pipeline.warm cannot keep them fresh."""
    folder = os.environ.get(CACHE_VARIABLE)
    if not folder:
        return None
    path = Path(folder)
    where = f"{CACHE_VARIABLE}={folder}"
    unset = ", or unset it"
    if path == default_folder():
        where, unset = f"{where} (the project's default)", ""
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{where}: not a folder; point {CACHE_VARIABLE} at a writable "
                          f"folder for the compiled kernels{unset}")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"{where}: cannot make the kernel cache folder ({e.strerror or e}); "
                          f"point {CACHE_VARIABLE} at a writable folder{unset}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ConfigError(f"{where}: the kernel cache folder is not writable; point "
                          f"{CACHE_VARIABLE} at a writable folder{unset}")
    return path
