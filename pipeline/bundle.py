"""Study bundles: one zip file holding a finished store, readable wherever a study folder is
(``python -m pipeline archive``, docs/plugins.md section 5).  Not the Pareto archives of
``planner.optimizers.archive``: the command keeps its name, the module says what it makes.

``pack(DIR)`` writes ``DIR.zip``: an uncompressed zip (the Parquet pages are compressed
already) of ``manifest.json`` and every run-table file the manifest lists, preceded by
``ARCHIVE.json``, the index: format, study name, ``content_sha256`` and the SHA-256 of every
member's bytes.  Members are sorted and carry a fixed timestamp and mode, so the same store
always packs to the same bytes and the archive's own SHA-256 can be published with a release.
The catalog, the report, derived tables and failure records are left out: each is rebuilt
from the run tables.

``study_folder(PATH)`` is how every reading command opens its argument: a folder is itself;
an archive is extracted once into the cache (``$QUADMVO_CACHE``, else
``$XDG_CACHE_HOME/quadmvo``, else ``~/.cache/quadmvo``), under ``archives/<its SHA-256>/``,
checked member by member against the index, made read-only, and given a catalog.  DuckDB then
reads it as any study.  A changed archive is a different key, so a stale extraction is never
read.

Nothing is written before the archive is known to be what the format says: exactly the index,
the manifest and the run files the manifest lists, each stored once and uncompressed (so the
total cannot exceed the archive's own size: no zip bomb), the total within :data:`MAX_BYTES`
and the cache's free space.  The extracted run files must then hold the content the manifest's
digests record, or the extraction is removed.  A cached extraction is checked again, byte for
byte against the archive's index, every time it is used: the cache may be shared or edited.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import stat
import zipfile
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from configmodel.readfile import parse_json
from pipeline import atomic, store
from pipeline.catalog import CATALOG, build_catalog, link_under
from pipeline.verify import manifest_problems
from planner.optimizers.plugins import one_line
from planner.world import ConfigError

INDEX = "ARCHIVE.json"
FORMAT = "quadmvo-study-archive/1"
MANIFEST = "manifest.json"
SUFFIX = ".zip"
_EPOCH = (1980, 1, 1, 0, 0, 0)  # the earliest time a zip can hold: no clock in the bytes
_CHUNK = 1 << 20
MAX_BYTES = 16 << 30  # the most an archive may unpack to (a benchmark study is ~0.1 GB)
MAX_JSON_BYTES = 64 << 20  # ARCHIVE.json and manifest.json, read into memory whole
HEADROOM = 256 << 20  # left free on the cache's disk after an extraction


def file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while chunk := fh.read(_CHUNK):
            h.update(chunk)
    return h.hexdigest()


@dataclass(frozen=True)
class Packed:
    path: Path
    sha256: str  # of the archive file
    content_sha256: str  # the study's, as the manifest states and the files give
    members: int
    bytes: int


def _member(name: str) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name, date_time=_EPOCH)
    info.compress_type = zipfile.ZIP_STORED
    info.external_attr = (stat.S_IFREG | 0o644) << 16
    info.create_system = 3  # unix, whatever system packs it
    return info


def pack(root: Path, out: Path | None = None) -> Packed:
    """Pack the finished study at ``root`` into ``out`` (default ``root`` + ``.zip``).

    Refused in one line (ConfigError) when the folder holds no manifest, the study is not
    complete, a file the manifest lists is missing, or the files do not give the manifest's
    ``content_sha256``.  Written to a temporary name and renamed: never half an archive.
    """
    root = Path(root)
    if not root.is_dir():
        raise ConfigError(f"{root}: no such study folder")
    manifest = store.read_manifest(root)
    if manifest is None:
        raise ConfigError(f"{root}: not a study folder (no readable manifest.json)")
    if not manifest.get("complete"):
        raise ConfigError(f"{root}: the study is not complete; run it to the end (`python -m "
                          "pipeline run CONFIG --out DIR`) before archiving it")
    listed = sorted(manifest.get("files", {}))
    missing = [rel for rel in listed if not (root / rel).is_file()]
    if missing:
        raise ConfigError(f"{root}: {missing[0]} is listed in the manifest but missing "
                          f"({len(missing)} missing); `python -m pipeline verify {root}`")
    content = store.combine(store.content_digests(root))
    if content != manifest.get("content_sha256") or set(listed) != {
            p.relative_to(root).as_posix() for p in store.run_files(root)}:
        raise ConfigError(f"{root}: the files do not match the manifest (content_sha256 "
                          f"{content[:16]}..., manifest {str(manifest.get('content_sha256'))[:16]}"
                          f"...); `python -m pipeline verify {root}` names what differs")
    members = [MANIFEST, *listed]
    digests = {name: file_sha256(root / name) for name in members}
    index = {"format": FORMAT, "study": manifest.get("study"),
             "content_sha256": content, "members": digests}
    what = f"--out {out}" if out is not None else None
    out = Path(out) if out is not None else root.with_name(root.name + SUFFIX)
    what = what or str(out)
    if out.resolve().is_relative_to(root.resolve()):
        raise ConfigError(f"{what}: the archive cannot be written inside the study it packs")
    _check_target(out, what)
    try:
        with store.atomic(out) as fh, zipfile.ZipFile(fh, "w", zipfile.ZIP_STORED,
                                                     allowZip64=True) as z:
            z.writestr(_member(INDEX), json.dumps(index, indent=2, sort_keys=True) + "\n")
            for name in members:
                with open(root / name, "rb") as src, z.open(_member(name), "w") as dst:
                    shutil.copyfileobj(src, dst, _CHUNK)
    except OSError as e:  # a full disk: store.atomic removed the temp file, out is untouched
        raise ConfigError(f"{what}: cannot write the archive ({e.strerror or e}); nothing "
                          "was written") from None
    return Packed(out, file_sha256(out), content, len(members), out.stat().st_size)


def _check_target(out: Path, what: str) -> None:
    """Refuse, in one line naming the target, an archive path that is a folder, a link, in a
    missing folder, or a file other than a study archive (which would be overwritten)."""
    if out.is_symlink():
        raise ConfigError(f"{what}: is a symbolic link; name the archive file itself")
    if out.is_dir():
        raise ConfigError(f"{what}: is a folder; name the archive file, e.g. {out / 'study.zip'}")
    if not out.parent.is_dir():
        raise ConfigError(f"{what}: no folder {out.parent} to write it in")
    if out.exists():
        try:
            read_index(out)
        except ConfigError:
            raise ConfigError(f"{what}: exists and is not a study archive; it would be "
                              "overwritten: remove it or name another file") from None


# ------------------------------------------------------------------------------ reading


def read_index(path: Path) -> dict:
    """The archive's index, or a one-line ConfigError naming what is wrong with the file."""
    path = Path(path)
    if not zipfile.is_zipfile(path):
        raise ConfigError(f"{path}: neither a study folder nor a study archive (not a zip)")
    try:
        with zipfile.ZipFile(path) as z:
            index = _read_json(path, z, INDEX)
    except KeyError:
        raise ConfigError(f"{path}: a zip but not a study archive (no {INDEX})") from None
    except (zipfile.BadZipFile, OSError) as e:
        raise ConfigError(f"{path}: damaged study archive ({type(e).__name__})") from None
    if not isinstance(index, dict) or index.get("format") != FORMAT or \
            not isinstance(index.get("members"), dict) or \
            not all(isinstance(v, str) for v in index["members"].values()):
        raise ConfigError(f"{path}: {INDEX} is not a {FORMAT} index")
    return index


