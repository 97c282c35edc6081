"""The one way the project opens a DuckDB connection: open, set up, hand out, always close.

Every reader of a study (``sql``, ``report``, ``verify``, ``compare``, ...) and the writer of
``study.duckdb`` open their connection here, so the settings that make sums reproducible (one
thread) and the order of the set-up (views first, then the caller's locks) are written once.
It lives in ``analysis`` because both layers may import it (``pipeline`` imports ``analysis``,
never the reverse); it knows nothing of a study's files: the caller's ``setup`` builds the views.

A caller that locks the connection down (pipeline.catalog's reader: no file outside the study's
tables, no extension, ``lock_configuration``) passes those statements as ``settings``; they run
after ``setup``, in the order given, so the views can still read their files while being made.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import duckdb

Connection = duckdb.DuckDBPyConnection

# One thread sums floats in one order, so averages come out the same to the last bit on every
# run; the stores are small enough that a second thread buys nothing.  A long read drew a
# progress bar on the console.
READER_SETTINGS = ("SET threads = 1", "SET enable_progress_bar = false")


def sql_literal(text: str) -> str:
    """``text`` as a SQL string literal: quotes doubled, so a path can never end the string."""
    return "'" + str(text).replace("'", "''") + "'"


def sql_ident(name: str) -> str:
    """``name`` as a quoted SQL identifier."""
    return '"' + str(name).replace('"', '""') + '"'


def open_connection(setup: Callable[[Connection], None] | None = None,
                    settings: Sequence[str] = (), *, database: str = ":memory:",
                    search_path: Path | None = None,
                    defaults: Sequence[str] = READER_SETTINGS) -> Connection:
    """A new connection: ``defaults``, ``file_search_path`` (when given), ``setup(con)``, then
    ``settings`` in order; closed again if any of it fails.  The caller closes it (or uses
    :func:`opened`)."""
    con = duckdb.connect(database)
    try:
        for statement in defaults:
            con.execute(statement)
        if search_path is not None:
            con.execute(f"SET file_search_path = {sql_literal(Path(search_path).as_posix())}")
        if setup is not None:
            setup(con)
        for statement in settings:
            con.execute(statement)
    except BaseException:
        con.close()
        raise
    return con


@contextmanager
def opened(setup: Callable[[Connection], None] | None = None, settings: Sequence[str] = (),
           *, database: str = ":memory:", search_path: Path | None = None,
           defaults: Sequence[str] = READER_SETTINGS) -> Iterator[Connection]:
    """:func:`open_connection` as a ``with`` block: the connection is closed on every exit."""
    con = open_connection(setup, settings, database=database, search_path=search_path,
                          defaults=defaults)
    try:
        yield con
    finally:
        con.close()


def fetch(con: Connection, sql: str, params: Sequence = ()) -> tuple[list[str], list[tuple]]:
    """The column names and every row of one query."""
    cur = con.execute(sql, list(params))
    cols = [d[0] for d in cur.description] if cur.description else []
    return cols, cur.fetchall()
