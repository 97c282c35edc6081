"""The report's SQL: the files in analysis/sql/, run over a study's DuckDB views.

The queries sort algorithms by the catalog's `algorithms` view (the paper's order, unknown
ones last by id); the connection is opened by the caller.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import duckdb
import pandas as pd

SQL_DIR = Path(__file__).resolve().parent / "sql"


def run_sql(con: duckdb.DuckDBPyConnection, name: str) -> pd.DataFrame:
    """Run analysis/sql/<name>.sql over the study's views and return its rows."""
    return con.execute((SQL_DIR / f"{name}.sql").read_text(encoding="utf-8")).df()


@dataclass(frozen=True)
class QueryFailure:
    """A query that could not run on this store, e.g. a view a partial store lacks."""

    name: str
    error: str  # the first line of DuckDB's message


def try_sql(con: duckdb.DuckDBPyConnection, names: list[str] | tuple[str, ...],
            ) -> tuple[dict[str, pd.DataFrame | None], list[QueryFailure]]:
    """`run_sql` of every name; None, and a failure, for those that cannot run."""
    frames: dict[str, pd.DataFrame | None] = {}
    failures = []
    for name in names:
        try:
            frames[name] = run_sql(con, name)
        except duckdb.Error as e:
            frames[name] = None
            failures.append(QueryFailure(name, str(e).strip().splitlines()[0]))
    return frames, failures
