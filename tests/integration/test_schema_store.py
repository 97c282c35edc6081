"""The data dictionary in a real store: every stored file has exactly the declared schema, the
catalog comments every column, and the `schema` command prints the dictionary. The declarations
themselves are checked in tests/test_schema.py."""

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from pipeline import schema, store
from pipeline.catalog import connect
from pipeline.config import load_config
from pipeline.runner import run_study

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "tests" / "data" / "tiny.toml"


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("schema")
    run_study(replace(load_config(TINY), runs=1), out, executor="serial")
    return out


def test_every_stored_file_has_exactly_the_declared_schema(study):
    for name in (*schema.RUN_TABLES, *schema.RECORD_TABLES):
        path = store.mission_path(study, name, "s1", "momvo", 0)
        assert pq.read_schema(path).remove_metadata() == schema.arrow_schema(name), name


def test_the_catalog_comments_every_column(study):
    con = connect(study)
    try:
        rows = con.execute("SELECT table_name, column_name, comment FROM duckdb_columns() "
                           "WHERE NOT internal ORDER BY ALL").fetchall()
    finally:
        con.close()
    seen = {(t, c) for t, c, _ in rows}
    views = {t for t, _ in seen}  # no report has run: no derived tables yet
    assert views == {*schema.RUN_TABLES, *schema.RECORD_TABLES, "algorithms"}
    declared = {(t, c.name) for t, cols in schema.dictionary().items() for c in cols
                if t in views}
    assert seen == declared
    assert all(note for _, _, note in rows)
    units = {(t, c): note for t, c, note in rows}
    assert units[("steps", "t_s")].endswith("[s]") and "km" in units[("missions",
                                                                       "path_length_km")]


def test_schema_command_prints_the_store_dictionary(study):
    r = subprocess.run([sys.executable, "-m", "pipeline", "schema", str(study)],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert "missions: one row per mission" in r.stdout
    assert any(line.split()[:2] == ["flown_min_clearance_km", "DOUBLE"]
               for line in r.stdout.splitlines())
