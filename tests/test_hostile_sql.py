"""Issue 10, defects 3 and 18: `sql` only queries, reads only the study's files, and every
refusal is one line; paths never reach SQL as text."""

import signal
import time

import pytest

from pipeline import sqlguard
from pipeline.catalog import check_root
from planner.world import ConfigError


def test_a_signal_duckdb_took_in_still_stops_the_query():
    """A Ctrl-C that DuckDB swallowed while the catalog was built (the process recorded it,
    no exception came back) stops the query the moment the wait sees it."""
    import duckdb

    from pipeline.signals import Interrupted

    con = duckdb.connect()
    stmt = sqlguard.statement("SELECT count(*) FROM range(100000000000) t(i) WHERE i % 7 = 3")
    t0 = time.monotonic()
    with pytest.raises(Interrupted) as stopped:
        sqlguard.run(con, stmt, 10, None,
                     lambda: signal.SIGINT if time.monotonic() - t0 > 0.3 else None)
    assert stopped.value.signum == signal.SIGINT and time.monotonic() - t0 < 10
    assert con.execute("SELECT 42").fetchone() == (42,)  # the query was stopped, not left running
    con.close()


def test_a_folder_duckdb_would_misread_is_refused(tmp_path):
    for name in ("a,b", "seed=3"):
        with pytest.raises(ConfigError, match="a study folder's path may not contain"):
            check_root(tmp_path / name)
