"""The report's SQL: the files in analysis/sql/, run over a study's DuckDB views.

The queries sort algorithms by joining the catalog's `algorithms` view and ordering by its
`position` (the paper's order, the study's other algorithms after it by id), the one place
that order is written; the connection is opened by the caller.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import duckdb
import pandas as pd

from analysis import criteria

SQL_DIR = Path(__file__).resolve().parent / "sql"
# The views the report reads many times over (each query, the criteria, the viewer, the
# figures), small next to `trajectories`: read once each into the connection's memory.
HELD = ("missions", "steps", "metrics", "coverage", "algorithms")


def hold(con: duckdb.DuckDBPyConnection, views: tuple[str, ...] = HELD) -> None:
    """Read each of ``views`` the store has once into a temp table of the same name, which
    shadows the view for every later query on ``con`` (DuckDB resolves ``temp`` before
    ``main``): a view over a study's files opens one Parquet file per mission at every scan,
    which made each query over `missions` about 0.2 s on the paper study.  One thread keeps
    the rows in the view's scan order, so sums and averages are the same to the last bit."""
    have = {r[0] for r in con.execute("SELECT view_name FROM duckdb_views()").fetchall()}
    for view in views:
        if view in have:
            try:
                con.execute(f"CREATE TEMP TABLE {view} AS SELECT * FROM main.{view}")
            except duckdb.Error:  # e.g. a damaged file: the queries meet it and say so
                pass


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


@dataclass(frozen=True, eq=False)
class CriterionFrames:
    """The values the report's criteria are tested on, by view (analysis.criteria): the
    per-scenario means and one row per mission; None where the view cannot be queried."""

    means: dict[str, pd.DataFrame | None]
    runs: dict[str, pd.DataFrame | None]


def criterion_frames(con: duckdb.DuckDBPyConnection) -> CriterionFrames:
    """:func:`analysis.criteria.means_sql` and :func:`~analysis.criteria.runs_sql` of every
    view the report's criteria read.  A view a partial store lacks gives None; its queries are
    not failures of their own (the tables over that view already name it)."""
    def run(sql: str) -> pd.DataFrame | None:
        try:
            return con.execute(sql).df()
        except duckdb.Error:
            return None

    shown = criteria.views("report")
    return CriterionFrames({v: run(criteria.means_sql(v)) for v in shown},
                           {v: run(criteria.runs_sql(v)) for v in shown})
