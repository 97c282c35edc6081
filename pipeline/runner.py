"""Run a study: skip complete missions, fan the rest out (Ray or in-process), write as they land.

Workers compute and return tables; only this driver writes.  A mission that raises is recorded
under ``DIR/failed/`` with its error and the others go on.  At the end the driver writes the
manifest (resolved config and scenarios, versions, per-file digests, ``content_sha256``) and
rebuilds the DuckDB catalog.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from pipeline import store
from pipeline.catalog import build_catalog
from pipeline.config import StudyConfig
from pipeline.tasks import MissionSpec, mission_specs, run_mission
from planner.optimizers import REGISTRY, plugins
from planner.world import ConfigError

LOCAL_RAY_ENV = {
    "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",  # node IP 127.0.0.1: loopback-only listeners
    "RAY_AUTH_MODE": "disabled",  # explicit; a shared cluster sets 'token' itself
    "RAY_USAGE_STATS_ENABLED": "0",
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
}
VERSIONED = ("numpy", "scipy", "pyarrow", "duckdb", "numba", "ray", "pandas", "matplotlib")


@dataclass
class RunSummary:
    total: int
    skipped: int
    done: int
    failed: list[tuple[str, str]]
    wall_s: float
    content_sha256: str
    missions_wall_s: float = 0.0  # first submission to last result (no executor start or stop)


class Progress:
    """Missions done / total, rate and time left, on one line of stderr."""

    def __init__(self, total: int, stream=sys.stderr):
        self.total, self.done, self.stream = total, 0, stream
        self.t0 = time.perf_counter()
        self.t_last = self.t0
        self.tty = hasattr(stream, "isatty") and stream.isatty()
        self.last_print = -1.0

    def start(self) -> None:
        """The executor is up: rates count from here."""
        self.t0 = self.t_last = time.perf_counter()

    def step(self, label: str = "") -> None:
        self.done += 1
        now = self.t_last = time.perf_counter()
        if not self.tty and self.done != self.total and now - self.last_print < 5.0:
            return
        self.last_print = now
        elapsed = now - self.t0
        rate = self.done / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else 0.0
        width = 24
        fill = int(width * self.done / max(self.total, 1))
        line = (f"[{'#' * fill}{'.' * (width - fill)}] {self.done}/{self.total} missions  "
                f"{rate:.2f}/s  {int(left) // 60}:{int(left) % 60:02d} left  {label}")
        if self.tty:
            print(f"\r{line:<100}", end="", file=self.stream, flush=True)
            if self.done == self.total:
                print(file=self.stream)
        else:
            print(line, file=self.stream, flush=True)


def _failure_path(root: Path, spec: MissionSpec) -> Path:
    s, a, r = spec.key
    return root / "failed" / f"{s}__{a}__run={r:03d}.json"


def mission_with_digests(spec: MissionSpec) -> tuple[dict, dict[str, str]]:
    """``run_mission`` plus each table's content digest, computed where the mission ran."""
    tables = run_mission(spec)
    return tables, {name: store.table_digest(t) for name, t in tables.items()}


def _record(root: Path, spec: MissionSpec, result=None, error: str | None = None,
            digests: dict[str, str] | None = None) -> None:
    fail = _failure_path(root, spec)
    if error is None:
        tables, table_digests = result
        store.write_mission(root, spec.key, tables)
        rel = store.relative_paths(root, spec.key)
        digests.update({rel[t]: d for t, d in table_digests.items()})
        fail.unlink(missing_ok=True)
    else:
        fail.parent.mkdir(parents=True, exist_ok=True)
        store.write_json(fail, {"mission": spec.label, "error": error})


def _run_serial(todo: list[MissionSpec], root: Path, progress: Progress,
                digests: dict[str, str]) -> list:
    failed = []
    for spec in todo:
        try:
            result = mission_with_digests(spec)
        except Exception as e:  # a failed mission must not stop the study
            failed.append((spec.label, f"{type(e).__name__}: {e}"))
            _record(root, spec, error=failed[-1][1])
        else:
            _record(root, spec, result, digests=digests)
        progress.step(spec.label)
    return failed


def _run_ray(todo: list[MissionSpec], root: Path, progress: Progress, workers: int,
             address: str | None, digests: dict[str, str]) -> list:
    if address is None:
        for k, v in LOCAL_RAY_ENV.items():
            os.environ.setdefault(k, v)
    import ray

    if address:
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    else:
        ray.init(address="local", num_cpus=workers, include_dashboard=False,
                 log_to_driver=False, object_store_memory=512 * 2**20)
    failed = []
    progress.start()
    try:
        remote = ray.remote(max_retries=3, num_cpus=1)(mission_with_digests)
        pending = {remote.remote(spec): spec for spec in todo}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=60)
            for ref in ready:
                spec = pending.pop(ref)
                try:
                    result = ray.get(ref)
                except Exception as e:  # RayTaskError wraps the mission's own exception
                    cause = getattr(e, "cause", None) or e
                    failed.append((spec.label, f"{type(cause).__name__}: {cause}"))
                    _record(root, spec, error=failed[-1][1])
                else:
                    _record(root, spec, result, digests=digests)
                progress.step(spec.label)
    finally:
        ray.shutdown()
    return failed


