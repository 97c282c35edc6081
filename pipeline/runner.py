"""Run a study: check what the store holds, fan the rest out (Ray or serial), write as they land.

Workers compute a mission and write its files themselves when every node sees the store
(always on one machine; ``--shared-store`` on a cluster), returning digests and small rows;
otherwise they return the tables and this driver writes them, a batch at a time with one
filesystem sync (pipeline.landing).  Either way they write under this driver's lock
(pipeline.lock), and at most a few tasks per CPU are in flight (pipeline.fanout).  Before the
first mission runs the driver

1. refuses a study larger than its stated bounds (pipeline.budget) unless ``force``, and an
   unreachable ``--ray-address`` (pipeline.checks, pipeline.ray_session);
2. takes the lock, reaps the Ray processes a killed previous run left behind (pipeline.rayproc),
   refuses a file where the store needs a folder, and sweeps dead writers' temp files;
3. checks every complete mission's files (pipeline.verify.check_mission) against the inputs
   they should have been computed from (pipeline.fingerprint): sound ones are kept, damaged
   ones (altered, truncated, mixed, NaN) are removed and redone, and missions computed from
   other inputs (another protocol, an edited scenario, other code) refuse the run with one
   line naming what changed, unless ``redo`` (pipeline.checks);
4. writes the manifest with the current inputs and every mission's fingerprint, so even a
   killed run leaves a record of what its files must carry (pipeline.manifest).

A mission that raises is recorded under ``DIR/failed/`` with its error and the others go on.
SIGINT and SIGTERM stop the study in both executors (pipeline.signals), from the first check to
the last write; the manifest and the catalog are written in any case.  A local Ray instance
that dies under the study (its GCS or raylet gone) stops it with one line (RayGone), the
missions it took down not booked as failed, so a rerun resumes them.  A run that is about to
change the study's missions first removes the derived tables and the report built from the
missions before it (pipeline.derived_writer.forget_derived).
"""

from __future__ import annotations

import signal
import sys
import time
from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import dataclass, field, replace
from pathlib import Path

from pipeline import fanout, rayproc, store, warm, worker
from pipeline.checks import check_before_lock, check_complete
from pipeline.config import StudyConfig
from pipeline.derived_writer import forget_derived, rebuild_catalog
from pipeline.landing import PlanShare, Progress, Study
from pipeline.lock import StudyLock
from pipeline.manifest import study_inputs, write_manifest
from pipeline.ray_session import RayGone, RaySession, task_error
from pipeline.signals import Interrupted, Interruptible
from pipeline.tasks import MissionSpec, mission_specs, run_mission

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


def _run_serial(todo: list[MissionSpec], study: Study, progress: Progress,
                sig: Interruptible, timeout_s: float | None = None) -> list:
    failed = []
    for spec in todo:
        sig.check()  # a signal a mission's code took in still stops the study
        order = replace(study.order(spec, "serial", False), timeout_s=timeout_s)
        try:  # run_mission through this module, so a test can stand a failing one in
            result = worker.execute(order, run_mission)
        except Exception as e:  # a failed mission must not stop the study
            if sig.requested:  # an interrupt that landed in a compiled kernel, re-raised as
                raise Interrupted(sig.signum) from e  # something else: stop the study
            failed += study.land([(spec, None, task_error(e))])
        else:
            failed += study.land([(spec, result, None)])
        progress.step(spec.label)
    return failed


def _run_ray(todo: list[MissionSpec], study: Study, progress: Progress, session: RaySession,
             own: bool, sig: Interruptible, lock: StudyLock,
             shared_store: bool = False,
             timeout_s: float | None = None) -> tuple[list, float, float]:
    """Fan the missions out with a bounded number in flight (pipeline.fanout); workers write
    their own files on one machine or with ``shared_store``, else the driver writes them.
    The session is closed at the end when the study ``own``s it.  Returns the failures, the
    seconds the kernels took to compile (0 with a warm cache) and the seconds the study
    waited for Ray to be up (0 when an earlier study of the session started it)."""
    compile_s = warm.warm(todo[0].config)  # once here, not once in every worker at once
    if compile_s:
        print(f"compiled the numba kernels in {compile_s:.1f} s; workers load them from the "
              "cache", file=progress.stream)
    failed = []
    workers_write = session.address is None or shared_store
    executor = "ray-worker-writes" if workers_write else "ray-driver-writes"
    try:
        t0 = time.perf_counter()
        ray = session.ray(sig)
        ray_wait_s = time.perf_counter() - t0
        if session.procs:  # a killed driver's next run of this folder reaps them
            lock.note(ray=session.procs)
        progress.start()
        # a task whose worker or node dies is run again (the files it may have left are
        # rewritten whole: every file is renamed into place complete)
        remote = ray.remote(max_retries=TASK_RETRIES, num_cpus=1)(worker.execute_many)
        limit = fanout.in_flight_limit(ray)
        orders = ((spec, replace(study.order(spec, executor, workers_write),
                                 timeout_s=timeout_s)) for spec in todo)
        with session.watching():
            for batch in fanout.stream(ray, remote, orders, limit, worker.duration,
                                       total=len(todo)):
                if any(error is not None for _, _, error in batch) and session.lost():
                    raise RayGone(session.gone)  # Ray's failures, not the missions': unbooked
                failed += study.land([(spec, value,
                                       None if error is None else task_error(error))
                                      for spec, value, error in batch])
                for spec, _, _ in batch:
                    progress.step(spec.label)
    finally:
        with sig.closing():
            if own:
                session.close()
            lock.note(ray=[])
    return failed, compile_s, ray_wait_s


