"""The derived tables `metrics` and `coverage` in the store (docs/design.md section 3.2).

`derive(root)` reads the first-step archives (`fronts`) and the `missions` row of every
complete mission straight from the Parquet files, has analysis.derived_tables compute the front
indicators and writes

    DIR/tables/metrics/scenario=<id>/algorithm=<id>/part.parquet    one row per run
    DIR/tables/coverage/scenario=<id>/algorithm=<id>/part.parquet   C(algorithm, versus) per run

then rebuilds the DuckDB catalog so both are views. The files sit one per scenario x algorithm
because the catalog reads every table with the same two hive partitions (pipeline.catalog.HIVE).
They are rebuilt on every call and never hashed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa

from analysis.derived_tables import FRONT_COLUMNS, derived_tables
from pipeline import store
from pipeline.catalog import build_catalog

PART = "part.parquet"


def derived_path(root: Path, table: str, scenario: str, algorithm: str) -> Path:
    return (Path(root) / "tables" / table / f"scenario={scenario}" / f"algorithm={algorithm}"
            / PART)


def _write(root: Path, table: str, groups: dict[tuple[str, str], pa.Table]) -> set[Path]:
    written = set()
    for (s, a), data in groups.items():
        path = derived_path(root, table, s, a)
        store.write_table(data, path)
        written.add(path)
    return written


def _prune(root: Path, table: str, keep: set[Path]) -> None:
    """Drop files of an earlier derivation that this one did not rewrite, and empty folders."""
    folder = Path(root) / "tables" / table
    if not folder.exists():
        return
    for path in folder.rglob("*"):
        if path.is_file() and path not in keep:
            path.unlink()
    for d in sorted((p for p in folder.rglob("*") if p.is_dir()), key=lambda p: -len(p.parts)):
        if not any(d.iterdir()):
            d.rmdir()
    if not any(folder.iterdir()):
        folder.rmdir()


@dataclass(frozen=True)
class DeriveSummary:
    missions: int  # complete missions the tables were derived from
    metrics_rows: int
    coverage_rows: int


def derive(root: Path) -> DeriveSummary:
    """(Re)build `metrics` and `coverage` for every complete mission, then the catalog."""
    root = Path(root)
    keys = store.complete_missions(root)
    fronts = {k: store.read_file(store.mission_path(root, "fronts", *k), list(FRONT_COLUMNS))
              for k in keys}
    missions = {k: store.read_file(store.mission_path(root, "missions", *k)).to_pylist()[0]
                for k in keys}
    tables = derived_tables(fronts, missions)
    for name, groups in tables.items():
        _prune(root, name, _write(root, name, groups))
    build_catalog(root)
    rows = {name: sum(t.num_rows for t in groups.values()) for name, groups in tables.items()}
    return DeriveSummary(len(keys), rows["metrics"], rows["coverage"])
