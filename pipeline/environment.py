"""The environment of a child process that runs the project (``python -m pipeline ...``, a
benchmark's or a test's subprocess): the parent's, with the settings the Makefile exports for
reproducible runs (docs/pipeline.md): a local Ray on loopback addresses with no usage report,
one BLAS thread (Ray sets one in its workers; a serial run matches it) and a fixed hash seed.
The kernel cache (``NUMBA_CACHE_DIR``) is the parent's, so a child reuses its compiled kernels.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

from pipeline.ray_session import LOCAL_RAY_ENV

REPRODUCIBLE_ENV: dict[str, str] = {**LOCAL_RAY_ENV, "MKL_NUM_THREADS": "1",
                                    "PYTHONHASHSEED": "0"}


def child_env(extra: Mapping[str, str] | None = None) -> dict[str, str]:
    """``os.environ`` with :data:`REPRODUCIBLE_ENV` over it, then ``extra`` (a test hook, a
    kernel cache of its own) over both: the ``env`` of a subprocess."""
    return {**os.environ, **REPRODUCIBLE_ENV, **(extra or {})}