def _read_json(path: Path, z: zipfile.ZipFile, name: str):
    """A JSON member, read only if it is stored and small (a deflated or huge member would be
    inflated into memory); one ConfigError line otherwise."""
    info = z.getinfo(name)  # KeyError: not there
    if info.compress_type != zipfile.ZIP_STORED or info.file_size > MAX_JSON_BYTES:
        raise ConfigError(f"{path}: {name}: not a stored member of at most "
                          f"{MAX_JSON_BYTES >> 20} MB, as the format makes it")
    return parse_json(z.read(info), f"{path}: {name}")  # one line if nested 200,000 deep


def check_layout(path: Path, index: dict) -> dict:
    """The archive checked against the format before a byte of it is written anywhere; returns
    its manifest.  Refused (one ConfigError line naming the member): a member not in the
    index, or twice; a member the index lists but the zip lacks; a member landing outside the
    study folder; a compressed member (the format stores them, so the total is bounded by the
    archive's own size); members that overlap or total more than :data:`MAX_BYTES`; a
    manifest that does not list exactly the other members, as run files."""
    path = Path(path)
    with zipfile.ZipFile(path) as z:
        infos = z.infolist()
        names = [i.filename for i in infos]
        dup = next((n for n, k in Counter(names).items() if k > 1), None)
        if dup is not None:
            raise ConfigError(f"{path}: {dup}: appears twice in the zip")
        want = set(index["members"]) | {INDEX}
        extra = sorted(set(names) - want)
        if extra:
            raise ConfigError(f"{path}: {extra[0]}: not in the index ({len(extra)} member(s))")
        missing = sorted(want - set(names))
        if missing:
            raise ConfigError(f"{path}: {missing[0]}: listed in the index but missing")
        bad = [n for n in index["members"] if not _safe(n)]
        if bad:
            raise ConfigError(f"{path}: member {bad[0]!r} would land outside the study folder")
        for i in infos:
            if i.compress_type != zipfile.ZIP_STORED or i.file_size != i.compress_size:
                raise ConfigError(f"{path}: {i.filename}: compressed; a study archive stores "
                                  "its members uncompressed")
        total = sum(i.file_size for i in infos)
        if total > path.stat().st_size:
            raise ConfigError(f"{path}: its members claim {total} bytes, more than the archive "
                              "holds (overlapping members)")
        if total > MAX_BYTES:
            raise ConfigError(f"{path}: unpacks to {total / 1e9:.1f} GB, more than the "
                              f"{MAX_BYTES / 1e9:.1f} GB an archive may (bundle.MAX_BYTES)")
        if MANIFEST not in index["members"]:
            raise ConfigError(f"{path}: no {MANIFEST} among its members")
        manifest = _read_json(path, z, MANIFEST)
    files = manifest.get("files") if isinstance(manifest, dict) else None
    if not isinstance(files, dict):
        raise ConfigError(f"{path}: {MANIFEST}: not a study's manifest (no files)")
    runs = set(index["members"]) - {MANIFEST}
    for name in sorted(runs ^ set(files)):
        where = "is not a run file the manifest lists" if name in runs else \
            "is listed in the manifest but not in the archive"
        raise ConfigError(f"{path}: {name}: {where}")
    notrun = [n for n in sorted(runs) if not store.is_run_file(n)]
    if notrun:
        raise ConfigError(f"{path}: {notrun[0]}: not a run file of the layout")
    return manifest


