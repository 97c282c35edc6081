"""The Parquet result store (docs/design.md section 3.2).

``DIR/tables/<table>/scenario=<id>/algorithm=<id>/run=<NNN>.parquet``, written by the driver
only: a temp file, fsync, then ``os.replace``.  ``content_sha256`` covers every column that does
not end in ``_wall_s`` of the four run tables, file by file in sorted path order, so it does not
depend on executor, worker count or completion order.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import re
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from pipeline.tasks import RUN_TABLES

TMP_MARK = ".tmp."
_RUN_FILE = re.compile(r"scenario=([^/]+)/algorithm=([^/]+)/run=(\d+)\.parquet$")
MissionKey = tuple[str, str, int]  # (scenario, algorithm, run)
# Dictionary pages do not pay for float columns: plain pages are 3x faster and a third smaller.
WRITER_OPTIONS = {"compression": "zstd", "compression_level": 3, "use_dictionary": False,
                  "write_statistics": True}


def mission_path(root: Path, table: str, scenario: str, algorithm: str, run: int) -> Path:
    return (Path(root) / "tables" / table / f"scenario={scenario}" / f"algorithm={algorithm}"
            / f"run={run:03d}.parquet")


def write_table(table: pa.Table, path: Path) -> None:
    """Write ``table`` to ``path`` atomically, with no pandas metadata and fixed options."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.name}{TMP_MARK}{os.getpid()}")
    pq.write_table(table.replace_schema_metadata(None), tmp, **WRITER_OPTIONS)
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def write_mission(root: Path, key: tuple[str, str, int], tables: dict[str, pa.Table]) -> None:
    """Write one mission's tables; ``missions`` goes last and marks the mission complete."""
    for name in RUN_TABLES:
        write_table(tables[name], mission_path(root, name, *key))


def relative_paths(root: Path, key: tuple[str, str, int]) -> dict[str, str]:
    """Table name -> the file's path relative to the study folder (the manifest's keys)."""
    return {t: mission_path(root, t, *key).relative_to(root).as_posix() for t in RUN_TABLES}


def is_complete(root: Path, key: tuple[str, str, int]) -> bool:
    return all(mission_path(root, t, *key).exists() for t in RUN_TABLES)


def remove_mission(root: Path, key: tuple[str, str, int]) -> None:
    for t in RUN_TABLES:
        mission_path(root, t, *key).unlink(missing_ok=True)


def sweep_tmp(root: Path) -> int:
    """Delete temp files that an interrupted writer left behind; returns how many."""
    tables = Path(root) / "tables"
    stray = [p for p in tables.rglob(f"*{TMP_MARK}*")] if tables.exists() else []
    for p in stray:
        p.unlink(missing_ok=True)
    return len(stray)


def run_files(root: Path) -> list[Path]:
    """Every run-table file, sorted by relative path."""
    root = Path(root)
    files = [p for t in RUN_TABLES for p in (root / "tables" / t).rglob("*.parquet")]
    return sorted(files, key=lambda p: p.relative_to(root).as_posix())


def content_columns(table: pa.Table) -> pa.Table:
    """The hashed content: every column whose name does not end in ``_wall_s``."""
    return table.select([c for c in table.column_names if not c.endswith("_wall_s")])


def file_digest(path: Path) -> str:
    """SHA-256 of a file's content columns (:func:`table_digest` of what the file holds)."""
    return table_digest(pq.read_table(path))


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
    root = Path(root)
    return {p.relative_to(root).as_posix(): file_digest(p) for p in run_files(root)}


def combine(digests: dict[str, str]) -> str:
    h = hashlib.sha256()
    for rel in sorted(digests):
        h.update(f"{rel}\0{digests[rel]}\n".encode())
    return h.hexdigest()


def write_json(path: Path, data: dict) -> None:
    tmp = path.with_name(f"{path.name}{TMP_MARK}{os.getpid()}")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def read_manifest(root: Path) -> dict | None:
    p = Path(root) / "manifest.json"
    if not p.exists():
        return None
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError:
        return None


def complete_missions(root: Path) -> list[MissionKey]:
    """Every mission whose four run tables are all on disk, sorted by key.

    The `missions` file is written last, so it alone marks completion; the other three are
    checked too because a repaired or hand-edited store may lack one of them.
    """
    folder = Path(root) / "tables" / "missions"
    keys = []
    for path in folder.rglob("*.parquet") if folder.exists() else []:
        m = _RUN_FILE.search(path.relative_to(folder).as_posix())
        if m and TMP_MARK not in path.name:
            key = (m.group(1), m.group(2), int(m.group(3)))
            if is_complete(root, key):
                keys.append(key)
    return sorted(keys)
