"""Issue 26, the store readers without a study (unit tier): where ``compare --out`` may write,
the sql guard's reasons, the sql sandbox's temp directory and links, verify's hint. The same
on real stores, through the command line: tests/integration/test_hostile_compare_study.py and
test_hostile_archive_study.py."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pipeline import compare, sqlguard, verify
from pipeline.catalog import reading
from planner.world import ConfigError


def fake_study(root: Path) -> Path:
    (root / "tables" / "missions").mkdir(parents=True)
    (root / "manifest.json").write_text(json.dumps({"files": {}}))
    return root


@pytest.fixture
def stores(tmp_path):
    mine, ref = fake_study(tmp_path / "mine"), fake_study(tmp_path / "ref")
    return tmp_path, [compare.Store(str(mine), mine, {}, None),
                 compare.Store(str(ref), ref, {}, None)]


@pytest.mark.parametrize("where, needle", [
    ("mine", "holds the store"), ("ref", "holds the store"), (".", "holds the store"),
    ("ref/tables", "is inside the store"), ("mine/tables/missions", "is inside the store"),
    ("ref/compare", "is inside the store"), ("someone", "exists and was not written by compare"),
    ("file", "exists and is not a folder"), ("link", "is a symbolic link"),
])
def test_compare_out_is_refused_where_replacing_it_would_delete_something(stores, where,
                                                                          needle):
    tmp, inputs = stores
    (tmp / "someone").mkdir()
    (tmp / "someone" / "thesis.tex").write_text("years of work")
    (tmp / "file").write_text("x")
    (tmp / "link").symlink_to(tmp / "someone")
    out = tmp / where
    with pytest.raises(ConfigError, match=f"--out {out}: {needle}"):
        compare.check_out(out, inputs, tmp / "mine" / "compare")


def test_compare_out_may_be_new_empty_its_own_or_the_default(stores):
    tmp, inputs = stores
    default = tmp / "mine" / "compare"
    for out in (tmp / "new", default):
        compare.check_out(out, inputs, default)
    (tmp / "empty").mkdir()
    compare.check_out(tmp / "empty", inputs, default)
    own = tmp / "own"
    own.mkdir()
    (own / "compare.md").write_text("old")
    (own / compare.MARKER).write_text(compare.MARKER_TEXT)
    compare.check_out(own, inputs, default)
    (own / compare.MARKER).write_text("forged, or another tool's")
    with pytest.raises(ConfigError, match="was not written by compare"):
        compare.check_out(own, inputs, default)


@pytest.mark.parametrize("query, needle", [
    ("INSTALL httpfs", "extensions are not allowed here (INSTALL and LOAD)"),
    ("LOAD httpfs", "extensions are not allowed here (INSTALL and LOAD)"),
    ("PIVOT missions ON algorithm USING avg(path_length_km)", "a PIVOT must list its columns"),
    ("COPY (PIVOT missions ON algorithm USING count(*)) TO 'x.csv'", "a PIVOT must list"),
])
def test_the_guard_gives_the_reason(query, needle):
    """Before: `not LOAD` and `not MULTI`."""
    with pytest.raises(ConfigError) as e:
        sqlguard.statement(query)
    assert needle in str(e.value)


def test_a_pivot_listing_its_columns_and_unpivot_are_queries():
    for q in ("PIVOT missions ON algorithm IN ('a', 'b') USING count(*)",
              "UNPIVOT missions ON a, b INTO NAME k VALUE v",
              "FROM missions PIVOT (count(*) FOR algorithm IN ('a'))"):
        sqlguard.statement(q)


def test_duckdbs_temp_directory_is_private_and_removed(tmp_path, monkeypatch):
    """Before: DuckDB's temp directory <cwd>/.tmp was an allowed directory; linked to /etc,
    read_text('.tmp/passwd') printed it."""
    study = fake_study(tmp_path / "s")
    (tmp_path / ".tmp").symlink_to("/etc")
    monkeypatch.chdir(tmp_path)
    with reading(study) as con:
        temp = Path(con.execute("SELECT current_setting('temp_directory')").fetchone()[0])
        assert temp.is_dir() and temp.stat().st_mode & 0o077 == 0 and temp != Path(".tmp")
        with pytest.raises(Exception, match="file system operations are disabled"):
            con.execute("SELECT * FROM read_text('.tmp/hostname')").fetchall()
    assert not temp.exists()


def test_a_linked_tables_or_a_link_under_it_is_refused(tmp_path):
    """Before: a study whose tables is a link to / read /etc/passwd."""
    linked = tmp_path / "linked"
    linked.mkdir()
    (linked / "manifest.json").write_text(json.dumps({"files": {}}))
    (linked / "tables").symlink_to("/")
    with pytest.raises(ConfigError, match="tables: is a symbolic link"):
        with reading(linked):
            pass
    inner = fake_study(tmp_path / "inner")
    (inner / "tables" / "missions" / "etc").symlink_to("/etc")
    with pytest.raises(ConfigError, match="a symbolic link inside the study's tables/"):
        with reading(inner):
            pass


def test_verify_hint_says_what_run_does_and_does_not():
    """Before: `run` was said to handle foreign files, which it leaves alone."""
    foreign = [f"tables/x.txt: {verify.FOREIGN}"]
    unrecorded = [f"tables/missions/a.parquet: {verify.UNRECORDED}"]
    hint = verify.hint
    damaged = ["tables/missions/b.parquet: missing"]
    assert "run" not in hint(foreign, "D").split(";")[0].split("(")[0]
    assert "`run` leaves them where they are" in hint(foreign, "D")
    assert hint(unrecorded, "D").endswith("records the unrecorded files")
    both = hint(damaged + unrecorded + foreign, "D")
    assert "redoes the damaged missions and records the unrecorded files" in both
    assert "move the 1 file(s)" in both


def test_a_deeply_nested_or_deflated_index_is_one_line(tmp_path):
    """Before: a 200,000-deep nested ARCHIVE.json gave a RecursionError traceback, and a
    deflated one was inflated into memory whatever its size."""
    import zipfile

    from pipeline import bundle

    deep, deflated = tmp_path / "deep.zip", tmp_path / "deflated.zip"
    with zipfile.ZipFile(deep, "w") as z:
        z.writestr(bundle.INDEX, "[" * 200_000 + "]" * 200_000)
    with zipfile.ZipFile(deflated, "w") as z:
        z.writestr(bundle.INDEX, " " * 1000 + "{}", zipfile.ZIP_DEFLATED)
    with pytest.raises(ConfigError, match=r"ARCHIVE\.json: nested too deeply to be read"):
        bundle.read_index(deep)
    with pytest.raises(ConfigError, match=r"ARCHIVE\.json: not a stored member"):
        bundle.read_index(deflated)
