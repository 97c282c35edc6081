"""The derived tables `metrics` and `coverage` in the store (docs/design.md section 3.2).

`derive(root)` reads the first-step archives (`fronts`) and the `missions` row of every
complete mission straight from the Parquet files, has analysis.derived_tables compute the front
indicators and writes

    DIR/tables/metrics/scenario=<id>/algorithm=<id>/part.parquet    one row per run
    DIR/tables/coverage/scenario=<id>/algorithm=<id>/part.parquet   C(algorithm, versus) per run

then rebuilds the DuckDB catalog so both are views. The files sit one per scenario x algorithm
because the catalog reads every table with the same two hive partitions (pipeline.catalog.HIVE).
They are rebuilt on every call and never hashed.  A run that is about to change the study's
missions removes them and the report (:func:`forget_derived`): numbers derived from the
missions before it must not be read as the study's.
"""

from __future__ import annotations

import errno
import shutil
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa

from analysis.derived_tables import FRONT_COLUMNS, derived_tables
from pipeline import schema, store
from pipeline.catalog import CATALOG, build_catalog

PART = "part.parquet"
REPORT = "report"  # DIR/report/, which pipeline.report builds from the derived tables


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
    if folder.is_symlink():  # never delete through a link: what it points at is not ours
        folder.unlink()
        return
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


def rebuild_catalog(root: Path) -> Path:
    """:func:`pipeline.catalog.build_catalog`, its DuckDB write error (a full disk, a file size
    limit: "CHECKPOINT during DETACH failed ... Original error: Could not write file ...") as
    an OSError naming the catalog with DuckDB's reason, which the command line prints as one
    line (it was a 29-line traceback)."""
    import duckdb

    try:
        return build_catalog(root)
    except duckdb.IOException as e:
        reason = " ".join(str(e).split()).rpartition("Original error:")[2].strip()
        raise OSError(errno.EIO, f"the catalog could not be written ({reason})",
                      str(Path(root) / CATALOG)) from None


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
    rebuild_catalog(root)
    rows = {name: sum(t.num_rows for t in groups.values()) for name, groups in tables.items()}
    return DeriveSummary(len(keys), rows["metrics"], rows["coverage"])


def forget_derived(root: Path) -> bool:
    """Remove the derived tables and ``DIR/report/`` (the writer holds the lock), then rebuild
    the catalog without them; returns whether there was anything to remove.  The report is
    renamed to its temp name first, so a kill half way leaves what ``sweep_tmp`` removes, not
    half a report."""
    root = Path(root)
    found = False
    for name in schema.DERIVED_TABLES:
        folder = root / "tables" / name
        if folder.is_symlink() or folder.exists():
            _prune(root, name, set())
            found = True
    report = root / REPORT
    if report.is_symlink():
        report.unlink()
        found = True
    elif report.is_dir():
        gone = store.tmp_path(root / f".{REPORT}")  # as pipeline.atomic names a new one
        shutil.rmtree(gone, ignore_errors=True)
        report.rename(gone)
        shutil.rmtree(gone)
        found = True
    if found:
        rebuild_catalog(root)
    return found
