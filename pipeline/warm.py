"""Compile the numba kernels once, before the fan-out, so every worker loads them from the cache.

Without this every Ray worker of a fresh clone compiles every kernel itself, at the same time
(the first paper study took twice as long as the second).  :func:`warm` flies one tiny mission
per algorithm (the study's world and flight options, a population of 4 and 2 iterations), which
compiles exactly the kernels and type signatures a real mission uses, one process per algorithm
on as many cores as there are.  numba keeps them in ``NUMBA_CACHE_DIR`` (the Makefile points it
at ``build/numba-cache``); a stamp there (the source hash and numba's version) makes a second
call for the same kind of study free.  ``make install`` runs ``python -m pipeline.warm`` with
the configs of ``make study`` (``python -m pipeline.warm [CONFIG...]``: every kind of study
they name, in one pool), so every node it installs has the cache.

The stamp also records the kernel sources the cache was filled from (:func:`fresh_cache`): a
cache of other sources is emptied before anything runs, since numba would keep stale copies of
edited kernels inside the cached kernels that call them.
"""

from __future__ import annotations

import ast
import hashlib
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from multiprocessing import get_context
from pathlib import Path

from configmodel import ConfigError
from configmodel.readfile import load_json
from pipeline import fingerprint, isolated, store
from pipeline.config import StudyConfig, load_config
from pipeline.environment import check_kernel_cache
from pipeline.tasks import MissionSpec, run_mission
from planner.optimizers import REGISTRY

STAMP = "quadmvo-warm.json"
PROJECT = Path(__file__).resolve().parent.parent
DEFAULT_CONFIG = PROJECT / "configs" / "smoke.toml"
CACHE_SUFFIXES = (".nbi", ".nbc")  # numba's index and data files
# a plugin's tiny mission may compile every kernel of a cold cache (minutes); past this it is
# ended, and the study's own missions of the plugin say what it does
PLUGIN_WARM_TIMEOUT_S = 900.0


def _stamp_path() -> Path | None:
    folder = os.environ.get("NUMBA_CACHE_DIR")
    return Path(folder) / STAMP if folder else None


def _stamp() -> dict:
    import numba

    return {"source": fingerprint.code()["source"], "numba": numba.__version__,
            "python": sys.version.split()[0]}


def _what(cfg: StudyConfig) -> str:
    """What decides which kernels a study compiles: its algorithms, variant and flight."""
    return json.dumps([sorted(cfg.algorithms), cfg.variant, cfg.flight], sort_keys=True)


def _compiles_kernels(text: bytes) -> bool:
    """The module names ``njit`` (numba's, or a wrapper such as ``maybe_njit``) in its code,
    not only in a string or a comment."""
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Name):
            name = node.id
        elif isinstance(node, ast.Attribute):
            name = node.attr
        elif isinstance(node, ast.alias):
            name = node.asname or node.name
        else:
            continue
        if "njit" in name:
            return True
    return False


def kernel_sources() -> str:
    """SHA-256 of every project module (any of ``fingerprint.PACKAGES``) that compiles numba
    kernels, byte for byte: numba keys a cached function by its own file's stamp and line
    numbers only, so even an edit to a comment of one kernel file can leave stale code in
    the cached functions of another that call it."""
    h = hashlib.sha256()
    paths = (p for pkg in fingerprint.PACKAGES for p in (PROJECT / pkg).rglob("*.py"))
    for path in sorted(paths):
        text = path.read_bytes()
        if b"njit" in text and _compiles_kernels(text):
            h.update(path.relative_to(PROJECT).as_posix().encode() + b"\0" + text)
    return h.hexdigest()


_CHECKED: set[Path] = set()  # the stamps fresh_cache has made sure of in this process


def fresh_cache() -> bool:
    """Empty ``NUMBA_CACHE_DIR`` of numba's files when another version of the kernel sources
    filled it (or none is on record), and record this one.

    numba checks a cached function against its own file only: a cached kernel keeps running
    the code it was compiled with for the kernels it calls from other files, so after an
    edit (a ``git pull``) it could compute what the old code computed, or fail.  Returns
    whether anything was removed; only numba's own files (and the stamp) are touched."""
    check_kernel_cache()  # a NUMBA_CACHE_DIR that cannot be a folder: one line naming it
    path = _stamp_path()
    if path is None:  # numba caches beside the sources: nothing of ours to manage
        return False
    if path in _CHECKED:  # once per process and folder: it runs the kernels it imported
        return False
    _CHECKED.add(path)
    sources = kernel_sources()
    data = _read()
    if data.get("kernels") == sources:
        return False
    removed = False
    found = path.parent.rglob("*") if path.parent.is_dir() else ()
    for p in sorted(found, key=lambda q: -len(q.parts)):
        if p.is_file() and p.suffix in CACHE_SUFFIXES:
            p.unlink(missing_ok=True)
            removed = True
        elif p.is_dir() and not any(p.iterdir()):
            p.rmdir()
    _write({"kernels": sources})  # no kind of study is warm for these sources yet
    return removed