def run_study(cfg: StudyConfig, out: Path, executor: str = "ray", workers: int = 2,
              ray_address: str | None = None, stream=sys.stderr, redo: bool = False,
              force: bool = False, shared_store: bool = False,
              session: RaySession | None = None, plans: PlanShare | None = None,
              mission_timeout: float | None = None) -> RunSummary:
    """Run every mission of ``cfg`` that is not complete in ``out``; return a summary.

    ``redo`` recomputes missions whose files were computed from other inputs (otherwise such a
    store is refused); ``force`` runs a study larger than pipeline.budget's bounds;
    ``shared_store`` says every node of ``ray_address`` sees ``out`` at the same path, so the
    workers write their missions' files themselves.  ``session``: the Ray session of several
    studies (:func:`run_studies`), which then gives the workers and the address; without it
    the study starts its own and stops it at the end.  ``plans``: the plans this study has in
    common with the other studies of the run (:class:`PlanShare`).  ``mission_timeout``:
    seconds a plugin's mission may run (pipeline.isolated) before it fails.
    """
    if session is not None:
        workers, ray_address = session.workers, session.address
    t0 = time.perf_counter()
    root = Path(out)
    # the handlers are in place from the first check on: a Ctrl-C that a library takes in
    # while the checks run (pyarrow, numba) is still noted, and stops the run at sig.check()
    with Interruptible() as sig:
        specs = mission_specs(cfg)
        check_before_lock(cfg, specs, root, executor, ray_address, force)
        sig.check()
        own = session is None  # a session of this study alone, stopped when it ends
        with StudyLock(root, "run") as lock, \
                (RaySession(workers, ray_address) if own else nullcontext(session)) as ray:
            return _locked_run(cfg, root, specs, lock, sig, t0, executor, workers, ray_address,
                               stream, redo, shared_store, ray, own, plans, mission_timeout)


