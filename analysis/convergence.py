"""Convergence curves, once a store has them: the `convergence` view, summarised per iteration.

No store writes the view yet (another issue adds it). What is read when it exists: one row per
scenario, algorithm, run and iteration (an `iteration`, `generation` or `n_evals` column as the
x axis; rows of the first planning step only when a `step` column is there, as Tables 3-5 look
at the first step), and any further numeric columns as indicators (e.g. `hv`, `igd_plus`).
Each indicator is summarised over the runs, snapshot by snapshot, by its median and quartiles.
"""

from __future__ import annotations

from dataclasses import dataclass

import duckdb
import pandas as pd

from analysis.connection import sql_ident as _ident
from analysis.connection import sql_literal as _literal
from analysis.derived_tables import FIRST_STEP

VIEW = "convergence"
X_COLUMNS = ("iteration", "generation", "n_evals")  # the first one present is the x axis
# Not indicators: the keys, and sizes that are the same at every snapshot.
KEYS = ("scenario", "algorithm", "run", "step", "member", "reference_size")


@dataclass(frozen=True, eq=False)
class Convergence:
    x: str  # the x axis column
    # scenario, algorithm, snapshot, x (median over the runs), indicator, median, q25, q75,
    # runs (that reached the snapshot); sorted by scenario, algorithm, indicator, snapshot
    curves: pd.DataFrame


def convergence(con: duckdb.DuckDBPyConnection) -> Convergence | None:
    """The summarised curves, or None when the store has no usable `convergence` view."""
    views = {r[0] for r in con.execute("SELECT table_name FROM information_schema.tables")
             .fetchall()}
    if VIEW not in views:
        return None
    cols = {r[0]: r[1] for r in con.execute(f"DESCRIBE {VIEW}").fetchall()}
    x = next((c for c in X_COLUMNS if c in cols), None)
    numeric = ("DOUBLE", "FLOAT", "INTEGER", "BIGINT", "SMALLINT", "HUGEINT", "REAL")
    ys = [c for c, t in cols.items() if c not in (*KEYS, x) and str(t).upper() in numeric]
    if x is None or not ys or not {"scenario", "algorithm", "run"} <= set(cols):
        return None
    where = f"WHERE step = {FIRST_STEP}" if "step" in cols else ""
    # The k-th snapshot of every run is one point: runs of an algorithm whose evaluations per
    # iteration vary (MOPSO, NSGA-II) then line up, at the median of their x.
    xq = _ident(x)
    ranked = (f"SELECT *, row_number() OVER (PARTITION BY scenario, algorithm, run "
              f"ORDER BY {xq}) AS snapshot FROM {VIEW} {where}")
    parts = [f"SELECT scenario, algorithm, snapshot, median({xq}) AS x, {_literal(y)} AS "
             f"indicator, median({_ident(y)}) AS median, quantile_cont({_ident(y)}, 0.25) AS "
             f"q25, quantile_cont({_ident(y)}, 0.75) AS q75, count(*) AS runs "
             f"FROM ranked GROUP BY scenario, algorithm, snapshot" for y in ys]
    sql = (f"WITH ranked AS ({ranked}) " + " UNION ALL ".join(parts)
           + " ORDER BY scenario, algorithm, indicator, snapshot")
    return Convergence(x, con.execute(sql).df())
