"""Run a study: check what the store holds, fan the rest out (Ray or serial), write as they land.

Workers compute a mission and write its files themselves when every node sees the store
(always on one machine; ``--shared-store`` on a cluster), returning digests and small rows;
otherwise they return the tables and this driver writes them, a batch at a time with one
filesystem sync.  Either way they write under this driver's lock (pipeline.lock), and at most
a few tasks per CPU are in flight (pipeline.fanout).  Before the first mission runs the driver

1. refuses a study larger than its stated bounds (pipeline.budget) unless ``force``;
2. takes the lock, reaps the Ray processes a killed previous run left behind (pipeline.rayproc),
   refuses a file where the store needs a folder, and sweeps dead writers' temp files;
3. checks every complete mission's files (pipeline.verify.check_mission) against the inputs
   they should have been computed from (pipeline.fingerprint): sound ones are kept, damaged
   ones (altered, truncated, mixed, NaN) are removed and redone, and missions computed from
   other inputs (another protocol, an edited scenario, other code) refuse the run with one
   line naming what changed, unless ``redo``;
4. writes the manifest with the current inputs and every mission's fingerprint, so even a
   killed run leaves a record of what its files must carry.

A mission that raises is recorded under ``DIR/failed/`` with its error and the others go on.
SIGINT and SIGTERM stop the study in both executors (pipeline.signals); the manifest and the
catalog are written in any case.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

from configmodel import first_line
from pipeline import budget, fanout, fingerprint, machine, rayproc, store, warm, worker
from pipeline.catalog import build_catalog, check_root
from pipeline.config import StudyConfig
from pipeline.lock import StudyLock
from pipeline.signals import Interrupted, Interruptible, hard_deadline
from pipeline.tasks import MissionSpec, mission_specs, plan_key, run_mission
from pipeline.verify import check_mission, foreign
from pipeline.worker import Landed, Order
from planner.mission import MissionPlan
from planner.optimizers import REGISTRY, plugins
from planner.plugin_ids import algorithm_id
from planner.world import ConfigError

LOCAL_RAY_ENV = {
    "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",  # node IP 127.0.0.1: loopback-only listeners
    "RAY_AUTH_MODE": "disabled",  # explicit; a shared cluster sets 'token' itself
    "RAY_USAGE_STATS_ENABLED": "0",
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
}
VERSIONED = ("numpy", "scipy", "pyarrow", "duckdb", "numba", "ray", "pandas", "matplotlib")
RAY_CONNECT_TIMEOUT_S = 10.0  # TCP connect to --ray-address
RAY_INIT_TIMEOUT_S = {"remote": 60.0, "local": 180.0}  # ray.init, then the study gives up
TASK_RETRIES = 3  # Ray runs a mission again when its worker or node dies, up to this often


@dataclass
class RunSummary:
    total: int
    skipped: int
    done: int
    failed: list[tuple[str, str]]
    wall_s: float
    content_sha256: str
    missions_wall_s: float = 0.0  # first submission to last result (no executor start or stop)
    notes: list[str] = field(default_factory=list)  # one line each: what the run found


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


class PlanShare:
    """The plans that missions of several studies of one run have in common (tasks.plan_key):
    the first mission to run with a key plans and sends its plan back, each later one flies
    it.  The reading family's flight-pid study changes only the flight, so it flies the paper
    study's plans instead of making them again.  A plan is held until its last mission has
    been sent off; one whose mission fails is made again by the next."""

    def __init__(self, specs: Iterable[MissionSpec]) -> None:
        counts = Counter(plan_key(s) for s in specs)
        self.left = {k: n for k, n in counts.items() if n > 1}  # missions yet to fly each
        self.plans: dict[str, MissionPlan] = {}

    def take(self, spec: MissionSpec) -> tuple[MissionPlan | None, bool]:
        """For a mission about to be sent: its plan if one was made, and whether to send the
        one it makes back (a later mission flies it too)."""
        key = plan_key(spec)
        if key not in self.left:
            return None, False
        self.left[key] -= 1
        plan = self.plans.get(key)
        if not self.left[key]:
            del self.left[key]
            self.plans.pop(key, None)
        return plan, plan is None and key in self.left

    def keep(self, spec: MissionSpec, plan: MissionPlan) -> None:
        key = plan_key(spec)
        if key in self.left:
            self.plans[key] = plan


@dataclass
class _Study:
    """What the driver writes with: the folder, the missions' stamps and the digests so far."""

    root: Path
    stamps: dict[str, str]  # mission label -> fingerprint
    inputs_of: Callable[[MissionSpec], dict]  # a mission's inputs (pipeline.fingerprint)
    source: str  # the driver's source hash
    digests: dict[str, str] = field(default_factory=dict)
    plans: PlanShare | None = None  # plans shared with the other studies of this run

    def __post_init__(self):
        self.where = str(self.root.resolve())  # as a worker, in whatever folder, names it

    def stamp(self, spec: MissionSpec) -> tuple[str, str]:
        """The mission's fingerprint and its inputs as JSON text (made when needed, not kept:
        a study of 10^5 missions would hold 10^5 texts)."""
        return self.stamps[spec.label], fingerprint.canonical(self.inputs_of(spec))

    def order(self, spec: MissionSpec, executor: str, workers_write: bool) -> Order:
        fp, inputs = self.stamp(spec)
        plan, share = self.plans.take(spec) if self.plans is not None else (None, False)
        return Order(spec, fp, inputs, self.source, self.where if workers_write else None,
                     executor, time.time(), plan, share)

    def land(self, batch: list[tuple[MissionSpec, Landed | None, str | None]]) -> list:
        """Book a batch of finished missions: write what the driver must write (the tables of
        a worker that could not, failure records) with one filesystem sync for the batch, and
        take their digests.  Returns the failures as (label, error).

        The digests are taken before the batch's files are renamed into place, so a manifest
        written at an interrupt lists every mission already visible; a file the interrupt
        kept from its place is dropped from them again."""
        failed, landed = [], []
        group = store.Group(self.root)
        try:
            for spec, result, error in batch:
                if error is not None:
                    fail = _failure_path(self.root, spec)
                    fail.parent.mkdir(parents=True, exist_ok=True)
                    store.write_json(fail, {"mission": spec.label, "error": error})
                    failed.append((spec.label, error))
                    continue
                if result.tables is not None:
                    self._write(spec, result, group)
                if result.plan is not None and self.plans is not None:
                    self.plans.keep(spec, result.plan)
                landed.append((spec, result))
        except BaseException:
            group.abort()
            raise
        added = {}
        for spec, result in landed:
            rel = store.relative_paths(spec.key)
            added.update({rel[t]: d for t, d in result.digests.items()})
        self.digests.update(added)
        try:
            group.commit()
        except BaseException:
            group.abort()
            for rel in added:
                if not (self.root / rel).is_file():
                    self.digests.pop(rel, None)
            raise
        if landed and (self.root / "failed").is_dir():  # an earlier failure now landed
            for spec, _ in landed:
                _failure_path(self.root, spec).unlink(missing_ok=True)
        return failed

    def _write(self, spec: MissionSpec, result: Landed, group: store.Group) -> None:
        t0 = time.time()
        fp, inputs = self.stamp(spec)
        worker.write_files(self.root, spec.key, result.tables, fp, inputs, result.digests,
                           result.provenance, t0, group)


