"""The Parquet result store (docs/design.md section 3.2).

``DIR/tables/<table>/scenario=<id>/algorithm=<id>/run=<NNN>.parquet``, written under the study's
lock (pipeline.lock) by the driver or, when every node sees the store, by the worker that ran the
mission (pipeline.worker): a temp file ``<name>.tmp.<pid>``, fsync, then ``os.replace``; each file
carries its mission's stamp (fingerprint, inputs, own digest).  A :class:`Group` writes many
files with one filesystem sync instead of one fsync each.  ``tables/provenance/`` holds where
and when each mission ran, beside the run tables and never hashed.
``content_sha256`` covers every column that does not end in ``_wall_s`` of the four run tables,
file by file in sorted path order, so it does not depend on executor, worker count or
completion order, nor on the stamps.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import re
import shutil
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from configmodel import ConfigError
from configmodel.readfile import load_json
from pipeline.tasks import RUN_TABLES

TMP_MARK = ".tmp."
_TMP = re.compile(r"\.tmp\.(\d+)(\.wal)?$")  # <name>.tmp.<pid>, and DuckDB's <name>.tmp.<pid>.wal
_ID = r"[A-Za-z0-9_-]+"  # scenario and algorithm ids are path-safe (planner.world, config)
_RUN_FILE = re.compile(rf"scenario=({_ID})/algorithm=({_ID})/run=(\d{{3,}})\.parquet$")
MissionKey = tuple[str, str, int]  # (scenario, algorithm, run)
# Encodings by column type (benchmarks/bench_store.py measures the alternatives): floats as
# byte-stream-split (the exponent bytes of neighbouring samples line up for the codec),
# integers delta-encoded (run, step, member and counters change little row to row), strings as
# dictionaries (status, fallback: a handful of values).  Values are unchanged bit for bit.
# zstd 3 rather than LZ4 (issue 27: the store a third of its size): 7 % fewer bytes on the
# trajectories, 5-10 % on the rest, and writing matters less since the log is at 2 Hz.  No
# column statistics and no serialised Arrow schema (``store_schema``): a study's 1500 small
# files each carried 3-6 kB of both in their footers, a tenth of the paper store, and neither
# is needed: a file is one mission's row group, the declared types read back the same from the
# Parquet types, and the stamps are written as the file's own key-value metadata.
WRITER_OPTIONS = {"compression": "zstd", "compression_level": 3, "write_statistics": False,
                  "data_page_version": "2.0", "store_schema": False}
ENCODING_BY_TYPE = {"float": "BYTE_STREAM_SPLIT", "int": "DELTA_BINARY_PACKED"}
# Parquet key-value metadata each run-table file carries (pipeline.fingerprint); the content
# digest never sees it (table_digest drops schema metadata).
FINGERPRINT_KEY, INPUTS_KEY, DIGEST_KEY = "quadmvo.fingerprint", "quadmvo.inputs", "quadmvo.digest"
PROVENANCE = "provenance"  # the record table (pipeline.schema.RECORD_TABLES), never hashed
MISSION_FILES = (*RUN_TABLES, PROVENANCE)  # every file a complete mission has


@dataclass(frozen=True)
class Stamp:
    """What a run-table file says about itself: its mission's fingerprint and inputs (JSON
    text) and its own content digest; None where the file carries no such key."""

    fingerprint: str | None
    inputs: str | None
    digest: str | None

    @staticmethod
    def of(meta: dict[bytes, bytes] | None) -> Stamp:
        meta = meta or {}
        found = [meta.get(k.encode()) for k in (FINGERPRINT_KEY, INPUTS_KEY, DIGEST_KEY)]
        return Stamp(*(v.decode("utf-8", "replace") if v is not None else None for v in found))


def tmp_path(path: Path) -> Path:
    """The temp name this process writes ``path`` under: ``<name>.tmp.<pid>``."""
    return path.with_name(f"{path.name}{TMP_MARK}{os.getpid()}")


def open_new(tmp: Path):
    """Open this process's temp file for writing, never through a link: whatever sits at the
    name (a leftover of a process with this pid, or a symlink planted in a shared folder) is
    removed and the file is created afresh (``O_EXCL | O_NOFOLLOW``)."""
    tmp.unlink(missing_ok=True)
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
    return os.fdopen(fd, "wb")


def tmp_owner(path: Path) -> int | None:
    """The pid in a temp name, or None when ``path`` is not a temp name."""
    m = _TMP.search(path.name)
    return int(m.group(1)) if m else None


def pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def relative_path(table: str, scenario: str, algorithm: str, run: int) -> str:
    """A run file's path relative to the study folder, as the manifest keys it (a plain string:
    the driver books every mission's files, and pathlib costs it more than the rest)."""
    return f"tables/{table}/scenario={scenario}/algorithm={algorithm}/run={run:03d}.parquet"


