"""The report's SQL: the files in analysis/sql/, run over the study's DuckDB views."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

SQL_DIR = Path(__file__).resolve().parent / "sql"


def sql_files() -> list[Path]:
    return sorted(SQL_DIR.glob("*.sql"))


def run_sql(con, name: str) -> pd.DataFrame:
    """Run analysis/sql/<name>.sql over the study's views and return its rows."""
    return con.execute((SQL_DIR / f"{name}.sql").read_text(encoding="utf-8")).df()


def try_sql(con, name: str, notes: list[str]) -> pd.DataFrame | None:
    """`run_sql`, or None with a note when the query cannot run on this store."""
    import duckdb

    try:
        return run_sql(con, name)
    except duckdb.Error as e:  # a view missing in a partial store, e.g. no coverage yet
        notes.append(f"`{name}.sql` could not run: {str(e).strip().splitlines()[0]}")
        return None