def _error_line(e: BaseException) -> str:
    return f"{type(e).__name__}: {first_line(e)}" if str(e).strip() else type(e).__name__


def _task_error(e: BaseException) -> str:
    """The mission's own error inside Ray's wrapper; a worker of other code says just that."""
    cause = getattr(e, "cause", None) or e
    return first_line(cause) if isinstance(cause, worker.OtherCode) else _error_line(cause)


def _run_serial(todo: list[MissionSpec], study: _Study, progress: Progress,
                sig: Interruptible) -> list:
    failed = []
    for spec in todo:
        try:  # run_mission through this module, so a test can stand a failing one in
            result = worker.execute(study.order(spec, "serial", False), run_mission)
        except Exception as e:  # a failed mission must not stop the study
            if sig.requested:  # an interrupt that landed in a compiled kernel, re-raised as
                raise Interrupted(sig.signum) from e  # something else: stop the study
            failed += study.land([(spec, None, _task_error(e))])
        else:
            failed += study.land([(spec, result, None)])
        progress.step(spec.label)
    return failed


def _host_port(address: str) -> tuple[str, str, str]:
    """``[ray://]HOST:PORT`` as (host, ":" or "", port)."""
    return address.removeprefix("ray://").rpartition(":")


def check_ray_address(address: str) -> None:
    """Refuse an address nothing listens on within RAY_CONNECT_TIMEOUT_S (ray.init itself
    would wait minutes, and then through C code that no signal reaches)."""
    if address in ("auto", "local"):
        return
    host, sep, port = _host_port(address)
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ConfigError(f"--ray-address: expected HOST:PORT, got {address!r}")
    try:
        socket.create_connection((host.strip("[]"), int(port)),
                                 timeout=RAY_CONNECT_TIMEOUT_S).close()
    except OSError as e:
        reason = e.strerror or str(e) or type(e).__name__
        raise ConfigError(f"--ray-address {address}: not reachable within "
                          f"{RAY_CONNECT_TIMEOUT_S:g} s ({reason})") from None