def mission_path(root: Path, table: str, scenario: str, algorithm: str, run: int) -> Path:
    return Path(root) / relative_path(table, scenario, algorithm, run)


def column_encodings(schema: pa.Schema) -> dict[str, str]:
    """Column -> Parquet encoding (:data:`ENCODING_BY_TYPE`); unlisted columns (strings,
    booleans) get pyarrow's default: a dictionary, or run-length bits."""
    out = {}
    for f in schema:
        kind = ("float" if pa.types.is_floating(f.type) else
                "int" if pa.types.is_integer(f.type) else None)
        if kind:
            out[f.name] = ENCODING_BY_TYPE[kind]
    return out


def write_parquet(table: pa.Table, fh, options: dict | None = None) -> None:
    """``table`` as Parquet to an open file, with the store's encodings (or ``options``); the
    table's schema metadata becomes the file's key-value metadata (``pq.write_table`` drops it
    when the Arrow schema is not stored)."""
    if options is None:
        encodings = column_encodings(table.schema)
        options = {**WRITER_OPTIONS, "column_encoding": encodings,
                   "use_dictionary": [n for n in table.column_names if n not in encodings]}
    meta = table.schema.metadata
    with pq.ParquetWriter(fh, table.schema.remove_metadata(), **options) as writer:
        writer.write_table(table.replace_schema_metadata(None))
        if meta:
            writer.add_key_value_metadata({k.decode(): v.decode() for k, v in meta.items()})


def write_table(table: pa.Table, path: Path, metadata: dict[str, str] | None = None,
                group: Group | None = None) -> None:
    """Write ``table`` to ``path`` atomically, with fixed options and no metadata but
    ``metadata`` (no pandas key); a failed write (a full disk) leaves no temp file behind.
    With ``group`` the file is renamed into place when the group commits."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with (group.atomic(path) if group is not None else atomic(path)) as fh:
        write_parquet(table.replace_schema_metadata(metadata), fh)


def _named(e: OSError, path: Path) -> OSError:
    """``e`` with the file it concerns (neither pyarrow's nor a plain write's error names it)."""
    return e if e.filename else OSError(e.errno, e.strerror or str(e), str(path))


@contextmanager
def _through_temp(path: Path, sync: bool, place: Callable[[Path], None]):
    """Write ``path``'s temp file (fsync'd when ``sync``), then ``place(tmp)``.  A failure (a
    full disk) leaves no temp file, and its error names the file."""
    tmp = tmp_path(path)
    try:
        with open_new(tmp) as fh:
            yield fh
            if sync:
                fh.flush()
                os.fsync(fh.fileno())
        place(tmp)
    except BaseException as e:
        tmp.unlink(missing_ok=True)
        if isinstance(e, OSError):
            raise _named(e, tmp) from None
        raise


def atomic(path: Path):
    """Write ``path`` through this process's temp file: fsync, then rename over it."""
    return _through_temp(path, True, lambda tmp: os.replace(tmp, path))


def _syncfs(folder: Path) -> None:
    """Flush the filesystem holding ``folder`` (Linux ``syncfs``; elsewhere ``sync``)."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        fd = os.open(folder, os.O_RDONLY)
        try:
            if libc.syncfs(fd) == 0:
                return
        finally:
            os.close(fd)
    except (OSError, AttributeError):
        pass
    os.sync()


class Group:
    """Files written now and made durable together: their temp files are written without an
    fsync each, then :meth:`commit` syncs the filesystem once and renames every file into place
    in the order written (a mission's ``missions`` file last, as :func:`write_mission` writes
    it).  A group that is not committed leaves no temp file behind."""

    def __init__(self, root: Path):
        self.root = Path(root)
        self.pending: list[tuple[Path, Path]] = []  # (temp, final)

    def atomic(self, path: Path):
        """Write ``path``'s temp file now (no fsync); :meth:`commit` puts it in place."""
        return _through_temp(path, False, lambda tmp: self.pending.append((tmp, path)))

    def commit(self) -> None:
        if self.pending:
            _syncfs(self.root)
        for tmp, path in self.pending:
            os.replace(tmp, path)
        self.pending = []

    def abort(self) -> None:
        for tmp, _ in self.pending:
            tmp.unlink(missing_ok=True)
        self.pending = []

    def __enter__(self) -> Group:
        return self

    def __exit__(self, kind, value, tb) -> None:
        if kind is None:
            self.commit()
        else:
            self.abort()


