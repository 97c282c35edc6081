"""One writer per study folder: an exclusive ``flock`` on ``DIR/.lock`` (docs/design.md 3.2).

``run`` and ``report`` hold it for their whole work; a second writer is refused with one line
naming the holder (command, pid, host, start time), read from the JSON record the holder keeps
in the file.  The kernel releases a ``flock`` when its holder dies, however it dies, so a dead
holder's lock is simply taken over; its record is kept as :attr:`StudyLock.previous` (the next
run reaps the Ray processes a killed driver left behind, pipeline.rayproc).

The file is never deleted: unlinking a locked file lets a third process lock a new inode while
a second still holds the old one.  On a filesystem without ``flock`` the record decides: a
holder whose pid is alive on this host keeps the folder.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import socket
import sys
import time
from pathlib import Path
from typing import Any

from configmodel import ConfigError
from pipeline import store
from pipeline.store import pid_alive

LOCK = ".lock"
_HELD: dict[Path, StudyLock] = {}  # re-entrant within one process (report -> derive -> ...)


def _describe(record: dict[str, Any]) -> str:
    if not record:
        return "another process (it has not written its record yet)"
    return (f"`{record.get('command', '?')}` (pid {record.get('pid', '?')} on "
            f"{record.get('host', '?')}, since {record.get('started', '?')})")


def _read(fd: int) -> dict[str, Any]:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        data = json.loads(os.read(fd, 1 << 16).decode("utf-8", "replace") or "{}")
    except (OSError, ValueError, RecursionError):  # 64 KiB of brackets overflow the parser
        return {}
    return data if isinstance(data, dict) else {}


class StudyLock:
    """``with StudyLock(root, "run"):`` the caller is the study's only writer."""

    def __init__(self, root: Path, command: str):
        self.root = Path(root).resolve()
        self.command = command
        self.fd: int | None = None
        self.previous: dict[str, Any] = {}  # the record of the last holder, if it died holding
        self.record: dict[str, Any] = {}
        self._outer: StudyLock | None = None

    def __enter__(self) -> StudyLock:
        if self.root in _HELD:  # this process already holds it
            self._outer = _HELD[self.root]
            self.previous, self.record = self._outer.previous, self._outer.record
            return self
        path = self.root / LOCK
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)  # never a link
        except OSError as e:
            raise ConfigError(f"{path}: cannot create the study's lock ({e.strerror})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _read(fd)
            os.close(fd)
            raise ConfigError(f"{self.root}: in use by {_describe(holder)}; wait for it to "
                              "finish or stop it") from None
        except OSError as e:  # no flock here (some network filesystems): trust a live record
            holder = _read(fd)
            if e.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.EINVAL) or (
                    holder.get("host") == socket.gethostname()
                    and isinstance(holder.get("pid"), int) and pid_alive(holder["pid"])):
                os.close(fd)
                raise ConfigError(f"{self.root}: in use by {_describe(holder)}") from None
        self.fd = fd
        self.previous = _read(fd)
        self.record = {"command": self.command, "pid": os.getpid(),
                       "host": socket.gethostname(),
                       "started": time.strftime("%Y-%m-%d %H:%M:%S %z"),
                       "argv": sys.argv[1:]}
        self._write()
        _HELD[self.root] = self
        return self

    def note(self, **items: Any) -> None:
        """Add items to the holder's record (e.g. the Ray processes it started)."""
        owner = self._outer or self
        owner.record.update(items)
        owner._write()

    def _write(self) -> None:
        data = json.dumps(self.record, sort_keys=True).encode()
        try:
            os.ftruncate(self.fd, 0)
            os.pwrite(self.fd, data, 0)
            os.fsync(self.fd)
        except OSError:  # a full disk must not stop the run; the lock itself still holds
            pass

    def __exit__(self, *exc) -> None:
        if self._outer is not None:
            return
        _HELD.pop(self.root, None)
        try:
            os.ftruncate(self.fd, 0)  # an empty record: nobody holds it
        except OSError:
            pass
        fcntl.flock(self.fd, fcntl.LOCK_UN)
        os.close(self.fd)
        self.fd = None


def refuse_if_held(root: Path, reader: str) -> None:
    """Refuse, in one line, to read a study folder while another process writes it (a ``run``
    or a ``report`` holding its lock): mid-run its manifest, catalog and tables are not yet
    what the study will hold, and the reader's own error would mislead.  The holder's record
    says who; a record left by a holder that died (its pid alive again by chance) is told
    apart by taking the lock shared for an instant, which only a live holder prevents."""
    root = Path(root).resolve()
    if root in _HELD:  # this process is the writer (report reads what it derives)
        return
    try:
        fd = os.open(root / LOCK, os.O_RDONLY | os.O_NOFOLLOW)
    except OSError:  # never locked: nobody has written here
        return
    try:
        holder = _read(fd)
        pid = holder.get("pid")
        if not isinstance(pid, int) or holder.get("host") != socket.gethostname() \
                or not pid_alive(pid):
            return  # an empty record (released) or a dead holder's
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            pass  # held: refused below
        except OSError:
            pass  # no flock on this filesystem: the live record decides
        else:
            fcntl.flock(fd, fcntl.LOCK_UN)
            return
    finally:
        os.close(fd)
    raise ConfigError(f"{root}: a {holder.get('command', 'writer')} (pid {pid}) holds this "
                      f"folder; run `{reader}` again when it has finished")


def locked(command: str):
    """Decorate ``fn(root, ...)`` so that it runs holding ``root``'s lock (a missing folder is
    left to ``fn``, which says so in its own words)."""
    import functools

    def wrap(fn):
        @functools.wraps(fn)
        def inner(root, *args, **kwargs):
            if not Path(root).is_dir():
                return fn(root, *args, **kwargs)
            with StudyLock(root, command):
                store.sweep_tmp(root, locked=True)  # a dead writer's temp files
                return fn(root, *args, **kwargs)
        return inner
    return wrap
