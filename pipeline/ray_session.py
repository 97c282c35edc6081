"""The Ray connection a run uses: a local instance or an existing cluster, its address checked
before anything waits on it, its start bounded in time, and its errors as one line
(docs/pipeline.md section 2).

``LOCAL_RAY_ENV`` is the environment a local instance runs in (the Makefile exports the same);
``RaySession`` is one connection that several studies of one run share, a local instance
started in the background while the first study is prepared.
"""

from __future__ import annotations

import _thread
import logging
import os
import signal
import socket
import threading
import time
from contextlib import contextmanager

from configmodel import first_line
from pipeline import rayproc, worker
from pipeline.signals import Interrupted, Interruptible, hard_deadline
from planner.world import ConfigError

LOCAL_RAY_ENV = {
    "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",  # node IP 127.0.0.1: loopback-only listeners
    "RAY_AUTH_MODE": "disabled",  # explicit; a shared cluster sets 'token' itself
    "RAY_USAGE_STATS_ENABLED": "0",
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
}
RAY_CONNECT_TIMEOUT_S = 10.0  # TCP connect to --ray-address
RAY_INIT_TIMEOUT_S = {"remote": 60.0, "local": 180.0}  # ray.init, then the study gives up


def error_line(e: BaseException) -> str:
    """An exception as one line with its type (``TimeoutError: ...``)."""
    return f"{type(e).__name__}: {first_line(e)}" if str(e).strip() else type(e).__name__


def task_error(e: BaseException) -> str:
    """A failed mission's error as one line: its own error inside Ray's wrapper (or as the
    serial executor caught it); a worker of other code says just that."""
    cause = getattr(e, "cause", None) or e
    return first_line(cause) if isinstance(cause, worker.OtherCode) else error_line(cause)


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

    _no_failure_handler()
    where = "remote" if address else "local"
    limit = RAY_INIT_TIMEOUT_S[where]
    what = f"connecting to Ray at {address}" if address else "starting a local Ray instance"
    message = (f"--ray-address {address}: no Ray cluster answered within {limit:g} s"
               if address else f"the local Ray instance did not start within {limit:g} s")
    before = {pid for pid, _ in rayproc.descendants(os.getpid())}
    try:
        with hard_deadline(limit, what, message, _reap_new(before)), _our_sigterm(ray), \
                _no_thread_warning():
            if address:
                ray.init(address=address, include_dashboard=False, log_to_driver=False)
            else:
                ray.init(address="local", num_cpus=workers, include_dashboard=False,
                         log_to_driver=False, object_store_memory=512 * 2**20)
    except SystemExit as e:  # a Ray whose own SIGTERM handler still got in
        _reap_new(before)()
        raise Interrupted(signal.SIGTERM) from e
    except Exception as e:  # e.g. "The current node timed out during startup" (a bare
        _reap_new(before)()  # Exception), a full disk under Ray's session folder
        raise ConfigError(f"ray: {what} failed ({error_line(e)})") from None
    return ray


class _NotMainThread(logging.Filter):
    def filter(self, record: logging.LogRecord) -> bool:
        return "not the main thread" not in record.getMessage()


@contextmanager
def _no_thread_warning():
    """Keep Ray from warning that it set no SIGTERM handler when it starts in a thread
    (RaySession.start): ours is the one that counts, in the main thread."""
    logger, quiet = logging.getLogger("ray._private.worker"), _NotMainThread()
    logger.addFilter(quiet)
    try:
        yield
    finally:
        logger.removeFilter(quiet)


def _reap_new(before: set[int]):
    """A call that terminates this process's descendants not in ``before``: what a failed or
    abandoned ``ray.init`` had started (twice: it may start one more while we look)."""
    def reap() -> None:
        for _ in range(2):
            rayproc.reap([r for r in rayproc.descendants(os.getpid()) if r[0] not in before],
                         grace_s=1.0)
    return reap


def _no_failure_handler() -> None:
    """Keep Ray's C++ failure signal handler out of this driver (the setting behind
    ``RAY_DISABLE_FAILURE_SIGNAL_HANDLER``, read when ``ray.init`` makes the core worker, in
    this process only: its workers keep theirs).  It takes SIGTERM too: a SIGTERM in the
    second after Ray started printed a C++ stack dump and aborted the driver (rc 134) instead
    of stopping the study as SIGTERM does (128 + 15)."""
    try:
        from ray._private import ray_constants
    except ImportError:  # a Ray laid out otherwise: its handler stays
        return
    ray_constants.RAY_DISABLE_FAILURE_SIGNAL_HANDLER = True


