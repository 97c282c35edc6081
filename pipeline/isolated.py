"""A plugin's mission in a process of its own, which runs nothing else (docs/plugins.md 3).

A plugin is the user's code in our process: it can end the interpreter (``sys.exit``,
``os._exit``), crash it (a segfault through ``ctypes``), hang, fork, or patch a module every
mission shares (``np.linalg.norm``).  So the serial executor, the Ray workers and the Ray
warm-up never run a plugin themselves: :func:`run` starts a fresh interpreter
(``python -m pipeline.isolated``) for each plugin mission, hands it the mission by a pipe
and takes back its tables, or one line saying how it failed (the plugin's own error, its
exit code or signal, or the mission timeout).  Built-in missions never run in such a
process, and no such process runs two missions, so nothing a plugin does reaches another
mission's results.

The child is in a session of its own: a terminal's Ctrl-C reaches the driver only, which
stops the study and kills the child's whole process group (a plugin's forks with it).
"""

from __future__ import annotations

import os
import pickle
import select
import signal
import subprocess
import sys
import time
from typing import Any

from pipeline.fingerprint import PACKAGES
from planner.plugin_ids import algorithm_id, spec_of

DESCRIBE_TIMEOUT_S = 300.0  # importing a plugin (a large package) takes seconds, not minutes


class PluginMissionError(RuntimeError):
    """A plugin mission whose process ended without a result, or ran past its timeout."""


def label(algorithm: str) -> str:
    """``plugin <spec or entry point>`` from a store id, without importing the plugin."""
    return f"plugin {spec_of(algorithm) or algorithm}"


def _ended(code: int) -> str:
    if code < 0:
        try:
            return f"was killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"was killed by signal {-code}"
    return f"ended its process (exit code {code}) without returning"


def run(algorithm: str, call: tuple, timeout_s: float | None = None,
        what: str = "the mission", hint: str = " (--mission-timeout)") -> Any:
    """``call`` = (function, args) run in a fresh interpreter; its return value, or the
    exception it raised (ours, re-raised here), or :class:`PluginMissionError` naming the
    plugin ``algorithm`` (a store id) when the process ends without an answer or runs past
    ``timeout_s`` (``what`` ran past it, ``hint`` says what sets it).  A signal that stops
    the caller kills the child first."""
    # the call is unpickled after the path is set: the plugin's module may be on it only
    payload = pickle.dumps((list(sys.path), algorithm, pickle.dumps(call, protocol=5)),
                           protocol=5)
    read, write = os.pipe()  # the answer's own pipe: what the plugin prints goes where ours does
    try:
        child = subprocess.Popen([sys.executable, "-m", "pipeline.isolated", str(write),
                                  str(os.getpid())],
                                 stdin=subprocess.PIPE, pass_fds=(write,),
                                 start_new_session=True)
    finally:
        os.close(write)
    chunks: list[bytes] = []
    try:
        child.stdin.write(payload)
        child.stdin.close()
        end = None if timeout_s is None else time.monotonic() + timeout_s
        os.set_blocking(read, False)
        while True:  # short waits: the caller's signal handlers run between them
            left = 0.5 if end is None else max(0.0, min(0.5, end - time.monotonic()))
            select.select([read], [], [], left)
            try:
                data = os.read(read, 1 << 20)
            except BlockingIOError:
                data = None
            if data:
                chunks.append(data)
            elif data == b"":
                break  # the child closed the pipe: answered, or died
            if end is not None and time.monotonic() >= end:
                raise PluginMissionError(f"{label(algorithm)}: {what} ran past its timeout "
                                         f"of {timeout_s:g} s{hint}")
        code = _exit_code(child)
    except BrokenPipeError:  # the child died before it read the mission
        code = _exit_code(child)
    finally:
        os.close(read)
        _kill_group(child)
    try:
        ok, value = pickle.loads(b"".join(chunks))
    except Exception:  # nothing, or a partial answer: the process ended while answering
        raise PluginMissionError(f"{label(algorithm)} {_ended(code)}") from None
    if ok:
        return value
    raise value


def _exit_code(child: subprocess.Popen, grace_s: float = 5.0) -> int:
    """The child's exit code once it closed its answer's pipe; it exits right after writing,
    so one that lives on (a plugin that closed the pipe itself) is killed after ``grace_s``."""
    try:
        return child.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        _kill_group(child)
        return child.returncode


def _kill_group(child: subprocess.Popen) -> None:
    """End the child and everything it started (a plugin's forks, its threads with it)."""
    try:
        os.killpg(child.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    child.wait()


def describe(name: str) -> Any:
    """The plugin ``name`` (a config name) resolved in a process of its own and sent back
    without its function (planner.optimizers.plugins.description): its module's top level
    never runs in the driver.  A plugin whose import ends or crashes that process, or hangs,
    is one PluginError line, as any other that does not load."""
    from planner.optimizers import plugins

    try:
        return run(algorithm_id(name), (plugins.description, (name,)), DESCRIBE_TIMEOUT_S,
                   "its import", "")
    except PluginMissionError as e:
        raise plugins.PluginError(str(e)) from None


def _portable(e: BaseException, algorithm: str) -> BaseException:
    """The exception as the parent can unpickle it without importing the plugin: ours and
    Python's as they are, any other (a class of the plugin's) as one line naming it."""
    top = type(e).__module__.partition(".")[0]
    if top in ("builtins", *PACKAGES):
        try:
            pickle.loads(pickle.dumps(e))
            return e
        except Exception:  # an exception whose arguments do not survive the trip
            pass
    from planner.optimizers.plugins import one_line

    return PluginMissionError(f"{label(algorithm)} raised {type(e).__name__}: {one_line(e)}")


def _die_with(parent: int) -> None:
    """Be killed when the process that started this one dies (a Ray worker killed with its
    session, a driver killed with SIGKILL): this process is in a session of its own, so
    nothing else would end it.  Linux only (prctl); elsewhere the driver's kill is all."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:  # it died before the call took effect
        os._exit(1)


def _main(fd: int, parent: int) -> None:
    _die_with(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the driver decides; it kills this process
    out = os.fdopen(fd, "wb")
    path, algorithm, call = pickle.loads(sys.stdin.buffer.read())
    sys.path[:] = path  # the driver's import path: its plugins (a test's folder) import here
    fn, args = pickle.loads(call)
    pid = os.getpid()
    try:
        answer = (True, fn(*args))
    except BaseException as e:  # noqa: BLE001 - every way out becomes the mission's one line
        answer = (False, _portable(e, algorithm))
    if os.getpid() != pid:  # a fork of the plugin's that came back here: not its answer
        os._exit(0)
    out.write(pickle.dumps(answer, protocol=5))
    out.flush()
    os._exit(0)  # at once: a thread the plugin left behind must not keep this process alive


if __name__ == "__main__":
    _main(int(sys.argv[1]), int(sys.argv[2]))