def write_mission(root: Path, key: MissionKey, tables: dict[str, pa.Table],
                  fingerprint: str, inputs: str, digests: dict[str, str] | None = None,
                  group: Group | None = None) -> dict[str, str]:
    """Write one mission's tables, each stamped with the mission's fingerprint and inputs and
    its own digest (given in ``digests``, or computed); ``missions`` goes last and marks the
    mission complete.  Returns the digests."""
    digests = digests or {name: table_digest(tables[name]) for name in RUN_TABLES}
    for name in RUN_TABLES:
        meta = {FINGERPRINT_KEY: fingerprint, INPUTS_KEY: inputs, DIGEST_KEY: digests[name]}
        write_table(tables[name], mission_path(root, name, *key), meta, group)
    return digests


def write_provenance(root: Path, key: MissionKey, table: pa.Table,
                     group: Group | None = None) -> None:
    """The mission's provenance row (pipeline.schema.PROVENANCE), after its run tables."""
    write_table(table, mission_path(root, PROVENANCE, *key), None, group)


def relative_paths(key: MissionKey) -> dict[str, str]:
    """Table name -> the file's path relative to the study folder (the manifest's keys)."""
    return {t: relative_path(t, *key) for t in RUN_TABLES}


def is_complete(root: Path, key: MissionKey) -> bool:
    return all(mission_path(root, t, *key).is_file() for t in RUN_TABLES)


def blocked_path(root: Path, key: MissionKey) -> Path | None:
    """A folder (or other non-file) where one of the mission's files belongs, if any: the
    mission cannot be written until someone moves it away."""
    for t in MISSION_FILES:
        p = mission_path(root, t, *key)
        if p.exists() and not p.is_file():
            return p
    return None


def remove_mission(root: Path, key: MissionKey) -> None:
    """Delete the mission's files (only files: a folder in the way is reported, not removed)."""
    for t in MISSION_FILES:
        p = mission_path(root, t, *key)
        if p.is_file() or p.is_symlink():
            p.unlink(missing_ok=True)


def sweep_tmp(root: Path, locked: bool = False) -> int:
    """Delete temp files and folders that dead writers left behind; returns how many.

    A temp name carries its writer's pid: it is swept when that process is gone, or, while
    this process holds the study's lock (``locked``; no other writer can be running), when it is
    anyone's but this process's.
    """
    root = Path(root)
    candidates = list(root.glob(f"*{TMP_MARK}*")) + list(root.glob(f".*{TMP_MARK}*"))
    tables = root / "tables"
    if tables.is_dir():
        candidates += tables.rglob(f"*{TMP_MARK}*")
    swept = 0
    for p in sorted(set(candidates)):
        owner = tmp_owner(p)
        if owner is None or owner == os.getpid() or (not locked and pid_alive(owner)):
            continue
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
        swept += 1
    return swept


def check_layout(root: Path, keys: list[MissionKey]) -> None:
    """Refuse, with one line naming it, a file where the store needs a folder (or the other
    way round) before any work starts, instead of failing on it mission after mission."""
    root = Path(root)
    folders = {root / "tables", root / "failed"}
    for s, a, _ in keys:
        for t in MISSION_FILES:
            leaf = mission_path(root, t, s, a, 0).parent
            folders |= {leaf, leaf.parent, leaf.parent.parent}
    for p in sorted(folders):
        if p.exists() and not p.is_dir():
            raise ConfigError(f"{p}: is a file where the study needs a folder; move it away")
    for name in ("manifest.json", "study.duckdb"):
        p = root / name
        if p.exists() and not p.is_file():
            raise ConfigError(f"{p}: is a folder where the study needs a file; move it away")