def _git_commit() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                             cwd=Path(__file__).resolve().parent, timeout=10)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def versions() -> dict[str, str]:
    out = {"python": sys.version.split()[0]}
    for pkg in VERSIONED:
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "missing"
    return out


def write_manifest(cfg: StudyConfig, root: Path, specs: list[MissionSpec],
                   digests: dict[str, str]) -> str:
    """Write ``manifest.json`` from every run file's digest; returns ``content_sha256``.

    ``complete`` says whether every mission of the config is in the store; a partial study
    still gets a manifest, so the report can say what is missing.
    """
    content = store.combine(digests)
    complete = all(store.is_complete(root, s.key) for s in specs)
    scenarios = {s.scenario.id: s.scenario for s in specs}
    store.write_json(root / "manifest.json", {
        "study": cfg.name,
        "config": cfg.to_dict(),
        "config_file": cfg.source,
        "scenarios": {sid: sc.to_dict() for sid, sc in sorted(scenarios.items())},
        "missions": len(specs),
        "complete": complete,
        "versions": versions(),
        "git_commit": _git_commit(),
        "plugins": plugins.records(cfg.algorithms, REGISTRY),  # spec, source hash (provenance)
        "files": digests,
        "content_sha256": content,
    })
    return content


def check_complete(root: Path, specs: list[MissionSpec]) -> tuple[list, dict[str, str]]:
    """Digest the files of every complete mission: those that no longer match the manifest
    (or do not read) are returned as damaged, the digests of the sound ones as a dict."""
    manifest = store.read_manifest(root) or {}
    known = manifest.get("files", {})
    bad, digests = [], {}
    for spec in specs:
        if not store.is_complete(root, spec.key):
            continue
        found = {}
        for rel in store.relative_paths(root, spec.key).values():
            try:
                found[rel] = store.file_digest(root / rel)
            except Exception:  # truncated or not Parquet at all
                break
            if rel in known and known[rel] != found[rel]:
                break
        else:
            digests.update(found)
            continue
        bad.append(spec)
    return bad, digests


def run_study(cfg: StudyConfig, out: Path, executor: str = "ray", workers: int = 2,
              ray_address: str | None = None, stream=sys.stderr) -> RunSummary:
    """Run every mission of ``cfg`` that is not complete in ``out``; return a summary."""
    t0 = time.perf_counter()
    root = Path(out)
    previous = store.read_manifest(root)
    if previous is not None and previous.get("config") != cfg.to_dict():
        raise ConfigError(f"{root}: holds the study {previous.get('study')!r} of another config; "
                          "choose another --out (or delete the folder)")
    if previous is not None and previous.get("git_commit") not in (None, _git_commit()):
        print(f"warning: {root} was started at commit {str(previous['git_commit'])[:10]}; "
              "missions already there are kept, new ones use the current code", file=stream)
    root.mkdir(parents=True, exist_ok=True)
    swept = store.sweep_tmp(root)
    specs = mission_specs(cfg)
    damaged, digests = check_complete(root, specs)
    for spec in damaged:
        print(f"redoing {spec.label}: its files do not match the manifest", file=stream)
        store.remove_mission(root, spec.key)
    todo = [s for s in specs if not store.is_complete(root, s.key)]
    skipped = len(specs) - len(todo)
    print(f"study {cfg.name}: {len(specs)} missions, {skipped} already complete, "
          f"{len(todo)} to run ({executor}"
          f"{', ' + str(workers) + ' workers' if executor == 'ray' and not ray_address else ''})"
          + (f"; swept {swept} stray temp files" if swept else ""), file=stream)
    progress = Progress(len(todo), stream)
    try:
        if not todo:
            failed = []
        elif executor == "serial":
            failed = _run_serial(todo, root, progress, digests)
        else:
            failed = _run_ray(todo, root, progress, workers, ray_address, digests)
    finally:  # an interrupted study still says what it holds
        content = write_manifest(cfg, root, specs, digests)
        build_catalog(root)
    return RunSummary(len(specs), skipped, len(todo) - len(failed), failed,
                      time.perf_counter() - t0, content, progress.t_last - progress.t0)