def _write(data: dict) -> None:
    path = _stamp_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    with store.atomic(path) as fh:  # two drivers warming at once each write it whole
        fh.write(json.dumps(data, sort_keys=True).encode() + b"\n")


def _read() -> dict:
    path = _stamp_path()
    try:
        data = load_json(path, "kernel stamp") if path is not None else {}  # bounded
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def is_warm(cfg: StudyConfig) -> bool:
    """The cache holds this tree's kernels for this kind of study (the stamp says so)."""
    data = _read()
    return data.get("code") == _stamp() and _what(cfg) in data.get("studies", [])


def _fly_tiny(cfg: StudyConfig, algorithm: str) -> str:
    """One tiny mission of ``algorithm``; a plugin's in a process of its own (pipeline.isolated:
    it may exit, crash or hang), so the pool and this driver run built-in code only."""
    tiny = replace(cfg, pop_size=4, iterations=2, runs=1)
    spec = MissionSpec(tiny, cfg.scenario(sorted(cfg.scenarios)[0]), algorithm, 0)
    try:
        if algorithm in REGISTRY:
            run_mission(spec)
        else:
            isolated.run(algorithm, (run_mission, (spec,)), PLUGIN_WARM_TIMEOUT_S)
    except Exception as e:  # a tiny budget may fail a mission: its kernels are compiled anyway
        return f"{algorithm}: {type(e).__name__}"
    return algorithm


def warm(cfg: StudyConfig | None = None, processes: int | None = None) -> float:
    """Compile (or load) every kernel the study's missions use; returns the seconds it took,
    0 when the cache was already warm."""
    return warm_studies([cfg or load_config(DEFAULT_CONFIG)], processes)


def warm_studies(cfgs: list[StudyConfig], processes: int | None = None) -> float:
    """:func:`warm` for several studies in one pool of processes: one tiny mission per
    algorithm of every kind of study (:func:`_what`) the cache does not hold yet."""
    fresh_cache()
    kinds: dict[str, StudyConfig] = {}
    for cfg in cfgs:
        if not is_warm(cfg):
            kinds.setdefault(_what(cfg), cfg)
    if not kinds:
        return 0.0
    t0 = time.perf_counter()
    jobs = [(cfg, a) for cfg in kinds.values() for a in sorted(cfg.algorithms)]
    ours = [(cfg, a) for cfg, a in jobs if a in REGISTRY]
    n = max(1, min(processes or os.cpu_count() or 1, len(ours)))
    if n == 1:
        for cfg, a in ours:
            _fly_tiny(cfg, a)
    else:  # spawn: a fresh interpreter, not a fork of a driver that holds threads and locks
        with ProcessPoolExecutor(n, mp_context=get_context("spawn")) as pool:
            list(pool.map(_fly_tiny, *zip(*ours, strict=True)))
    for cfg, a in jobs:  # the plugins' after ours: each in its own process, one at a time
        if a not in REGISTRY:
            _fly_tiny(cfg, a)
    if _stamp_path() is not None:
        data = _read()
        studies = data.get("studies", []) if data.get("code") == _stamp() else []
        _write({**data, "code": _stamp(), "studies": sorted({*studies, *kinds})})
    return time.perf_counter() - t0


if __name__ == "__main__":
    try:
        configs = [load_config(a) for a in sys.argv[1:]] or [load_config(DEFAULT_CONFIG)]
    except ConfigError as e:
        sys.exit(f"warm: {e}")
    seconds = warm_studies(configs)
    print(f"numba kernels {'compiled and cached' if seconds else 'already cached'}"
          + (f" in {seconds:.1f} s" if seconds else "")
          + f" ({os.environ.get('NUMBA_CACHE_DIR') or 'next to the sources'})")