LOOPBACK = ("127.0.0.1", "localhost", "::1", "[::1]")


def _ray_init(address: str | None, workers: int):
    if address and _host_port(address)[0] in LOOPBACK:
        # Ray replaces a loopback address by the machine's own IP unless this is set before it
        # is imported, and a cluster started on 127.0.0.1 listens on loopback only: ray.init
        # would wait for a GCS at an address nothing serves.
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    import ray

    where = "remote" if address else "local"
    limit = RAY_INIT_TIMEOUT_S[where]
    what = f"connecting to Ray at {address}" if address else "starting a local Ray instance"
    message = (f"--ray-address {address}: no Ray cluster answered within {limit:g} s"
               if address else f"the local Ray instance did not start within {limit:g} s")
    try:
        with hard_deadline(limit, what, message):
            if address:
                ray.init(address=address, include_dashboard=False, log_to_driver=False)
            else:
                ray.init(address="local", num_cpus=workers, include_dashboard=False,
                         log_to_driver=False, object_store_memory=512 * 2**20)
    except SystemExit as e:  # ray.init's own SIGTERM handler exits
        raise Interrupted(signal.SIGTERM) from e
    except (ConnectionError, RuntimeError, ValueError, TimeoutError) as e:
        raise ConfigError(f"ray: {what} failed ({_error_line(e)})") from None
    return ray


class RaySession:
    """One Ray connection that several studies share: a local instance of ``workers`` CPUs, or
    the cluster at ``address``.  It starts when the first study with missions to run asks
    for it (:meth:`ray`) and ends at :meth:`close`; a local instance's processes never outlive
    this driver (pipeline.rayproc).  Sharing it spares each further study Ray's start and stop
    and its workers' loading of the kernels (the reading family, the sweep)."""

    def __init__(self, workers: int = 2, address: str | None = None) -> None:
        self.workers, self.address = workers, address
        self.procs: list = []  # the local instance's processes, for the study's lock record
        self._ray = None
        self._guardian = None

    def ray(self, sig: Interruptible):
        """The ``ray`` module, initialised; ``sig``'s handlers put back in place."""
        if self._ray is None:
            if self.address is None:
                for k, v in LOCAL_RAY_ENV.items():
                    os.environ.setdefault(k, v)
            self._ray = _ray_init(self.address, self.workers)
            if self.address is None:
                self.procs = rayproc.descendants(os.getpid())
                self._guardian = rayproc.Guardian(self.procs)
        sig.install()  # ray.init put its own SIGTERM handler in place of ours
        return self._ray

    def close(self) -> None:
        if self._ray is not None:
            self._ray.shutdown()
            self._ray = None
        if self._guardian is not None:
            self._guardian.close()
            self._guardian = None
        self.procs = []

    def __enter__(self) -> RaySession:
        return self

    def __exit__(self, *exc) -> None:
        with Interruptible() as sig, sig.closing():  # a second Ctrl-C waits for the stop
            self.close()


