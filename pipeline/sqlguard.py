"""``python -m pipeline sql DIR QUERY``: a user's SQL, which may only query.

* Exactly one statement, of the type DuckDB's own parser gives SELECT: ``SELECT``, ``WITH ...
  SELECT``, ``VALUES``, ``FROM ...``, ``DESCRIBE``, ``SHOW`` and ``SUMMARIZE`` all parse as SELECT;
  COPY, ATTACH, SET, PRAGMA, CALL, INSTALL/LOAD, EXPORT, EXPLAIN ANALYZE and every write do not.
  ``PIVOT ... ON col IN (...)`` and ``UNPIVOT`` are queries; a PIVOT without ``IN`` is not: DuckDB
  runs it as two statements, the first creating an ENUM type of the column's values, and such
  a statement can wrap a COPY as well as a query, so it is refused with the form to use.
  The statement DuckDB parsed is the one executed, so no second reading of the text can differ.
* It runs on :func:`pipeline.catalog.connect`'s connection, which reads nothing outside the
  study's ``tables/`` and whose settings are locked.
* It runs in a worker thread; the main thread waits, and on ``--timeout`` or Ctrl-C interrupts
  the connection (``con.interrupt()``), so both end in one line.
* At most ``max_rows + 1`` rows are fetched: an unbounded result cannot exhaust memory.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import duckdb

from configmodel import ConfigError, first_line
from pipeline.signals import Interrupted

ALLOWED = (duckdb.StatementType.SELECT,)


@dataclass(frozen=True)
class Result:
    columns: list[str]
    rows: list[tuple]
    more: bool  # rows beyond these exist (not fetched)



def statement(sql: str) -> duckdb.Statement:
    """The single querying statement of ``sql``; anything else is one ConfigError line."""
    if not sql.strip():
        raise ConfigError("sql: the query is empty")
    try:
        found = duckdb.extract_statements(sql)
    except duckdb.Error as e:
        raise ConfigError(f"sql: {first_line(e)}") from None
    if len(found) != 1:
        raise ConfigError(f"sql: exactly one statement, please (got {len(found)})")
    kind = found[0].type
    if kind == duckdb.StatementType.LOAD:  # INSTALL parses as LOAD too
        raise ConfigError("sql: extensions are not allowed here (INSTALL and LOAD): the "
                          "query reads the study's views with DuckDB's built-in functions")
    if kind == duckdb.StatementType.MULTI:  # what DuckDB makes of a PIVOT without IN
        raise ConfigError("sql: a PIVOT must list its columns here, e.g. PIVOT missions ON "
                          "algorithm IN ('momvo', 'mssa') USING avg(path_length_km): without "
                          "IN, DuckDB first creates a type, a second statement that is not a "
                          "query")
    if kind not in ALLOWED:
        raise ConfigError(f"sql: only queries run here (SELECT, WITH ... SELECT, DESCRIBE, SHOW, "
                          f"SUMMARIZE), not {kind.name}")
    return found[0]


def run(con: duckdb.DuckDBPyConnection, stmt: duckdb.Statement, max_rows: int,
        timeout_s: float | None = None,
        signalled: Callable[[], int | None] = lambda: None) -> Result:
    """Execute ``stmt`` and fetch up to ``max_rows`` rows; a timeout, an interrupt or a DuckDB
    error is one ConfigError line (a KeyboardInterrupt stays one, after the query stopped).
    ``signalled()`` names a signal the process received, if any: the wait stops on it even when
    the KeyboardInterrupt it raised was taken in by DuckDB before the query started."""
    out: dict[str, object] = {}
    # The worker says it is done with an Event: Python 3.11's Thread.join, interrupted by
    # Ctrl-C, can mark a running thread as stopped, and the connection would close under it.
    finished = threading.Event()

    def work() -> None:
        try:
            cur = con.execute(stmt)
            cols = [d[0] for d in cur.description] if cur.description else []
            rows = cur.fetchmany(max_rows + 1) if cols else []
            out["result"] = Result(cols, rows[:max_rows], len(rows) > max_rows)
        except BaseException as e:  # reported by the main thread
            out["error"] = e
        finally:
            finished.set()

    worker = threading.Thread(target=work, name="sql", daemon=True)
    start = time.monotonic()
    try:
        worker.start()
        while not finished.is_set():
            if (signum := signalled()) is not None:
                raise Interrupted(signum)
            left = None if timeout_s is None else timeout_s - (time.monotonic() - start)
            if left is not None and left <= 0:
                raise ConfigError(f"sql: stopped after {timeout_s:g} s (--timeout)")
            finished.wait(0.1 if left is None else min(0.1, left))
    finally:  # a timeout, or Ctrl-C at any moment: the query stops before the connection closes
        while worker.ident is not None and not finished.is_set():
            try:
                con.interrupt()  # again and again: the query may not have started yet
                finished.wait(0.1)
            except KeyboardInterrupt:  # a second Ctrl-C changes nothing
                continue
    error = out.get("error")
    if isinstance(error, duckdb.InterruptException):
        raise ConfigError("sql: interrupted") from None
    if isinstance(error, duckdb.Error):
        raise ConfigError(f"sql: {first_line(error)}") from None
    if error is not None:
        raise error
    return out["result"]
