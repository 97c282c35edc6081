"""``study.duckdb``: views over the Parquet tree, with relative globs and nothing hashed.

The views hold globs relative to the study folder; :func:`connect` opens the catalog read-only
and points DuckDB's ``file_search_path`` at the folder, so queries work from any directory.
The file is written with storage version v1.5.0 so the separate ``duckdb-cli`` can read it too.
"""

from __future__ import annotations

from pathlib import Path

import duckdb

from analysis import paper
from pipeline import schema

CATALOG = "study.duckdb"
HIVE = "hive_partitioning = true, hive_types = {'scenario': VARCHAR, 'algorithm': VARCHAR}"


def table_names(root: Path) -> list[str]:
    tables = Path(root) / "tables"
    if not tables.exists():
        return []
    return sorted(p.name for p in tables.iterdir() if p.is_dir() and any(p.rglob("*.parquet")))


def literal(text: str) -> str:
    """``text`` as a SQL string literal: quotes doubled, so a path can never end the string."""
    return "'" + str(text).replace("'", "''") + "'"


def _describe(con: duckdb.DuckDBPyConnection, view: str) -> None:
    """The data dictionary as comments on the view and its columns (``duckdb_columns()``)."""
    if view in schema.TABLE_DOCS:
        con.execute(f"COMMENT ON VIEW s.{view} IS {literal(schema.TABLE_DOCS[view])}")
    declared = {c.name: c for c in schema.dictionary().get(view, ())}
    for (column,) in con.execute("SELECT column_name FROM duckdb_columns() WHERE database_name "
                                 "= 's' AND table_name = ?", [view]).fetchall():
        c = declared.get(column)
        if c is not None:
            note = f"{c.doc} [{c.unit}]" if c.unit else c.doc
            con.execute(f'COMMENT ON COLUMN s.{view}."{column}" IS {literal(note)}')


def build_catalog(root: Path) -> Path:
    """(Re)write the catalog with one view per table folder; the only writer."""
    root = Path(root)
    path = root / CATALOG
    tmp = root / f".{CATALOG}.tmp"
    for p in (tmp, tmp.with_name(tmp.name + ".wal")):
        p.unlink(missing_ok=True)
    con = duckdb.connect()
    try:
        con.execute(f"ATTACH {literal(tmp.as_posix())} AS s (STORAGE_VERSION 'v1.5.0')")
        con.execute(f"SET file_search_path = {literal(root.as_posix())}")
        for name in table_names(root):
            glob = f"tables/{name}/**/*.parquet"
            con.execute(f"CREATE OR REPLACE VIEW s.{name} AS SELECT * FROM "
                        f"read_parquet({literal(glob)}, {HIVE})")
            _describe(con, name)
        _algorithms_view(con)
        con.execute("DETACH s")
    finally:
        con.close()
    tmp.replace(path)
    return path


def _algorithms_view(con: duckdb.DuckDBPyConnection) -> None:
    """`algorithms` (algorithm, position, label): the paper's order, for ORDER BY position.

    From analysis.paper; an algorithm the paper does not know has no row (its position is
    NULL), so queries sort by `position NULLS LAST, algorithm`.
    """
    rows = ", ".join(f"({literal(a)}, {i}, {literal(paper.label(a))})"
                     for i, a in enumerate(paper.ALGORITHMS, start=1))
    con.execute("CREATE OR REPLACE VIEW s.algorithms AS SELECT * FROM "
                f"(VALUES {rows}) AS t(algorithm, position, label)")
    _describe(con, "algorithms")


def connect(root: Path) -> duckdb.DuckDBPyConnection:
    """Open the study read-only: its views, resolved against the study folder."""
    root = Path(root).resolve()
    path = root / CATALOG
    if not path.exists():
        raise FileNotFoundError(f"{path}: no catalog; run `python -m pipeline run` first")
    con = duckdb.connect(str(path), read_only=True)
    con.execute(f"SET file_search_path = {literal(root.as_posix())}")
    # One thread sums floats in one order, so averages come out the same to the last bit on
    # every run; the store is small enough that a second thread buys nothing.
    con.execute("SET threads = 1")
    return con


def query(root: Path, sql: str) -> tuple[list[str], list[tuple]]:
    con = connect(root)
    try:
        cur = con.execute(sql)
        cols = [d[0] for d in cur.description] if cur.description else []
        return cols, cur.fetchall()
    finally:
        con.close()


def format_table(cols: list[str], rows: list[tuple], max_rows: int = 200) -> str:
    """A plain aligned text table."""
    def cell(v) -> str:
        if isinstance(v, float):
            return f"{v:.6g}"
        return "NULL" if v is None else str(v)

    body = [[cell(v) for v in r] for r in rows[:max_rows]]
    widths = [max([len(c)] + [len(r[i]) for r in body]) for i, c in enumerate(cols)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(cols, widths, strict=True)),
             "  ".join("-" * w for w in widths)]
    lines += ["  ".join(v.rjust(w) for v, w in zip(r, widths, strict=True)) for r in body]
    if len(rows) > max_rows:
        lines.append(f"... {len(rows) - max_rows} more rows")
    lines.append(f"({len(rows)} row{'s' if len(rows) != 1 else ''})")
    return "\n".join(lines)
