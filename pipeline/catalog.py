"""The study's views: over exactly the study's own files, and reachable only read-only.

The views list their files explicitly (:func:`catalog_files`): the run tables read the files the
manifest records, the derived tables the ``part.parquet`` files of the layout whose columns are
the declared ones.  A foreign file under ``tables/`` (another schema, not Parquet at all, a
folder named like a table) is therefore never read: it cannot break a view or a query, and
``verify`` names it.

* ``study.duckdb`` (:func:`build_catalog`, under the writer's lock) holds the views with paths
  relative to the study folder, for the separate ``duckdb-cli`` (storage version v1.5.0);
  it is a build artefact, never hashed.
* :func:`connect` (and :func:`reading`, its ``with`` form), the project's own reader (``sql``,
  ``report``, ``verify``), builds the same views in an in-memory database with absolute paths
  (through analysis.connection, the one place a connection is opened), then locks DuckDB
  down: no file outside ``DIR/tables/`` (``enable_external_access = false`` with
  ``allowed_directories``, the real path of a ``tables/`` holding no symbolic link, and a
  private temp directory), no extension loading, and ``lock_configuration`` so no statement
  can undo it.  One thread, so sums come out the same to the last bit.

Every statement that names a path or a text takes it through :func:`literal` (quotes doubled)
and every identifier through :func:`ident`; nothing from a user or a folder name is pasted
into SQL otherwise.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
import weakref
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import pyarrow.parquet as pq

from analysis import paper
from analysis.connection import (
    Connection,
    fetch,
    open_connection,
    opened,
    sql_ident,
    sql_literal,
)
from configmodel import ConfigError
from pipeline import schema, store

CATALOG = "study.duckdb"
HIVE = "hive_partitioning = true, hive_types = {'scenario': VARCHAR, 'algorithm': VARCHAR}"
_DERIVED_FILE = re.compile(rf"tables/({'|'.join(schema.DERIVED_TABLES)})/scenario=[A-Za-z0-9_-]+"
                           r"/algorithm=[A-Za-z0-9_-]+/part\.parquet")
_ALGORITHM_IN_PATH = re.compile(r"/algorithm=([A-Za-z0-9_-]+)/")
# DuckDB splits file_search_path at commas, reads key=value folders as hive partitions and
# expands glob patterns (a backslash escapes one) in every file name it is given
UNSAFE_IN_ROOT = (",", "=", "*", "?", "[", "]", "{", "}", "\\")


# a path or a text in SQL (quotes doubled), an identifier (quoted): analysis.connection's
literal, ident = sql_literal, sql_ident


def check_root(root: Path) -> Path:
    """The study folder as an absolute path, refused (one line) if DuckDB would misread it."""
    path = Path(root).resolve()
    bad = [c for c in UNSAFE_IN_ROOT if c in path.as_posix()]
    if bad:
        raise ConfigError(f"{path}: a study folder's path may not contain "
                          f"{' or '.join(map(repr, bad))} (DuckDB reads ',' as a list, "
                          "'key=value' folders as columns and * ? [ ] { } \\ as a pattern)")
    return path


def _declared_columns(name: str) -> list[str]:
    return [c.name for c in schema.dictionary()[name] if c not in schema.PARTITIONS]


def is_derived_file(root: Path, rel: str) -> bool:
    """``rel`` is a derived table's file: named as the layout says, its columns the declared."""
    if not _DERIVED_FILE.fullmatch(rel) or not (Path(root) / rel).is_file():
        return False
    try:
        names = pq.read_schema(Path(root) / rel).names
    except Exception:  # not Parquet, truncated
        return False
    return names == _declared_columns(rel.split("/")[1])


def catalog_files(root: Path) -> dict[str, list[str]]:
    """Table name -> the relative paths of the files its view reads, sorted."""
    root = Path(root)
    out: dict[str, list[str]] = {}
    manifest = store.read_manifest(root) or {}
    files = manifest.get("files")
    for rel in sorted(files) if isinstance(files, dict) else []:
        if isinstance(rel, str) and store.is_run_file(rel) and (root / rel).is_file():
            out.setdefault(rel.split("/")[1], []).append(rel)
    for rel in out.get("missions", []):  # a recorded mission's provenance, when it has one
        prov = rel.replace("tables/missions/", f"tables/{store.PROVENANCE}/", 1)
        if (root / prov).is_file():
            out.setdefault(store.PROVENANCE, []).append(prov)
    for name in schema.DERIVED_TABLES:
        folder = root / "tables" / name
        for path in sorted(folder.rglob("part.parquet")) if folder.is_dir() else []:
            rel = path.relative_to(root).as_posix()
            if is_derived_file(root, rel):
                out.setdefault(name, []).append(rel)
    return out