def _run_ray(todo: list[MissionSpec], study: _Study, progress: Progress, session: RaySession,
             own: bool, sig: Interruptible, lock: StudyLock,
             shared_store: bool = False) -> tuple[list, float]:
    """Fan the missions out with a bounded number in flight (pipeline.fanout); workers write
    their own files on one machine or with ``shared_store``, else the driver writes them.
    The session is closed at the end when the study ``own``s it.  Returns the failures and
    the seconds the kernels took to compile (0 with a warm cache)."""
    compile_s = warm.warm(todo[0].config)  # once here, not once in every worker at once
    if compile_s:
        print(f"compiled the numba kernels in {compile_s:.1f} s; workers load them from the "
              "cache", file=progress.stream)
    failed = []
    workers_write = session.address is None or shared_store
    executor = "ray-worker-writes" if workers_write else "ray-driver-writes"
    try:
        ray = session.ray(sig)
        if session.procs:  # a killed driver's next run of this folder reaps them
            lock.note(ray=session.procs)
        progress.start()
        # a task whose worker or node dies is run again (the files it may have left are
        # rewritten whole: every file is renamed into place complete)
        remote = ray.remote(max_retries=TASK_RETRIES, num_cpus=1)(worker.execute_many)
        limit = fanout.in_flight_limit(ray)
        orders = ((spec, study.order(spec, executor, workers_write)) for spec in todo)
        for batch in fanout.stream(ray, remote, orders, limit, worker.duration):
            failed += study.land([(spec, value, None if error is None else _task_error(error))
                                  for spec, value, error in batch])
            for spec, _, _ in batch:
                progress.step(spec.label)
    finally:
        with sig.closing():
            if own:
                session.close()
            lock.note(ray=[])
    return failed, compile_s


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
                   digests: dict[str, str], inputs: dict | None = None,
                   execution: dict | None = None) -> str:
    """Write ``manifest.json`` from every kept run file's digest; returns ``content_sha256``.

    ``inputs`` (from :func:`study_inputs`) adds what the missions are bound to: the protocol
    per algorithm, the code record and every mission's fingerprint.  ``complete`` says whether
    every mission of the config is in the store; a partial study still gets a manifest.
    """
    kept = {rel for rel in digests}
    complete = all(set(store.relative_paths(s.key).values()) <= kept for s in specs)
    content = store.combine(digests)
    scenarios = {s.scenario.id: s.scenario for s in specs}
    inputs = inputs or study_inputs(cfg, specs)
    store.write_json(root / "manifest.json", {
        "study": cfg.name,
        "config": cfg.to_dict(),
        "config_file": cfg.source,
        "scenarios": {sid: sc.to_dict() for sid, sc in sorted(scenarios.items())},
        "protocols": inputs["protocols"],
        "code": inputs["code"],
        "fingerprints": dict(sorted(inputs["stamps"].items())),
        "missions": len(specs),
        "complete": complete,
        "versions": versions(),
        "machine": machine.facts(),  # not hashed: what could have moved a last bit
        "git_commit": _git_commit(),
        "plugins": plugins.records(cfg.algorithms, REGISTRY),  # spec, source hash (provenance)
        "files": dict(sorted(digests.items())),
        "content_sha256": content,
        **({"execution": execution} if execution else {}),
    })
    return content


def study_inputs(cfg: StudyConfig, specs: list[MissionSpec]) -> dict:
    """Each mission's inputs and fingerprint (pipeline.fingerprint), from the current config,
    scenarios and code."""
    code = fingerprint.code()
    protocols = {algorithm_id(a): fingerprint.protocol(cfg, a) for a in sorted(cfg.algorithms)}
    scenarios = {s.scenario.id: s.scenario.to_dict() for s in specs}

    def inputs_of(spec: MissionSpec) -> dict:
        return fingerprint.mission_inputs(spec.key, protocols[spec.algorithm],
                                          scenarios[spec.scenario.id], code)

    stamps = {spec.label: fingerprint.digest(inputs_of(spec)) for spec in specs}
    return {"code": code, "protocols": protocols, "stamps": stamps, "inputs_of": inputs_of}