@contextmanager
def _our_sigterm(ray):
    """Keep this process's SIGTERM handler through ``ray.init``.  Ray puts in its own, which
    raises SystemExit wherever the driver happens to be: half way through making its core
    worker, which then aborted the process at exit (rc 134 and a C++ stack dump).  Ours, while
    Ray starts, only notes the signal (the caller holds it, pipeline.signals); the study stops
    once ``ray.init`` is back, or at the hard deadline's 2 s."""
    utils = getattr(getattr(ray, "_private", None), "utils", None)
    original = getattr(utils, "set_sigterm_handler", None)
    if original is None:
        yield
        return
    utils.set_sigterm_handler = lambda handler: None
    try:
        yield
    finally:
        utils.set_sigterm_handler = original


# A local instance's processes exit within 0.1 s of SIGTERM; the GCS lingers, and Ray itself
# kills it after a second: here after STOP_GRACE_S.
STOP_GRACE_S = 0.25


def _stop_local(ray, procs: list) -> None:
    """``ray.shutdown()`` for a local instance whose processes are ``procs``, in a fraction of
    the time: Ray stops them one after another, each given a second to exit, and its GCS takes
    all of it (1.1-1.9 s in all).  Here the driver disconnects as ``ray.shutdown()`` does, then
    every process gets SIGTERM at once and whatever still runs ``STOP_GRACE_S`` later SIGKILL
    (pipeline.rayproc.reap), as Ray itself does to a GCS that outlives its second."""
    worker = getattr(getattr(ray, "_private", None), "worker", None)
    node = getattr(worker, "_global_node", None)
    if node is None:  # a Ray laid out otherwise: its own, slower stop
        ray.shutdown()
        return
    worker._global_node = None  # ray.shutdown then leaves the processes to us
    try:
        ray.shutdown()
        if node.is_head():
            node.destroy_external_storage()  # objects spilled to disk, if any
    finally:
        rayproc.reap(procs, grace_s=STOP_GRACE_S)
        for infos in getattr(node, "all_processes", {}).values():
            for info in infos:  # waited for: no zombie of them is left in this process
                info.process.poll()


# The local instance's processes without which it is gone: the driver's tasks then fail one
# after another and, 60 s on, Ray's core worker ends the driver from inside ("Failed to connect
# to GCS within 60 seconds"), so the study stops at the first sign instead.
VITAL = ("gcs_server", "raylet")
WATCH_S = 1.0  # how often RaySession.watching looks