def _describe(con: Connection, database: str, view: str) -> None:
    """The data dictionary as comments on the view and its columns (``duckdb_columns()``)."""
    target = f"{ident(database)}.{ident(view)}"
    if view in schema.TABLE_DOCS:
        con.execute(f"COMMENT ON VIEW {target} IS {literal(schema.TABLE_DOCS[view])}")
    declared = {c.name: c for c in schema.dictionary().get(view, ())}
    for (column,) in con.execute("SELECT column_name FROM duckdb_columns() WHERE database_name "
                                 "= ? AND table_name = ?", [database, view]).fetchall():
        c = declared.get(column)
        if c is not None:
            note = f"{c.doc} [{c.unit}]" if c.unit else c.doc
            con.execute(f"COMMENT ON COLUMN {target}.{ident(column)} IS {literal(note)}")


def _views(con: Connection, database: str, files: dict[str, list[str]],
           base: str) -> None:
    """One view per table over its files (``base`` + relative path), plus ``algorithms``."""
    for name in sorted(files):
        listed = ", ".join(literal(base + rel) for rel in files[name])
        con.execute(f"CREATE OR REPLACE VIEW {ident(database)}.{ident(name)} AS SELECT * FROM "
                    f"read_parquet([{listed}], {HIVE})")
        _describe(con, database, name)
    _algorithms_view(con, database, files)


def _algorithms_view(con: Connection, database: str, files: dict[str, list[str]]) -> None:
    """`algorithms` (algorithm, position, label): the order every query sorts algorithms by.

    The paper's five in its column order (analysis.paper.ordered), then every other algorithm
    of the study by id, so `JOIN algorithms USING (algorithm) ... ORDER BY position` is the
    whole rule; the SQL never repeats it.
    """
    present = {m[1] for rels in files.values() for rel in rels
               if (m := _ALGORITHM_IN_PATH.search(rel))}
    rows = ", ".join(f"({literal(a)}, {i}, {literal(paper.label(a))})"
                     for i, a in enumerate(paper.ordered([*paper.ALGORITHMS, *present]),
                                           start=1))
    con.execute(f"CREATE OR REPLACE VIEW {ident(database)}.algorithms AS SELECT * FROM "
                f"(VALUES {rows}) AS t(algorithm, position, label)")
    _describe(con, database, "algorithms")


def build_catalog(root: Path) -> Path:
    """(Re)write ``study.duckdb``, the views with relative paths (the writer holds the lock)."""
    root = check_root(root)
    path = root / CATALOG
    tmp = store.tmp_path(root / f".{CATALOG}")
    wal = tmp.with_name(tmp.name + ".wal")
    for leftover in (tmp, wal):  # this process's name; never write through a planted link
        leftover.unlink(missing_ok=True)

    def write(con: Connection) -> None:
        con.execute(f"ATTACH {literal(tmp.as_posix())} AS s (STORAGE_VERSION 'v1.5.0')")
        con.execute("BEGIN TRANSACTION")  # one commit for every view and comment, not one each
        _views(con, "s", catalog_files(root), base="")
        con.execute("COMMIT")
        con.execute("DETACH s")

    try:
        open_connection(write, search_path=root, defaults=()).close()  # closed if it fails
        os.replace(tmp, path)
    except BaseException:
        for p in (tmp, wal):
            p.unlink(missing_ok=True)
        raise
    return path


def link_under(folder: Path) -> Path | None:
    """The first symbolic link found under ``folder`` (itself excepted), or None."""
    stack = [os.fspath(folder)]
    while stack:
        with os.scandir(stack.pop()) as entries:
            for e in entries:
                if e.is_symlink():
                    return Path(e.path)
                if e.is_dir(follow_symlinks=False):
                    stack.append(e.path)
    return None


