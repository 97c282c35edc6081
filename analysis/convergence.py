"""Convergence curves, once a store has them: the `convergence` view, summarised per iteration.

No store writes the view yet (another issue adds it). What is read when it exists: one row per
scenario, algorithm, run and iteration (an `iteration`, `generation` or `n_evals` column as the
x axis; rows of the first planning step only when a `step` column is there, as Tables 3-5 look
at the first step), and any further numeric columns as indicators (e.g. `hv`, `igd_plus`).
Each indicator is summarised over the runs by its median and quartiles.
"""

from __future__ import annotations

from dataclasses import dataclass

import duckdb
import pandas as pd

from analysis.derive import FIRST_STEP

VIEW = "convergence"
X_COLUMNS = ("iteration", "generation", "n_evals")  # the first one present is the x axis
# Not indicators: the keys, and sizes that are the same at every snapshot.
KEYS = ("scenario", "algorithm", "run", "step", "member", "reference_size")


@dataclass(frozen=True, eq=False)
class Convergence:
    x: str  # the x axis column
    # scenario, algorithm, x, indicator, median, q25, q75, runs; sorted by all but the values
    curves: pd.DataFrame


def _ident(name: str) -> str:
    return '"' + name.replace('"', '""') + '"'


def _literal(text: str) -> str:
    return "'" + text.replace("'", "''") + "'"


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
    xq = _ident(x)
    parts = [f"SELECT scenario, algorithm, {xq} AS x, {_literal(y)} AS indicator, "
             f"median({_ident(y)}) AS median, quantile_cont({_ident(y)}, 0.25) AS q25, "
             f"quantile_cont({_ident(y)}, 0.75) AS q75, count(DISTINCT run) AS runs "
             f"FROM {VIEW} {where} GROUP BY scenario, algorithm, {xq}" for y in ys]
    sql = " UNION ALL ".join(parts) + " ORDER BY scenario, algorithm, indicator, x"
    return Convergence(x, con.execute(sql).df())