def _check_space(path: Path, folder: Path) -> None:
    """Refuse an extraction the disk holding the cache has no room for (before writing)."""
    with zipfile.ZipFile(path) as z:
        total = sum(i.file_size for i in z.infolist())
    free = shutil.disk_usage(folder).free
    if free < total + HEADROOM:
        raise ConfigError(f"{path}: unpacks to {total / 1e6:.1f} MB and {folder} has "
                          f"{free / 1e6:.1f} MB free (keeping {HEADROOM >> 20} MB); free space "
                          "or set QUADMVO_CACHE to another disk")


def check_members(path: Path, index: dict | None = None) -> list[str]:
    """Every way the archive's members differ from its index, one line each."""
    path = Path(path)
    index = index or read_index(path)
    want = index["members"]
    problems = []
    with zipfile.ZipFile(path) as z:
        names = {n for n in z.namelist() if n != INDEX}  # a set: thousands of members
        for name in sorted(names - set(want)):
            problems.append(f"{path}: {name}: not in the index")
        for name in sorted(want):
            if name not in names:
                problems.append(f"{path}: {name}: listed in the index but missing")
                continue
            h = hashlib.sha256()
            try:
                with z.open(name) as fh:
                    while chunk := fh.read(_CHUNK):
                        h.update(chunk)
            except (zipfile.BadZipFile, OSError) as e:  # a CRC error reads as BadZipFile
                problems.append(f"{path}: {name}: unreadable ({one_line(e)})")
                continue
            if h.hexdigest() != want[name]:
                problems.append(f"{path}: {name}: bytes do not match the index (altered)")
    return problems


def cache_root() -> Path:
    base = os.environ.get("QUADMVO_CACHE")
    if base:
        return Path(base)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "quadmvo"


def _safe(name: str) -> bool:
    """A member name that stays inside the extraction folder."""
    p = Path(name)
    return not p.is_absolute() and ".." not in p.parts and name == p.as_posix() and \
        (name == MANIFEST or name.startswith("tables/"))