def _refusal(root: Path, stale: list[tuple[MissionSpec, dict | None]], inputs: dict,
             manifest: dict) -> str:
    """The one line that refuses a rerun over missions computed from other inputs."""
    per = [fingerprint.changes(old, inputs["inputs_of"](spec)) for spec, old in stale]
    files = fingerprint.code_changes(manifest.get("code"), inputs["code"])
    what = fingerprint.summarize(per)
    if files and "code.source" in what:
        shown = ", ".join(files[:3]) + (f" and {len(files) - 3} more" if len(files) > 3 else "")
        what = f"code changed in {shown}; " + what
    n = len(stale)
    return (f"{root}: {n} complete mission{'s were' if n != 1 else ' was'} computed from other "
            f"inputs ({what}); `--redo` recomputes {'them' if n != 1 else 'it'}, or choose "
            "another --out")


def _prepare(root: Path) -> None:
    """Create the study folder, refusing a file in its place or a place that cannot be written
    with one line naming the path."""
    if root.exists() and not root.is_dir():
        raise ConfigError(f"{root}: is a file, not a study folder; choose another --out")
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"{e.filename or root}: cannot create the study folder "
                          f"({e.strerror})") from None


def run_study(cfg: StudyConfig, out: Path, executor: str = "ray", workers: int = 2,
              ray_address: str | None = None, stream=sys.stderr, redo: bool = False,
              force: bool = False, shared_store: bool = False,
              session: RaySession | None = None, plans: PlanShare | None = None) -> RunSummary:
    """Run every mission of ``cfg`` that is not complete in ``out``; return a summary.

    ``redo`` recomputes missions whose files were computed from other inputs (otherwise such a
    store is refused); ``force`` runs a study larger than pipeline.budget's bounds;
    ``shared_store`` says every node of ``ray_address`` sees ``out`` at the same path, so the
    workers write their missions' files themselves.  ``session``: the Ray session of several
    studies (:func:`run_studies`), which then gives the workers and the address; without it
    the study starts its own and stops it at the end.  ``plans``: the plans this study has in
    common with the other studies of the run (:class:`PlanShare`).
    """
    if session is not None:
        workers, ray_address = session.workers, session.address
    t0 = time.perf_counter()
    root = Path(out)
    specs = mission_specs(cfg)
    scenarios = list({s.scenario.id: s.scenario for s in specs}.values())
    too_big = budget.check(budget.study_size(cfg, scenarios))
    if too_big and not force:
        raise ConfigError(f"{cfg.source or cfg.name}: {too_big}")
    if ray_address and executor == "ray":
        check_ray_address(ray_address)
    check_root(root)
    _prepare(root)
    with StudyLock(root, "run") as lock:
        notes = []
        left = lock.previous.get("ray") if isinstance(lock.previous, dict) else None
        if left and (reaped := rayproc.reap(left)):
            notes.append(f"reaped {reaped} Ray processes that a killed run (pid "
                         f"{lock.previous.get('pid')}) left behind")
        store.check_layout(root, [s.key for s in specs])
        swept = store.sweep_tmp(root, locked=True)
        inputs = study_inputs(cfg, specs)
        manifest = store.read_manifest(root) or {}
        recorded = manifest.get("fingerprints")
        recorded = recorded if isinstance(recorded, dict) else {}
        known = manifest.get("files")
        known = known if isinstance(known, dict) else {}
        digests: dict[str, str] = {}
        damaged, stale = [], []
        for spec in specs:
            if not store.is_complete(root, spec.key):
                continue
            expected = inputs["stamps"][spec.label]
            chk = check_mission(root, spec.key, spec.scenario, expected,
                                recorded.get(spec.label), known)
            if chk.status == "sound":
                digests.update(chk.digests)
            elif chk.status == "stale":
                stale.append((spec, chk.inputs))
            else:
                damaged.append((spec, chk.problems[0]))
        if stale and not redo:
            raise ConfigError(_refusal(root, stale, inputs, manifest))
        for spec, why in damaged:
            print(f"redoing {spec.label}: {why}", file=stream)
        for spec, _ in damaged + stale:
            store.remove_mission(root, spec.key)
        if stale:
            notes.append(f"recomputing {len(stale)} missions computed from other inputs (--redo)")
        strays = foreign(root, [s.key for s in specs])
        if strays:
            notes.append(f"warning: {len(strays)} file(s) under tables/ are not this study's "
                         f"(first: {strays[0]}); queries ignore them, verify lists them")
        todo = [s for s in specs if not store.is_complete(root, s.key)]
        for spec in todo:  # partial files of an unfinished mission are rewritten anyway
            store.remove_mission(root, spec.key)
        skipped = len(specs) - len(todo)
        where = f", {workers} workers" if executor == "ray" and not ray_address else ""
        print(f"study {cfg.name}: {len(specs)} missions, {skipped} already complete, "
              f"{len(todo)} to run ({executor}{where})"
              + (f"; swept {swept} stray temp files" if swept else ""), file=stream)
        for line in notes:
            print(line, file=stream)
        study = _Study(root, inputs["stamps"], inputs["inputs_of"], inputs["code"]["source"],
                       digests, plans=plans)
        write_manifest(cfg, root, specs, study.digests, inputs)  # the record before any work
        failed = []
        blocked = {s.label: store.blocked_path(root, s.key) for s in todo}
        for spec in [s for s in todo if blocked[s.label]]:
            error = f"{blocked[spec.label]}: a folder where the mission's file belongs; move it"
            failed += study.land([(spec, None, error)])
        todo = [s for s in todo if not blocked[s.label]]
        progress = Progress(len(todo), stream)
        compile_s = 0.0  # the kernels' compilation before the fan-out, if the cache was cold
        with Interruptible() as sig:
            try:
                if todo and executor == "serial":
                    failed += _run_serial(todo, study, progress, sig)
                elif todo:
                    ray_failed, compile_s = _run_ray(
                        todo, study, progress, session or RaySession(workers, ray_address),
                        session is None, sig, lock, shared_store)
                    failed += ray_failed
            except BaseException as e:
                with sig.closing():  # an interrupted or failed study still says what it holds
                    try:
                        content = write_manifest(cfg, root, specs, study.digests, inputs)
                        build_catalog(root)
                    except Exception:  # e.g. the full disk that stopped the study: report that
                        content = ""
                if not isinstance(e, KeyboardInterrupt):
                    raise
                # Ray's wait re-raises a plain KeyboardInterrupt; the handler knows the signal
                stop = e if isinstance(e, Interrupted) else Interrupted(sig.signum or signal.SIGINT)
                stop.summary = RunSummary(len(specs), skipped, progress.done - len(failed),
                                          failed, time.perf_counter() - t0, content, notes=notes)
                raise stop from (None if stop is e else e)
            with sig.closing():
                content = write_manifest(cfg, root, specs, study.digests, inputs, {
                    "executor": executor, "workers": workers, "ray_address": ray_address,
                    "shared_store": shared_store, "missions_run": len(todo),
                    "wall_s": time.perf_counter() - t0,  # this run's, not the study's
                    "missions_wall_s": progress.t_last - progress.t0,
                    "compile_wall_s": compile_s})  # 0 with a warm kernel cache
                build_catalog(root)
    done = len([s for s in todo if s.label not in {f[0] for f in failed}])
    return RunSummary(len(specs), skipped, done, failed, time.perf_counter() - t0, content,
                      progress.t_last - progress.t0, notes)


def run_studies(studies: list[tuple[StudyConfig, Path]], executor: str = "ray",
                workers: int = 2, ray_address: str | None = None, stream=sys.stderr,
                redo: bool = False, force: bool = False, shared_store: bool = False,
                done: Callable[[StudyConfig, Path, RunSummary], None] | None = None,
                ) -> list[RunSummary]:
    """:func:`run_study` for each (config, folder) in order, the Ray executor's in one
    :class:`RaySession`, missions that plan alike in different studies planned once
    (:class:`PlanShare`); ``done`` is called after each study with its summary.  A study whose
    missions fail does not stop the next; a refusal (ConfigError) or an interruption does."""
    warm.fresh_cache()  # no stale kernels, whichever executor runs them
    summaries = []
    plans = (PlanShare(s for cfg, _ in studies for s in mission_specs(cfg))
             if len(studies) > 1 else None)
    with RaySession(workers, ray_address) as session:
        for cfg, out in studies:
            summaries.append(run_study(cfg, out, executor, stream=stream, redo=redo,
                                       force=force, shared_store=shared_store,
                                       session=session if executor == "ray" else None,
                                       plans=plans))
            if done is not None:
                done(cfg, out, summaries[-1])
    return summaries
