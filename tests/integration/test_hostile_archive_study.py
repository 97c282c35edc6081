"""Issue 26 on a real store: an archive is extracted only when it is exactly what the format
says (hostile zips built here: a deflated member, an extra member, a member the manifest does
not list, a total over the bound), a refused extraction leaves nothing, a cached extraction is
checked each time it is used; `archive --out` refuses what it would overwrite; the `sql`
sandbox has no way out through DuckDB's temp directory or a linked tables/; verify's hint
says only what is true."""

from __future__ import annotations

import json
import shutil
import zipfile
from pathlib import Path

import pytest
from hostile import ENV, cli, config, one_line

from pipeline import bundle
from pipeline.runner import run_study
from planner.world import ConfigError


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("arc") / "tiny"
    run_study(config(runs=1), out, executor="serial")
    return out


@pytest.fixture(scope="module")
def packed(study, tmp_path_factory):
    return bundle.pack(study, tmp_path_factory.mktemp("zip") / "tiny.zip").path


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADMVO_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


def members(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as z:
        return {n: z.read(n) for n in z.namelist()}


def rezip(path: Path, items: dict[str, bytes], deflated: set[str] = frozenset(),
          index_extra: dict[str, bytes] | None = None) -> Path:
    """An archive of ``items`` (ARCHIVE.json rewritten to vouch for every member, so only the
    new checks can refuse it); ``deflated`` members compressed."""
    import hashlib

    items = dict(items)
    index = json.loads(items.pop(bundle.INDEX))
    index["members"] = {n: hashlib.sha256(b).hexdigest() for n, b in items.items()}
    with zipfile.ZipFile(path, "w") as z:
        z.writestr(bundle.INDEX, json.dumps(index))
        for name, data in items.items():
            z.writestr(name, data, zipfile.ZIP_DEFLATED if name in deflated
                       else zipfile.ZIP_STORED)
    return path


def left_in(cache: Path) -> list[str]:
    return [p.name for p in (cache / "archives").iterdir()] if (cache / "archives").is_dir() \
        else []


def test_a_deflated_bomb_is_refused_before_a_byte_is_written(packed, tmp_path, cache):
    """Before: a 2.2 MB zip listing a deflated 1 GiB member left 1.1 GB in the cache for good
    and `sql` opened it (here 64 MB of zeros, deflated to ~64 kB)."""
    items = members(packed)
    rel = next(n for n in items if n.startswith("tables/steps/"))
    items[rel] = bytes(64 << 20)
    bomb = rezip(tmp_path / "bomb.zip", items, deflated={rel})
    assert bomb.stat().st_size < 1 << 20
    one_line(cli("sql", bomb, "SELECT 1", env={**ENV, "QUADMVO_CACHE": str(cache)}),
             f"{rel}: compressed; a study archive stores its members uncompressed")
    assert left_in(cache) == []


@pytest.mark.parametrize("case, needle", [
    ("extra", "tables/steps/junk.parquet: is not a run file the manifest lists"),
    ("unlisted", "not in the index"),
    ("report", "report/report.md: would land"),
])
def test_only_the_manifest_and_its_run_files_are_accepted(packed, tmp_path, cache, case,
                                                          needle):
    items = members(packed)
    if case == "extra":  # vouched for by the index, not by the manifest
        items["tables/steps/junk.parquet"] = b"x" * 100
        path = rezip(tmp_path / "x.zip", items)
    elif case == "unlisted":  # in the zip, not in the index
        path = tmp_path / "x.zip"
        shutil.copy(packed, path)
        with zipfile.ZipFile(path, "a") as z:
            z.writestr("tables/missions/x.parquet", b"x")
        needle = "tables/missions/x.parquet: not in the index"
    else:
        items["report/report.md"] = b"hello"
        path = rezip(tmp_path / "x.zip", items)
        needle = "member 'report/report.md' would land outside the study folder"
    with pytest.raises(ConfigError, match=needle.replace("(", r"\(").replace(".", r"\.")):
        bundle.study_folder(path)
    assert left_in(cache) == []


def test_a_total_over_the_bound_or_the_free_space_is_refused(packed, cache, monkeypatch):
    size = sum(len(b) for b in members(packed).values())
    monkeypatch.setattr(bundle, "MAX_BYTES", size // 2)
    with pytest.raises(ConfigError, match=r"more than the 0\.0 GB an archive may"):
        bundle.study_folder(packed)
    monkeypatch.setattr(bundle, "MAX_BYTES", 1 << 40)
    usage = shutil.disk_usage(Path(__file__).parent)
    monkeypatch.setattr(bundle, "HEADROOM", usage.free)  # no room left
    with pytest.raises(ConfigError, match="MB free"):
        bundle.study_folder(packed)
    assert left_in(cache) == []


def test_an_archive_whose_files_are_not_its_manifests_is_removed(packed, tmp_path, cache):
    """The index vouches for the bytes, the manifest for the content: a crafted archive whose
    run file differs from the manifest's digest is refused and its extraction removed."""
    items = members(packed)
    a = next(n for n in items if n.startswith("tables/steps/"))
    other = next(n for n in items if n.startswith("tables/trajectories/"))
    items[a] = items[other]  # a readable Parquet file, the wrong content
    path = rezip(tmp_path / "x.zip", items)
    with pytest.raises(ConfigError, match=f"{a}: content does not match its digest"):
        bundle.study_folder(path)
    assert left_in(cache) == []


def test_an_edited_or_planted_cached_extraction_is_refused(packed, cache):
    """Before: an edited cached extraction, or a pre-created archives/<sha256>/, was read as
    is."""
    root = bundle.study_folder(packed)
    rel = next(r for r in json.loads((root / "manifest.json").read_text())["files"])
    target = root / rel
    target.chmod(0o644)
    target.write_bytes(target.read_bytes()[:-1] + b"\0")
    with pytest.raises(ConfigError, match=f"{target}: does not match the archive"):
        bundle.study_folder(packed)
    shutil.rmtree(root)
    root.mkdir()  # planted: a folder under the archive's key, without the run files
    (root / "manifest.json").write_text("{}")
    with pytest.raises(ConfigError, match="the cached extraction of .* is not the archive's"):
        bundle.study_folder(packed)


def test_archive_out_never_overwrites_what_is_not_an_archive(study, tmp_path):
    """Before: a folder, a missing parent or a full disk named the temp file or nothing, and
    another study's manifest.json was overwritten (exit 0)."""
    other = tmp_path / "manifest.json"
    other.write_text('{"study": "someone else"}')
    (tmp_path / "folder").mkdir()
    for out, needle in ((other, "exists and is not a study archive"),
                        (tmp_path / "folder", "is a folder"),
                        (tmp_path / "nope" / "x.zip", "no folder")):
        one_line(cli("archive", study, "--out", out), f"--out {out}: {needle}")
    assert other.read_text() == '{"study": "someone else"}'
    assert not list(tmp_path.rglob("*.tmp.*"))
    out = tmp_path / "x.zip"
    for _ in range(2):  # an archive it is: written, then replaced
        r = cli("archive", study, "--out", out)
        assert r.returncode == 0 and bundle.read_index(out)["study"] == "tiny", r.stderr


def test_a_full_disk_names_the_archive(study, tmp_path, monkeypatch):
    import errno

    from pipeline import store

    real = store.open_new

    def full(tmp):
        fh = real(tmp)

        def write(data):
            raise OSError(errno.ENOSPC, "No space left on device")

        fh.write = write
        return fh

    monkeypatch.setattr(store, "open_new", full)
    out = tmp_path / "x.zip"
    with pytest.raises(ConfigError, match=rf"--out {out}: cannot write the archive \(No space "
                                          r"left on device\); nothing was written"):
        bundle.pack(study, out)
    assert list(tmp_path.iterdir()) == []


def test_sql_cannot_leave_through_the_temp_directory_or_a_linked_tables(study, tmp_path):
    """Before: with <cwd>/.tmp linked to /etc, read_text('.tmp/passwd') printed it; a study
    whose tables is a link to / read /etc/passwd."""
    (tmp_path / ".tmp").symlink_to("/etc")
    r = cli("sql", study, "SELECT content FROM read_text('.tmp/hostname')", cwd=tmp_path)
    one_line(r, "file system operations are disabled")
    fake = tmp_path / "fake"
    fake.mkdir()
    shutil.copy(study / "manifest.json", fake / "manifest.json")
    (fake / "tables").symlink_to("/")
    one_line(cli("sql", fake, "SELECT content FROM read_text('tables/etc/hostname')",
                 cwd=fake), "tables: is a symbolic link")
    inner = tmp_path / "inner"
    shutil.copytree(study, inner, symlinks=True)
    (inner / "tables" / "steps" / "etc").symlink_to("/etc")
    one_line(cli("sql", inner, f"SELECT content FROM read_text('{inner}/tables/steps/etc/"
                                "hostname')"), "a symbolic link inside the study's tables/")


@pytest.mark.parametrize("query, needle", [
    ("INSTALL httpfs", "sql: extensions are not allowed here (INSTALL and LOAD)"),
    ("LOAD httpfs", "sql: extensions are not allowed here (INSTALL and LOAD)"),
    ("PIVOT missions ON algorithm USING avg(path_length_km)", "sql: a PIVOT must list its "
                                                              "columns here"),
])
def test_extensions_and_a_dynamic_pivot_are_refused_for_what_they_are(study, query, needle):
    one_line(cli("sql", study, query), needle)


def test_a_pivot_that_lists_its_columns_is_a_query(study):
    r = cli("sql", study, "PIVOT missions ON algorithm IN ('momvo') USING "
                          "count(*) GROUP BY scenario")
    assert r.returncode == 0 and "momvo" in r.stdout and "(1 row)" in r.stdout, r.stderr


def test_verify_says_run_leaves_foreign_files_alone(study, tmp_path):
    """Before: the hint said `run ... redoes the damaged missions and records the unrecorded
    ones` for a foreign file, which run leaves where it is."""
    copy = tmp_path / "copy"
    shutil.copytree(study, copy)
    (copy / "tables" / "missions" / "notes.txt").write_text("mine")
    r = cli("verify", copy)
    assert r.returncode == 1 and "notes.txt: not a file of this study" in r.stdout
    last = r.stderr.strip().splitlines()[-1]
    assert "redoes" not in last and "records" not in last, last
    assert "`run` leaves them where they are" in last, last
