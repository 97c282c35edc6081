"""Reading a file a user names (a study config, a scenario, a manifest, a failure record, a
suite's solvability record): a regular file of at most a stated size, or one ConfigError line.

``stat().st_size`` bounds nothing for a device or a FIFO (it is 0 there, and ``/dev/zero`` reads
for ever), so the rule is: refuse anything but a regular file before it is opened (opening a
FIFO waits for a writer; opening some devices acts on them), open it without waiting, check
the opened file again (it may have been swapped in between), and read at most the bound plus
one byte, so a file that grew past its stat is refused too instead of read whole.

This module sits with configmodel, below ``planner``, ``dynamics``, ``analysis`` and
``pipeline``, so every layer reads user files through it.
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path
from typing import Any

from configmodel import ConfigError

__all__ = ["MAX_JSON_BYTES", "load_json", "parse_json", "read_bytes", "read_text"]

MAX_JSON_BYTES = 256 * 2**20  # a manifest of 20,000 missions is about 10 MB; refuse a runaway

_KINDS = ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket"))


def _not_regular(path: Path, mode: int, what: str) -> ConfigError:
    if stat.S_ISDIR(mode):
        return ConfigError(f"{path}: is a folder, not a {what} file")
    kind = next((name for test, name in _KINDS if test(mode)), "not a file")
    return ConfigError(f"{path}: not a regular file ({kind}); a {what} file must be one")


def read_bytes(path: str | Path, what: str, limit: int) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` of them; anything else (no
    such file, a folder, a device, a FIFO, a socket, a larger file, an unreadable one) is one
    ConfigError line naming the path and the ``what`` it should have been."""
    path = Path(path)
    try:
        mode = os.stat(path).st_mode  # before opening: a FIFO or a device is never opened
        if not stat.S_ISREG(mode):
            raise _not_regular(path, mode, what)
        # O_NONBLOCK: if a FIFO was swapped in since the stat, the open does not wait for a
        # writer; on a regular file it changes nothing
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
        try:
            mode = os.fstat(fd).st_mode
            if not stat.S_ISREG(mode):
                raise _not_regular(path, mode, what)
            chunks, left = [], limit + 1
            while left > 0 and (chunk := os.read(fd, min(left, 1 << 20))):
                chunks.append(chunk)
                left -= len(chunk)
        finally:
            os.close(fd)
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such {what} file") from None
    except OSError as e:
        raise ConfigError(f"{path}: cannot read the {what} file ({e.strerror or e})") from None
    data = b"".join(chunks)
    if len(data) > limit:
        raise ConfigError(f"{path}: larger than {limit} bytes; a {what} file holds at most "
                          f"{limit} bytes")
    return data


def read_text(path: str | Path, what: str, limit: int) -> str:
    """:func:`read_bytes` decoded as UTF-8; text that is not UTF-8 is one ConfigError line."""
    data = read_bytes(path, what, limit)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(f"{path}: not UTF-8 text ({e.reason} at byte {e.start})") from None


def parse_json(data: bytes | str, where: str) -> Any:
    """JSON text (a file's bytes, an archive member) parsed; malformed, non-UTF-8 or too deeply
    nested text (the parser recurses: 200,000 brackets overflow it) is one ConfigError line
    starting with ``where``."""
    try:
        return json.loads(data)
    except RecursionError:
        raise ConfigError(f"{where}: nested too deeply to be read") from None
    except UnicodeDecodeError as e:
        raise ConfigError(f"{where}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    except ValueError as e:  # json.JSONDecodeError
        raise ConfigError(f"{where}: not valid JSON ({e})") from None


def load_json(path: str | Path, what: str, limit: int = MAX_JSON_BYTES) -> Any:
    """A JSON file read through :func:`read_bytes` and :func:`parse_json`."""
    return parse_json(read_bytes(path, what, limit), str(path))