def _tables(root: Path) -> Path:
    """``DIR/tables`` by its real path, refused (one line) when it or anything under it is a
    symbolic link: DuckDB allows a directory by its name, and the system would follow a link
    out of it (``tables -> /`` read /etc/passwd)."""
    tables = root / "tables"
    if tables.is_symlink():
        raise ConfigError(f"{tables}: is a symbolic link; a study's tables/ must be a folder "
                          "of its own")
    link = link_under(tables) if tables.is_dir() else None
    if link is not None:
        raise ConfigError(f"{link}: a symbolic link inside the study's tables/; queries may "
                          "read only the study's own files: move it away")
    return Path(os.path.realpath(tables))


def _locks(root: Path, scratch: Path) -> tuple[str, ...]:
    """The reader's lock-down, set after its views: DuckDB's temp directory a private folder
    (``scratch``, set first: DuckDB allows its temp directory, by default ``<cwd>/.tmp``, which
    anyone could link to /etc), nothing else outside ``DIR/tables/``, no extension, and no
    statement may change a setting again."""
    tables = literal(_tables(root).as_posix() + "/")
    return (f"SET temp_directory = {literal(Path(scratch).as_posix())}",
            f"SET allowed_directories = [{tables}]",
            "SET enable_external_access = false",
            "SET autoinstall_known_extensions = false",
            "SET autoload_known_extensions = false",
            "SET lock_configuration = true")


def _reader(root: Path, scratch: Path) -> tuple[Callable[[Connection], None], tuple[str, ...]]:
    """The set-up and the settings of :func:`connect` for the study at ``root``."""
    root = check_root(root)
    if store.read_manifest(root) is None:
        raise FileNotFoundError(f"{root / 'manifest.json'}: missing or unreadable; run "
                                f"`python -m pipeline run CONFIG --out {root}` first")
    locks = _locks(root, scratch)  # the tables/ checks before any view reads a file
    files = catalog_files(root)
    return (lambda con: _views(con, "memory", files, base=root.as_posix() + "/")), locks


def _scratch() -> Path:
    """A new private folder (mode 0700) for DuckDB's temp files."""
    return Path(tempfile.mkdtemp(prefix="quadmvo-duckdb-"))


def connect(root: Path) -> Connection:
    """The study's views, read-only, in a database that can read nothing but ``DIR/tables/``
    (and its own private temp folder, removed when the connection is collected); the caller
    closes it (:func:`reading` closes it for them).

    Raises FileNotFoundError for a folder without a manifest (no study, or a lost manifest
    that ``run`` rebuilds).
    """
    scratch = _scratch()
    try:
        con = open_connection(*_reader(root, scratch))
    except BaseException:
        shutil.rmtree(scratch, ignore_errors=True)
        raise
    weakref.finalize(con, shutil.rmtree, scratch, True)
    return con


@contextmanager
def reading(root: Path) -> Iterator[Connection]:
    """:func:`connect` as a ``with`` block: the connection is closed, and its temp folder
    removed, on every exit."""
    scratch = _scratch()
    try:
        with opened(*_reader(root, scratch)) as con:
            yield con
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def query(root: Path, sql: str) -> tuple[list[str], list[tuple]]:
    """One internal query (the project's own SQL); user SQL goes through pipeline.sqlguard."""
    with reading(root) as con:
        return fetch(con, sql)


def format_table(cols: list[str], rows: list[tuple], max_rows: int = 200,
                 more: bool = False) -> str:
    """A plain aligned text table; ``more``: rows beyond ``rows`` exist but were not fetched."""
    def cell(v) -> str:
        if isinstance(v, float):
            return f"{v:.6g}"
        return "NULL" if v is None else str(v)

    body = [[cell(v) for v in r] for r in rows[:max_rows]]
    widths = [max([len(c)] + [len(r[i]) for r in body]) for i, c in enumerate(cols)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(cols, widths, strict=True)),
             "  ".join("-" * w for w in widths)]
    lines += ["  ".join(v.rjust(w) for v, w in zip(r, widths, strict=True)) for r in body]
    if more:
        lines.append(f"... more rows (the first {max_rows} shown; --max-rows shows more)")
        lines.append(f"(more than {max_rows} rows)")
        return "\n".join(lines)
    if len(rows) > max_rows:
        lines.append(f"... {len(rows) - max_rows} more rows")
    lines.append(f"({len(rows)} row{'s' if len(rows) != 1 else ''})")
    return "\n".join(lines)