def _locked_run(cfg: StudyConfig, root: Path, specs: list[MissionSpec], lock: StudyLock,
                sig: Interruptible, t0: float, executor: str, workers: int,
                ray_address: str | None, stream, redo: bool, shared_store: bool,
                ray_session: RaySession, own: bool, plans: PlanShare | None,
                mission_timeout: float | None = None) -> RunSummary:
    """:func:`run_study` once it holds the study's lock: the checks of the store, then the
    missions to run, then the manifest and the catalog (in any case).  ``ray_session`` is
    started (in the background) only if a mission is to run with Ray; ``own``: it is this
    study's alone, stopped once its missions are done."""
    notes = []
    left = lock.previous.get("ray") if isinstance(lock.previous, dict) else None
    if left and (reaped := rayproc.reap(left)):
        notes.append(f"reaped {reaped} Ray processes that a killed run (pid "
                     f"{lock.previous.get('pid')}) left behind")
    store.check_layout(root, [s.key for s in specs])
    swept = store.sweep_tmp(root, locked=True)
    if executor == "ray" and not all(store.is_complete(root, s.key) for s in specs):
        ray_session.start()  # a local instance starts while the checks below run
    inputs = study_inputs(cfg, specs)
    digests, found = check_complete(root, specs, inputs, redo, stream, sig)
    notes += found
    todo = [s for s in specs if not store.is_complete(root, s.key)]
    sig.check()  # the last moment before anything is removed or written
    for spec in todo:  # partial files of an unfinished mission are rewritten anyway
        store.remove_mission(root, spec.key)
    if todo and forget_derived(root):  # they would show numbers without the new missions
        notes.append("removed the derived tables and report/ of the missions before this run; "
                     f"`python -m pipeline report {root}` builds them again")
    skipped = len(specs) - len(todo)
    where = f", {workers} workers" if executor == "ray" and not ray_address else ""
    print(f"study {cfg.name}: {len(specs)} missions, {skipped} already complete, "
          f"{len(todo)} to run ({executor}{where})"
          + (f"; swept {swept} stray temp files" if swept else ""), file=stream)
    for line in notes:
        print(line, file=stream)
    study = Study(root, inputs["stamps"], inputs["inputs_of"], inputs["code"]["source"],
                  digests, plans=plans)
    write_manifest(cfg, root, specs, study.digests, inputs)  # the record before any work
    sig.check()
    failed = []
    blocked = {s.label: store.blocked_path(root, s.key) for s in todo}
    for spec in [s for s in todo if blocked[s.label]]:
        error = f"{blocked[spec.label]}: a folder where the mission's file belongs; move it"
        failed += study.land([(spec, None, error)])
    todo = [s for s in todo if not blocked[s.label]]
    progress = Progress(len(todo), stream)
    compile_s = ray_wait_s = 0.0  # a cold cache's compilation; the wait for Ray's start
    try:
        if todo and executor == "serial":
            failed += _run_serial(todo, study, progress, sig, mission_timeout)
        elif todo:
            ray_failed, compile_s, ray_wait_s = _run_ray(todo, study, progress, ray_session,
                                                         own, sig, lock, shared_store,
                                                         mission_timeout)
            failed += ray_failed
    except BaseException as e:
        if isinstance(e, KeyboardInterrupt) and ray_session.gone:  # the watch stopped it
            e = RayGone(ray_session.gone)
        with sig.closing():  # an interrupted or failed study still says what it holds
            try:
                content = write_manifest(cfg, root, specs, study.digests, inputs)
                rebuild_catalog(root)
            except Exception:  # e.g. the full disk that stopped the study: report that
                content = ""
        summary = RunSummary(len(specs), skipped, progress.done - len(failed), failed,
                             time.perf_counter() - t0, content, notes=notes)
        if isinstance(e, RayGone):
            n = summary.skipped + summary.done
            gone = RayGone(f"{e.why}; {n} of {summary.total} missions complete, the manifest "
                           "says which; run again to resume")
            gone.summary = summary
            raise gone from None
        if not isinstance(e, KeyboardInterrupt):
            raise
        # Ray's wait re-raises a plain KeyboardInterrupt; the handler knows the signal
        stop = e if isinstance(e, Interrupted) else Interrupted(sig.signum or signal.SIGINT)
        stop.summary = summary
        raise stop from (None if stop is e else e)
    with sig.closing():
        content = write_manifest(cfg, root, specs, study.digests, inputs, {
            "executor": executor, "workers": workers, "ray_address": ray_address,
            "shared_store": shared_store, "missions_run": len(todo),
            "wall_s": time.perf_counter() - t0,  # this run's, not the study's
            "missions_wall_s": progress.t_last - progress.t0,
            "compile_wall_s": compile_s,  # 0 with a warm kernel cache
            "ray_wait_wall_s": ray_wait_s})  # Ray's start past the checks it overlapped
        rebuild_catalog(root)
    done = len([s for s in todo if s.label not in {f[0] for f in failed}])
    summary = RunSummary(len(specs), skipped, done, failed, time.perf_counter() - t0, content,
                         progress.t_last - progress.t0, notes)
    if sig.requested and not ray_session.gone:  # a signal during the clean-up: the study is
        stop = Interrupted(sig.signum)  # written whole, and ends as a stopped one does
        stop.summary = summary
        raise stop
    return summary


def run_studies(studies: list[tuple[StudyConfig, Path]], executor: str = "ray",
                workers: int = 2, ray_address: str | None = None, stream=sys.stderr,
                redo: bool = False, force: bool = False, shared_store: bool = False,
                done: Callable[[StudyConfig, Path, RunSummary], None] | None = None,
                mission_timeout: float | None = None) -> list[RunSummary]:
    """:func:`run_study` for each (config, folder) in order, the Ray executor's in one
    :class:`RaySession`, missions that plan alike in different studies planned once
    (:class:`PlanShare`); ``done`` is called after each study with its summary.  A study whose
    missions fail does not stop the next; a refusal (ConfigError) or an interruption does."""
    summaries = []
    with Interruptible() as sig:  # each study installs its own; this one covers the gaps
        warm.fresh_cache()  # no stale kernels, whichever executor runs them
        plans = (PlanShare(s for cfg, _ in studies for s in mission_specs(cfg))
                 if len(studies) > 1 else None)
        with RaySession(workers, ray_address) as session:
            for cfg, out in studies:
                sig.check()
                summaries.append(run_study(cfg, out, executor, stream=stream, redo=redo,
                                           force=force, shared_store=shared_store,
                                           session=session if executor == "ray" else None,
                                           plans=plans, mission_timeout=mission_timeout))
                if done is not None:
                    done(cfg, out, summaries[-1])
    return summaries