def extract(path: Path) -> Path:
    """The archive extracted and checked, in the cache; extracted once per archive content."""
    path = Path(path)
    index = read_index(path)
    key = file_sha256(path)
    final = cache_root() / "archives" / key
    if final.is_symlink() or (final / CATALOG).exists():  # renamed into place whole: complete
        _check_cached(path, final, index)
        return final
    manifest = check_layout(path, index)
    problems = check_members(path, index)
    if problems:
        raise ConfigError(f"{problems[0]} ({len(problems)} problem(s); "
                          f"`python -m pipeline verify {path}`)")
    final.parent.mkdir(parents=True, exist_ok=True)
    _check_space(path, final.parent)
    tmp = atomic.new_sibling(final)
    try:
        with zipfile.ZipFile(path) as z:
            for name in index["members"]:
                target = tmp / name
                target.parent.mkdir(parents=True, exist_ok=True)
                with z.open(name) as src, open(target, "wb") as dst:
                    shutil.copyfileobj(src, dst, _CHUNK)
                target.chmod(0o444)  # the reference results are read, never rewritten
        # the manifest's digests against the files (an archive may be crafted: its index
        # vouches for bytes, not for the content the study claims)
        problems = manifest_problems(tmp, manifest)
        if not problems and manifest.get("content_sha256") != index.get("content_sha256"):
            problems = [f"{INDEX}: its content_sha256 is not the manifest's"]
        if problems:
            raise ConfigError(f"{path}: {problems[0].replace(f'{tmp}/', '')} "
                              f"({len(problems)} problem(s); the extraction was removed)")
        build_catalog(tmp)
        (tmp / CATALOG).chmod(0o444)
        try:
            os.replace(tmp, final)
        except OSError:  # another process extracted it first, or someone planted a folder
            if not final.is_dir():
                raise
            _check_cached(path, final, index)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return final


def _check_cached(path: Path, final: Path, index: dict) -> None:
    """Refuse (one line naming the file) a cached extraction that is not, byte for byte, the
    archive's members and the catalog built from them: edited since, or planted in a shared
    cache under the archive's key by someone else."""
    def refuse(what: str) -> ConfigError:
        return ConfigError(f"{what}; the cached extraction of {path} is not the archive's: "
                           f"remove {final} and run again")

    if final.is_symlink() or not final.is_dir():
        raise refuse(f"{final}: not a folder")
    if final.stat().st_uid != os.getuid():
        raise refuse(f"{final}: belongs to another user")
    link = link_under(final)
    if link is not None:
        raise refuse(f"{link}: a symbolic link")
    want = set(index["members"]) | {CATALOG}
    found = {(Path(folder) / name).relative_to(final).as_posix()
             for folder, _, files in os.walk(final) for name in files}
    for rel in sorted(found ^ want):
        raise refuse(f"{final / rel}: {'not a member' if rel in found else 'missing'}")
    for rel, digest in sorted(index["members"].items()):
        if file_sha256(final / rel) != digest:
            raise refuse(f"{final / rel}: does not match the archive (altered)")


def study_folder(path: Path | str) -> Path:
    """The folder to read for a study argument: a folder as given, an archive extracted."""
    path = Path(path)
    if path.is_file():
        return extract(path)
    return path


def working_copy(path: Path, out: Path) -> Path:
    """A writable study folder at ``out`` over an archive's extracted files (hard links where
    the file system allows, else copies), for commands that write beside the store (report)."""
    src = extract(path)
    out = Path(out)
    if out.exists() and store.read_manifest(out) != store.read_manifest(src):
        raise ConfigError(f"{out}: exists and holds another study; pass --out DIR")
    for name in read_index(path)["members"]:
        target = out / name
        if target.exists():
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        try:
            os.link(src / name, target)
        except OSError:
            shutil.copy2(src / name, target)
    build_catalog(out)
    return out


def verify_archive(path: Path) -> tuple[list[str], Path | None, str]:
    """Every problem of an archive (its members against the index, the index's content hash
    against the manifest's, then :func:`pipeline.verify.verify` on the extraction), the
    folder verified and the archive's SHA-256 (to compare with a published one)."""
    from pipeline.verify import verify

    path = Path(path)
    index = read_index(path)
    sha = file_sha256(path)
    problems = check_members(path, index)
    if problems:
        return problems, None, sha
    root = extract(path)
    manifest = store.read_manifest(root) or {}
    if index.get("content_sha256") != manifest.get("content_sha256"):
        problems.append(f"{path}: the index's content_sha256 {index.get('content_sha256')} is "
                        f"not the manifest's {manifest.get('content_sha256')}")
    return problems + verify(root), root, sha
