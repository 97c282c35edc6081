"""``python -m pipeline compare MINE REFERENCE...``: a study of new algorithms beside reference
stores, without re-running the references (docs/plugins.md section 4).

This module reads and writes; analysis.compare computes. Each argument is a study folder or an
archive (pipeline.bundle). The stores must be complete and must have run the same protocol:
the same scenarios with identical resolved definitions, budget (N, T), runs, seed, variant and
flight settings; anything else is refused in one line that names every difference. Their
``missions`` rows are pooled; MINE's algorithms that no reference ran are the new ones. An
algorithm two stores ran is taken from the first reference that has it, and the report says
whether the two stores' files agree digest for digest (the same code gives the same bits).

Writes ``OUT/compare.md``, ``OUT/compare.html``, ``OUT/tables/*.csv`` and ``OUT/figures/``
(the CD diagrams), into a private temporary folder swapped in whole, and ``OUT/.quadmvo-compare``,
the marker that proves the folder is compare's: replacing OUT deletes it, so an existing OUT
without the marker (a study, a folder of someone's files) is refused, and so is an OUT equal
to, above or inside an input store (MINE's own ``compare/``, the default, excepted).  A lock
(pipeline.lock: MINE's own for ``MINE/compare``, else ``.OUT.lock/`` beside OUT) makes
concurrent compares into one OUT take turns: the second is refused in one line instead of
swapping a folder under the first.  Every input's
run files are checked against the digests its manifest records before they are read.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path

import pandas as pd

from analysis import compare as cmp_mod
from analysis import paper
from analysis.html.compare import compare_html
from analysis.markdown.compare import Source, compare_md
from pipeline import atomic, bundle, store
from pipeline.catalog import reading
from pipeline.lock import StudyLock
from pipeline.verify import manifest_problems
from planner.plugin_ids import algorithm_id
from planner.world import ConfigError

# The config fields that make two studies comparable (the algorithms and their parameter
# tables are what may differ); the scenarios are compared by their resolved definitions.
PROTOCOL = ("pop_size", "iterations", "runs", "seed", "variant", "flight")
VERSIONS = ("python", "numpy", "scipy", "numba")  # what the numbers can depend on
MARKER = ".quadmvo-compare"  # in OUT: compare wrote this folder and may replace it whole
MARKER_TEXT = "written by `python -m pipeline compare`, which replaces this folder whole\n"
_FILE = re.compile(r"^tables/[^/]+/scenario=[^/]+/algorithm=([^/]+)/run=\d+\.parquet$")


@dataclass(frozen=True)
class Store:
    label: str  # as given
    root: Path  # the folder read (an archive's extraction)
    manifest: dict
    archive_sha256: str | None

    @property
    def algorithms(self) -> list[str]:
        return [algorithm_id(a) for a in self.manifest["config"]["algorithms"]]

    def digests(self, algorithm: str) -> dict[str, str]:
        return {rel: d for rel, d in self.manifest.get("files", {}).items()
                if (m := _FILE.match(rel)) and m.group(1) == algorithm}


def open_store(arg: str) -> Store:
    path = Path(arg)
    if not path.exists():
        raise ConfigError(f"{arg}: no such study folder or archive")
    sha = bundle.file_sha256(path) if path.is_file() else None
    root = bundle.study_folder(path)
    manifest = store.read_manifest(root)
    if manifest is None or "config" not in manifest:
        raise ConfigError(f"{arg}: not a study (no readable manifest.json)")
    if not manifest.get("complete"):
        done = len(store.complete_missions(root))
        raise ConfigError(f"{arg}: the study is not complete ({done} of {manifest.get('missions')}"
                          " missions); run it to the end before comparing")
    return Store(arg, root, manifest, sha)


def check_files(s: Store) -> None:
    """Refuse a store whose run files are not the ones its manifest records (an altered
    reference would change the comparison silently).  An archive's extraction was checked
    when it was opened (pipeline.bundle)."""
    if s.archive_sha256 is not None:
        return
    problems = manifest_problems(s.root, s.manifest)
    if problems:
        raise ConfigError(f"compare: {s.label}: {problems[0]} ({len(problems)} problem(s); "
                          f"`python -m pipeline verify {s.label}`)")


def protocol_of(s: Store) -> dict:
    return {k: s.manifest["config"].get(k) for k in PROTOCOL}


def check_protocol(mine: Store, refs: list[Store]) -> None:
    """Refuse, in one line naming every difference, stores that ran another protocol."""
    want = protocol_of(mine)
    scen = mine.manifest.get("scenarios", {})
    for ref in refs:
        got = protocol_of(ref)
        diffs = [f"{k} {got[k]!r} (mine {want[k]!r})" for k in PROTOCOL if got[k] != want[k]]
        other = ref.manifest.get("scenarios", {})
        if set(other) != set(scen):
            only_ref, only_mine = sorted(set(other) - set(scen)), sorted(set(scen) - set(other))
            diffs.append("scenarios " + "; ".join(
                x for x in (f"only in it: {', '.join(only_ref)}" if only_ref else "",
                            f"only in mine: {', '.join(only_mine)}" if only_mine else "") if x))
        changed = sorted(s for s in set(other) & set(scen) if other[s] != scen[s])
        if changed:
            diffs.append(f"scenario definitions differ: {', '.join(changed)}")
        if diffs:
            raise ConfigError(f"compare: {ref.label} did not run the protocol of {mine.label}: "
                              f"{'; '.join(diffs)}")


def _versions(m: dict) -> str:
    v = m.get("versions", {})
    return ", ".join(f"{k} {v[k]}" for k in VERSIONS if k in v)


def _plugins(m: dict) -> tuple[str, ...]:
    out = []
    for aid, rec in sorted(m.get("plugins", {}).items()):
        sha = rec.get("source_sha256")
        out.append(f"`{aid}` = `{rec.get('spec')}`" + (f", source sha256 `{sha[:16]}`"
                                                       if sha else ""))
    return tuple(out)


def _missions(s: Store) -> pd.DataFrame:
    cols = ", ".join(cmp_mod.COLUMNS)
    with reading(s.root) as con:
        return con.execute(f"SELECT {cols} FROM missions ORDER BY scenario, algorithm, run").df()


@dataclass(frozen=True)
class Compared:
    path: Path  # OUT/compare.md
    new: tuple[str, ...]
    reference: tuple[str, ...]

    @property
    def html(self) -> Path:
        return self.path.with_name("compare.html")


def compare_stores(mine_arg: str, ref_args: list[str], out: Path | None = None) -> Compared:
    """Check, pool, compute and write the comparison (module docstring)."""
    if not ref_args:
        raise ConfigError("compare: name at least one reference store after MINE")
    mine = open_store(mine_arg)
    refs = [open_store(a) for a in ref_args]
    check_protocol(mine, refs)
    out = Path(out) if out else _default_out(mine_arg)
    check_out(out, [mine, *refs], _default_out(mine_arg))
    with _out_lock(out):
        check_out(out, [mine, *refs], _default_out(mine_arg))  # again, now that it is ours
        for s in [mine, *refs]:
            check_files(s)
        return _compare(mine, refs, out)


def _compare(mine: Store, refs: list[Store], out: Path) -> Compared:
    taken: dict[str, Store] = {}
    notes: dict[str, list[str]] = {s.label: [] for s in [mine, *refs]}
    for ref in refs:
        for a in ref.algorithms:
            if a in taken:
                same = taken[a].digests(a) == ref.digests(a)
                notes[ref.label].append(f"{paper.label(a)} also in `{taken[a].label}` (taken "
                                        f"from there; {'the same' if same else 'different'} "
                                        "files digest for digest)")
            else:
                taken[a] = ref
    new = [a for a in mine.algorithms if a not in taken]
    for a in mine.algorithms:
        if a in taken:
            same = taken[a].digests(a) == mine.digests(a)
            notes[mine.label].append(
                f"{paper.label(a)} is a reference algorithm (from `{taken[a].label}`); mine "
                + ("reproduces it digest for digest" if same else
                   "**differs** from it: another code version or protocol detail"))
    if not new:
        raise ConfigError(f"compare: every algorithm of {mine.label} is also in a reference "
                          "store; nothing new to compare")
    frames = [_missions(mine).pipe(lambda d: d[d["algorithm"].isin(new)])]
    frames += [_missions(r).pipe(lambda d, r=r: d[d["algorithm"].isin(
        [a for a, s in taken.items() if s is r])]) for r in refs]
    missions = pd.concat(frames, ignore_index=True)
    source = {a: mine.label for a in new} | {a: s.label for a, s in taken.items()}

    out.parent.mkdir(parents=True, exist_ok=True)
    # a folder of this call's own (mkdtemp: a new name, mode 0700), named with the store's temp
    # mark and this pid, so pipeline.store.sweep_tmp recognises a dead compare's leftovers
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=f"{store.TMP_MARK}{os.getpid()}",
                                dir=out.parent))
    try:
        tmp.chmod(0o755)  # the report is for reading
        (tmp / MARKER).write_text(MARKER_TEXT, encoding="utf-8")
        result = cmp_mod.compute(missions, new, list(taken), source, tmp / "figures")
        sources = [_source(mine, "new", new, notes)] + [
            _source(r, "reference", [a for a, s in taken.items() if s is r], notes)
            for r in refs]
        protocol = protocol_of(mine)
        (tmp / "tables").mkdir()
        result.summary.to_csv(tmp / "tables" / "summary.csv", index=False)
        result.per_block.to_csv(tmp / "tables" / "per_scenario.csv", index=False)
        pd.DataFrame([{"criterion": k, **asdict(v), "effect": v.effect}
                      for k, t in result.criteria.items() for v in t.versus]).to_csv(
            tmp / "tables" / "tests.csv", index=False)
        (tmp / "compare.md").write_text(compare_md(result, sources, protocol), encoding="utf-8")
        (tmp / "compare.html").write_text(compare_html(result, sources, protocol),
                                          encoding="utf-8")
        _check_replaceable(out)  # what is replaced is still compare's own
        atomic.swap_folder(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return Compared(out / "compare.md", tuple(new), result.reference)


def _source(s: Store, role: str, algorithms: list[str], notes: dict[str, list[str]]) -> Source:
    m = s.manifest
    return Source(s.label, m.get("study", "?"), role, tuple(algorithms),
                  m.get("content_sha256", "?"), m.get("git_commit"), s.archive_sha256,
                  _versions(m), _plugins(m), tuple(notes[s.label]))


def _default_out(mine_arg: str) -> Path:
    """MINE/compare for a folder, beside an archive for an archive (its cache is read-only)."""
    path = Path(mine_arg)
    if path.is_file():
        return path.with_name(path.name.removesuffix(bundle.SUFFIX) + "-compare")
    return path / "compare"


def _written_by_compare(out: Path) -> bool:
    marker = out / MARKER
    if marker.is_symlink() or not marker.is_file():
        return False
    try:
        with open(marker, encoding="utf-8") as fh:
            return fh.read(len(MARKER_TEXT) + 1) == MARKER_TEXT
    except (OSError, UnicodeDecodeError):
        return False


def _places(s: Store) -> list[Path]:
    """Where a store lives: the argument (folder or archive file) and the folder read."""
    return [Path(s.label).resolve(), s.root.resolve()]


def check_out(out: Path, stores: list[Store], default: Path) -> None:
    """Refuse, in one line naming ``--out``, an OUT whose replacement would delete anything but
    an earlier comparison: an input store (OUT equal to or above it), a store's files (OUT
    inside it, ``default`` excepted: MINE's own ``compare/``), or a folder compare did not
    write (no marker; an empty folder loses nothing)."""
    if out.is_symlink():
        raise ConfigError(f"--out {out}: is a symbolic link; name a folder of its own")
    real = out.resolve()
    for s in stores:
        for place in _places(s):
            if place == real or place.is_relative_to(real):
                raise ConfigError(f"--out {out}: holds the store {s.label}, which replacing "
                                  "it would delete; name a folder outside every store")
            if real.is_relative_to(place) and real != default.resolve():
                raise ConfigError(f"--out {out}: is inside the store {s.label}; name a "
                                  "folder outside every store")
    _check_replaceable(out)


def _check_replaceable(out: Path) -> None:
    if not out.exists():
        return
    if not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a folder; name another")
    if not _written_by_compare(out) and any(out.iterdir()):
        raise ConfigError(f"--out {out}: exists and was not written by compare (no {MARKER}); "
                          "compare replaces its folder whole: name another, or empty it")


def lock_of(out: Path) -> Path:
    """The folder whose lock guards OUT: the study's own when OUT is in a study folder (MINE's
    ``compare/``: a ``run`` there would sweep compare's temp folder as a dead writer's), else a
    folder beside OUT (OUT itself is replaced whole)."""
    if (out.parent / "manifest.json").is_file():
        return out.parent
    return out.parent / f".{out.name}.lock"


@contextmanager
def _out_lock(out: Path) -> Iterator[None]:
    """Hold OUT's lock (:func:`lock_of`); a lock file is never deleted (pipeline.lock)."""
    folder = lock_of(out)
    if folder.is_symlink():
        raise ConfigError(f"--out {out}: {folder} is a symbolic link; remove it")
    folder.mkdir(parents=True, exist_ok=True)
    lock = StudyLock(folder, "compare")
    try:
        lock.__enter__()
    except ConfigError as e:  # another compare writes this OUT now
        raise ConfigError(f"--out {out}: {e}") from None
    try:
        yield
    finally:
        lock.__exit__(None, None, None)
