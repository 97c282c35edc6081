"""Where numba keeps the compiled kernels: one folder, found the same way however the project is
started (``make``, ``.venv/bin/python -m pipeline ...``, a Ray worker on any node, a plugin's
own process, the test suite).

numba reads ``NUMBA_CACHE_DIR`` when it is imported and again before each compilation, and each
kernel keeps the folder it saw when it was decorated; unset, it caches beside the sources.  So
this module, imported first by ``planner``, ``dynamics`` and ``pipeline`` (their
``__init__``), sets the variable before any kernel is decorated, unless the user's environment
already sets it:

* a checkout (an editable install, ``make install``): the repository's ``build/numba-cache``,
  the folder ``make install``'s warm-up fills;
* an installed package (no ``pyproject.toml`` beside the packages): a folder of the user's
  cache, ``$XDG_CACHE_HOME/quadmvo`` (``~/.cache/quadmvo``), one per installation, so two
  environments of different versions do not empty each other's kernels (pipeline.warm keeps
  one version of the kernel sources per folder).

Child processes inherit the variable (a local Ray instance's workers, ``pipeline.isolated``'s
children, a benchmark's subprocesses); a worker on another node of a cluster sets it from its
own installation when it imports the project.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

VARIABLE = "NUMBA_CACHE_DIR"
PROJECT = Path(__file__).resolve().parent.parent


def default_folder() -> Path | None:
    """The kernel cache of this installation when the environment names none (None: an
    installed package and no home folder to put it in)."""
    if (PROJECT / "pyproject.toml").is_file():  # a checkout: the packages are the repository's
        return PROJECT / "build" / "numba-cache"
    try:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    except RuntimeError:  # Path.home(): no HOME and no password entry
        return None
    install = hashlib.sha256(str(PROJECT).encode()).hexdigest()[:12]
    return base / "quadmvo" / f"numba-cache-{install}"


def choose() -> str:
    """Set ``NUMBA_CACHE_DIR`` to :func:`default_folder` unless it is set; return the folder.
    A numba imported before this ran re-reads the variable (only kernels decorated after
    this use it).  ``""`` when no folder can be named (numba then caches beside the sources)."""
    if not os.environ.get(VARIABLE):
        folder = default_folder()
        if folder is None:  # numba's own default, beside the sources
            return ""
        os.environ[VARIABLE] = str(folder)
        config = getattr(sys.modules.get("numba.core.config"), "reload_config", None)
        if config is not None:
            config()
    return os.environ[VARIABLE]


choose()