def run_files(root: Path) -> list[Path]:
    """Every run-table file (a file named as the layout says), sorted by relative path."""
    root = Path(root)
    files = [p for t in RUN_TABLES for p in (root / "tables" / t).rglob("*.parquet")
             if p.is_file() and _RUN_FILE.fullmatch(p.relative_to(root / "tables" / t)
                                                    .as_posix())]
    return sorted(files, key=lambda p: p.relative_to(root).as_posix())


def is_run_file(rel: str) -> bool:
    """``rel`` (relative to the study folder) names a run-table file of the layout."""
    table, _, rest = rel.removeprefix("tables/").partition("/")
    return rel.startswith("tables/") and table in RUN_TABLES and bool(_RUN_FILE.fullmatch(rest))


def content_columns(table: pa.Table) -> pa.Table:
    """The hashed content: every column whose name does not end in ``_wall_s``."""
    return table.select([c for c in table.column_names if not c.endswith("_wall_s")])


def read_file(path: Path, columns: list[str] | None = None) -> pa.Table:
    """One Parquet file, whole or the named columns.

    ``pq.ParquetFile`` rather than ``pq.read_table``: read_table sets up a dataset for every
    call, about 4 ms a file, which is most of the time to read a mission's small tables; the
    table read is the same.  One thread: the callers that read many files spread them over
    threads or processes themselves.
    """
    with pq.ParquetFile(path) as f:
        return f.read(columns=columns, use_threads=False)


def file_digest(path: Path) -> str:
    """SHA-256 of a file's content columns (:func:`table_digest` of what the file holds)."""
    return table_digest(read_file(path))


def table_digest(table: pa.Table) -> str:
    """SHA-256 of a table's content columns, serialised as an Arrow IPC stream.

    Hashing the decoded columns rather than the Parquet bytes keeps the digest independent of
    compression and of pyarrow's writer version; a table and the file written from it agree.
    """
    table = content_columns(table).replace_schema_metadata(None)
    sink = io.BytesIO()
    with pa.ipc.new_stream(sink, table.schema) as writer:
        writer.write_table(table.combine_chunks())
    return hashlib.sha256(sink.getvalue()).hexdigest()


def content_digests(root: Path) -> dict[str, str]:
    """Every run-table file's :func:`file_digest`, by relative path.  Files are read on a few
    threads: pyarrow's decoding and hashlib's hashing release the GIL, so a 2-core machine
    digests a study in about half the time."""
    root = Path(root)
    files = run_files(root)
    with ThreadPoolExecutor(max_workers=min(4, os.cpu_count() or 1)) as pool:
        digests = list(pool.map(file_digest, files))  # the first failure, in file order
    return {p.relative_to(root).as_posix(): d for p, d in zip(files, digests, strict=True)}


def combine(digests: dict[str, str]) -> str:
    h = hashlib.sha256()
    for rel in sorted(digests):
        h.update(f"{rel}\0{digests[rel]}\n".encode())
    return h.hexdigest()


def write_json(path: Path, data: dict) -> None:
    """Write ``data`` to ``path`` atomically; a failed write leaves no temp file behind."""
    with atomic(path) as fh:
        fh.write((json.dumps(data, indent=2, sort_keys=True) + "\n").encode("utf-8"))


def read_manifest(root: Path) -> dict | None:
    """The manifest, or None when it is missing, unreadable or not a JSON object (a study
    whose manifest is lost is rebuilt from its files' own stamps)."""
    p = Path(root) / "manifest.json"
    if not p.is_file():
        return None
    try:  # bounded, and never a FIFO or a device swapped in since is_file (configmodel.readfile)
        data = load_json(p, "manifest")
    except ConfigError:
        return None
    return data if isinstance(data, dict) else None


def complete_missions(root: Path) -> list[MissionKey]:
    """Every mission whose four run tables are all on disk, sorted by key.

    The `missions` file is written last, so it alone marks completion; the other three are
    checked too because a repaired or hand-edited store may lack one of them.
    """
    folder = Path(root) / "tables" / "missions"
    keys = []
    for path in folder.rglob("*.parquet") if folder.is_dir() else []:
        m = _RUN_FILE.fullmatch(path.relative_to(folder).as_posix())
        if m and path.is_file():
            key = (m.group(1), m.group(2), int(m.group(3)))
            if is_complete(root, key):
                keys.append(key)
    return sorted(keys)
