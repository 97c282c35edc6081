"""SIGINT and SIGTERM stop a study the same way, in both executors (docs/design.md 3.1).

Inside :class:`Interruptible` either signal raises :class:`Interrupted` (a KeyboardInterrupt)
in the main thread, and remembers that it came.  A signal that lands while a compiled kernel
runs is delivered when the kernel returns, and numba can surface it as another exception (a
``SystemError`` with the interrupt pending); the serial executor asks :attr:`requested` before
it records a mission as failed, so an interrupt always stops the study instead.

During the clean-up (:meth:`Interruptible.closing`: manifest, catalog) further signals are
noted but do not raise, so the manifest that says what is complete is always written.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable
from contextlib import contextmanager

HANDLED = (signal.SIGINT, signal.SIGTERM)
RECEIVED: list[int] = []  # every SIGINT / SIGTERM handled in this process, in order
# Whether hard_deadline may end the process (os._exit): only the command line sets it
# (pipeline/__main__.py); run_study called from Python waits instead of killing its caller.
HARD_EXIT = False


def interrupt_of(e: BaseException) -> Interrupted | None:
    """``e`` as an interruption, or None: a signal that lands while DuckDB executes reaches us
    as DuckDB's own InterruptException, not as the KeyboardInterrupt our handler raised."""
    if isinstance(e, KeyboardInterrupt):
        return e if isinstance(e, Interrupted) else Interrupted(signal.SIGINT)
    import sys

    duckdb = sys.modules.get("duckdb")
    if duckdb is not None and isinstance(e, duckdb.InterruptException):
        return Interrupted(RECEIVED[-1] if RECEIVED else signal.SIGINT)
    return None


class Interrupted(KeyboardInterrupt):
    """The study was stopped by a signal; ``signum`` says which (the exit code is 128 + it)."""

    def __init__(self, signum: int = signal.SIGINT):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum
        self.summary = None  # the runner attaches what was complete


class Interruptible:
    """Install the handlers (main thread only; elsewhere this is a no-op)."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._closing = False
        self._old: dict[int, object] = {}

    @property
    def requested(self) -> bool:
        return self.signum is not None

    def _handle(self, signum, frame) -> None:
        RECEIVED.append(signum)
        first = self.signum is None
        self.signum = self.signum or signum
        if first and not self._closing:
            raise Interrupted(signum)

    def check(self) -> None:
        """Raise :class:`Interrupted` if a signal came and whatever ran when it landed took the
        exception in (a C extension, a library's broad ``except``): the run stops all the same
        instead of finishing as if nobody had asked it to."""
        if self.signum is not None and not self._closing:
            raise Interrupted(self.signum)

    def install(self) -> None:
        """(Re)install the handlers: ``ray.init`` replaces SIGTERM's with its own."""
        if threading.current_thread() is not threading.main_thread():
            return
        for s in HANDLED:
            old = signal.signal(s, self._handle)
            self._old.setdefault(s, old)

    def __enter__(self) -> Interruptible:
        self.install()
        return self

    def __exit__(self, *exc) -> None:
        for s, old in self._old.items():
            signal.signal(s, old)
        self._old.clear()

    @contextmanager
    def closing(self):
        """Signals are noted but do not interrupt what runs inside (the clean-up)."""
        self._closing = True
        try:
            yield
        finally:
            self._closing = False


@contextmanager
def hard_deadline(seconds: float, what: str, message: str,
                  before_exit: Callable[[], object] | None = None):
    """Run the body, a call that may block inside C code (``ray.init`` waiting for a cluster
    that never answers), under a hard deadline: past ``seconds``, or at a SIGINT or SIGTERM
    that the blocked main thread cannot handle within 2 s, print ``error: <message>`` (or
    ``interrupted by <signal> while <what>``) as one line and exit at once (2, or 128 + the
    signal).  The study's lock dies
    with the process; nothing is being written while the body runs.  ``before_exit`` runs
    first (the local Ray instance's processes started so far are reaped: the guardian that
    would stop them starts only once ``ray.init`` returns)."""
    import os
    import select
    import socket
    import sys
    import time

    if not HARD_EXIT or threading.current_thread() is not threading.main_thread():
        yield  # a library caller (a test, a notebook) is never ended by os._exit
        return
    r, w = socket.socketpair()
    r.setblocking(False)
    w.setblocking(False)
    old = signal.set_wakeup_fd(w.fileno())
    done = threading.Event()

    def end_now(code: int) -> None:
        try:
            if before_exit is not None:
                before_exit()
        finally:
            os._exit(code)

    def watch() -> None:
        end = time.monotonic() + seconds
        while not done.is_set():
            left = end - time.monotonic()
            if left <= 0:
                print(f"error: {message}", file=sys.stderr, flush=True)
                end_now(2)
            ready, _, _ = select.select([r], [], [], min(left, 0.5))
            if ready and not done.is_set():
                got = r.recv(64)
                if got and not done.wait(2.0):  # the main thread did not get to handle it
                    try:
                        name = signal.Signals(got[-1]).name
                    except ValueError:
                        name = f"signal {got[-1]}"
                    print(f"interrupted by {name} while {what}", file=sys.stderr, flush=True)
                    end_now(128 + got[-1])

    watcher = threading.Thread(target=watch, name="deadline", daemon=True)
    watcher.start()
    try:
        yield
    finally:
        done.set()
        signal.set_wakeup_fd(old)
        watcher.join(timeout=1.0)
        r.close()
        w.close()