class RayGone(ConfigError):
    """The local Ray instance died under the study (killed from outside, by the kernel's
    out-of-memory killer, ...).  The runner adds what is complete (``summary``)."""

    def __init__(self, why: str) -> None:
        super().__init__(why)
        self.why = why
        self.summary = None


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
        self._vital: list[tuple[str, list[int]]] = []  # VITAL's processes of a local instance
        self.gone: str | None = None  # why the instance is gone, once it is
        self._starting: threading.Event | None = None  # a local start under way; set: done
        self._release = threading.Event()  # lets that thread end once Ray is stopped
        self._started: tuple = (None, None)  # what it gave: (the ray module, its error)
        self._start_t0 = 0.0
        self._before: set[int] = set()  # this process's descendants before the start

    def start(self) -> None:
        """Start the local instance in a thread of its own, so that its few seconds overlap
        the study's preparation (fingerprints, the resume scan, the manifest); :meth:`ray`
        then waits for it.  Nothing to do for a cluster (connecting takes a fraction of a
        second) or once started.  The start is never interrupted half way (a signal raised
        inside ``ray.init`` left a half-made core worker that aborted the process): signals
        reach the main thread only, and :meth:`close` waits for the start to end."""
        if self.address is not None or self._ray is not None or self._starting is not None:
            return
        for k, v in LOCAL_RAY_ENV.items():
            os.environ.setdefault(k, v)

        up, self._release = threading.Event(), threading.Event()

        def start() -> None:
            try:
                self._started = (_ray_init(None, self.workers), None)
            except BaseException as e:  # noqa: BLE001 - handed to the main thread
                self._started = (None, e)
            up.set()
            if self._started[0] is not None:
                # Ray starts its processes to die with the thread that started them (Linux's
                # parent-death signal is per thread): this one waits until they are stopped
                self._release.wait()

        self._start_t0 = time.monotonic()
        self._before = {pid for pid, _ in rayproc.descendants(os.getpid())}
        self._starting = up
        threading.Thread(target=start, name="ray-start", daemon=True).start()

    def _join_start(self) -> None:
        """Wait for :meth:`start`'s thread, within the local start's time limit; its error is
        raised here."""
        up = self._starting
        limit = RAY_INIT_TIMEOUT_S["local"]
        message = f"the local Ray instance did not start within {limit:g} s"
        left = limit - (time.monotonic() - self._start_t0)
        reap = _reap_new(self._before)
        with hard_deadline(max(left, 0.0), "starting a local Ray instance", message, reap):
            up.wait(max(left, 0.0))
        if not up.is_set():  # a library caller, whom hard_deadline never ends
            reap()
            raise ConfigError(f"ray: {message}")
        ray, error = self._started
        self._starting, self._started = None, (None, None)
        if error is not None:
            raise error
        self._ray = ray
        self._adopt()

    def _adopt(self) -> None:
        """A local instance has started: its processes are listed and guarded."""
        self.procs = rayproc.descendants(os.getpid())
        self._guardian = rayproc.Guardian(self.procs)
        self._vital = rayproc.named(self.procs, VITAL)

    def ray(self, sig: Interruptible):
        """The ``ray`` module, initialised; ``sig``'s handlers put back in place.  A signal
        while Ray starts is held until it has started (or ended by the hard deadline,
        pipeline.signals) and then stops the study: raised half way through ``ray.init`` it
        left a half-made core worker that aborted the process."""
        sig.install()
        with sig.closing():
            if self._ray is None and self._starting is None:
                self.start()  # a local instance: in a thread, joined at once
                if self.address is not None:
                    self._ray = _ray_init(self.address, self.workers)
            if self._starting is not None:
                self._join_start()
        sig.install()  # in case a Ray put its own SIGTERM handler in place of ours
        sig.check()
        return self._ray

    def lost(self) -> str | None:
        """Why the local instance is gone (one of VITAL has exited), or None while it runs;
        also kept in :attr:`gone`.  Reading two /proc files: cheap enough for every batch."""
        if self.gone is None and self._vital:
            dead = sorted({name for name, r in self._vital if not rayproc.running(r)})
            if dead:
                self.gone = (f"the local Ray instance is gone (its {' and '.join(dead)} "
                             "process exited: killed from outside, or by the kernel's "
                             "out-of-memory killer)")
        return self.gone

    @contextmanager
    def watching(self, every_s: float = WATCH_S):
        """While the body runs, look every ``every_s`` whether the local instance is gone and
        if so interrupt the main thread (a wait on Ray hears it, as it hears Ctrl-C): a GCS
        that died fails no task at once, yet takes the driver down 60 s later, and a study of
        long missions may not see a result for longer than that."""
        if not self._vital:
            yield
            return
        stop = threading.Event()

        def watch() -> None:
            while not stop.wait(every_s):
                if self.lost() is not None:
                    _thread.interrupt_main()  # the runner reads self.gone and says so
                    return

        watcher = threading.Thread(target=watch, name="ray-watch", daemon=True)
        watcher.start()
        try:
            yield
        finally:
            stop.set()
            watcher.join(timeout=5.0)

    def close(self) -> None:
        if self._starting is not None:  # a start under way: let it end, then stop it
            try:
                self._join_start()
            except Exception:  # it failed (and reaped what it started): nothing to stop
                self._starting = None
        if self._ray is not None:
            # also after the instance died (RayGone): skipped, the exiting interpreter crashed
            # (rc -11) in the threads of the core worker left running; it takes seconds then,
            # and the guardian reaps what is left
            if self.procs:
                _stop_local(self._ray, self.procs)
            else:  # a cluster, or a local instance whose processes we could not list
                self._ray.shutdown()
            self._ray = None
        self._release.set()
        if self._guardian is not None:
            self._guardian.close()
            self._guardian = None
        self.procs = []

    def __enter__(self) -> RaySession:
        return self

    def __exit__(self, *exc) -> None:
        with Interruptible() as sig, sig.closing():  # a second Ctrl-C waits for the stop
            self.close()
