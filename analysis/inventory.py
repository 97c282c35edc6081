"""What the store holds against what its config asks for: missing, extra and failed missions,
and the status and provenance lines the report opens with.

A missing folder, or one with neither a manifest nor a mission, is a ConfigError (the CLI's
one line, exit 2); anything else is an inventory, however partial.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import product
from pathlib import Path

from analysis.derive import MissionKey
from pipeline import store
from pipeline.derived import complete_missions
from planner.world import ConfigError


@dataclass
class Inventory:
    """What the store holds against what its config asks for."""

    root: Path
    manifest: dict | None
    expected: list[MissionKey]
    present: list[MissionKey]
    failures: list[dict]
    content_now: str | None

    @property
    def config(self) -> dict | None:
        return (self.manifest or {}).get("config")

    @property
    def runs(self) -> int | None:
        return self.config["runs"] if self.config else None

    @property
    def missing(self) -> list[MissionKey]:
        have = set(self.present)
        return [k for k in self.expected if k not in have]

    @property
    def extra(self) -> list[MissionKey]:
        want = set(self.expected)
        return [k for k in self.present if want and k not in want]

    @property
    def partial(self) -> bool:
        return (self.manifest is None or not self.manifest.get("complete", False)
                or bool(self.missing))

    def scenarios(self) -> dict[str, dict]:
        return dict((self.manifest or {}).get("scenarios", {}))


def inventory(root: Path) -> Inventory:
    """Read the manifest, the complete missions and the failure records of the study at root."""
    root = Path(root)
    if not root.is_dir():
        raise ConfigError(f"{root}: no such study folder; run `python -m pipeline run CONFIG "
                          f"--out {root}` first")
    manifest = store.read_manifest(root)
    present = complete_missions(root)
    if manifest is None and not present:
        raise ConfigError(f"{root}: not a study folder (no manifest.json and no missions)")
    cfg = (manifest or {}).get("config")
    expected = ([(s, a, r) for s, a, r in product(sorted(cfg["scenarios"]),
                                                    sorted(cfg["algorithms"]),
                                                    range(cfg["runs"]))] if cfg else [])
    failed = root / "failed"
    failures = ([json.loads(p.read_text(encoding="utf-8")) for p in sorted(failed.glob("*.json"))]
                if failed.is_dir() else [])
    content = store.combine(store.content_digests(root)) if present else None
    return Inventory(root, manifest, expected, present, failures, content)


def status_line(root: Path) -> str:
    """One line for the console: complete, or how many missions are missing (no hashing)."""
    manifest = store.read_manifest(root)
    have = set(complete_missions(root))
    if manifest is None:
        return f"PARTIAL: no manifest, {len(have)} complete missions"
    cfg = manifest["config"]
    want = {(s, a, r) for s in cfg["scenarios"] for a in cfg["algorithms"]
            for r in range(cfg["runs"])}
    missing = len(want - have)
    if missing:
        return f"PARTIAL: {missing} of {len(want)} missions missing"
    return f"complete: {len(want)} missions"


def inferred_missing(present: Sequence[MissionKey]) -> list[MissionKey]:
    """Without a config: the holes in the grid spanned by the missions that are present."""
    if not present:
        return []
    scen = sorted({k[0] for k in present})
    algs = sorted({k[1] for k in present})
    runs = range(max(k[2] for k in present) + 1)
    have = set(present)
    return [k for k in product(scen, algs, runs) if k not in have]


def compress_missing(keys: Sequence[MissionKey]) -> list[str]:
    """Missing missions grouped per scenario x algorithm: 's1/mogwo runs 3, 7-9'."""
    groups: dict[tuple[str, str], list[int]] = {}
    for s, a, r in keys:
        groups.setdefault((s, a), []).append(r)
    out = []
    for (s, a), runs in sorted(groups.items()):
        runs.sort()
        spans, start = [], runs[0]
        for prev, cur in zip(runs, [*runs[1:], None], strict=True):
            if cur != prev + 1:
                spans.append(f"{start}" if start == prev else f"{start}-{prev}")
                start = cur
        out.append(f"{s}/{a} run{'s' if len(runs) > 1 else ''} {', '.join(spans)}")
    return out


def status_lines(inv: Inventory) -> list[str]:
    """The report's account of the store: complete, or what is missing, extra and failed."""
    m = inv.manifest
    lines = []
    if m is None:
        lines.append("**PARTIAL STORE: no manifest.json** (the run was interrupted before it "
                     "wrote one): the config is unknown, so the number of runs each table "
                     f"should have cannot be checked; {len(inv.present)} complete missions are "
                     "in the store.")
        grid = inferred_missing(inv.present)
        if grid:
            lines.append(f"Missing from the grid of what is present (its scenarios x "
                         f"algorithms x runs 0..max), {len(grid)} missions: "
                         + "; ".join(compress_missing(grid)) + ".")
        return lines
    n_exp = len(inv.expected)
    if inv.missing:
        tables = (f"every table says which cells have fewer runs than the config's "
                  f"{inv.runs}. " if inv.present else "")
        lines.append(f"**PARTIAL STORE: {len(inv.missing)} of {n_exp} missions are missing**; "
                     f"{tables}Missing: " + "; ".join(compress_missing(inv.missing)) + ".")
    elif not m.get("complete", False):
        lines.append("**The manifest marks the study incomplete** although every mission of "
                     "the config is on disk now; rerun `python -m pipeline run` to refresh it.")
    else:
        lines.append(f"Complete: all {n_exp} missions of the config are in the store.")
    if inv.extra:
        lines.append(f"{len(inv.extra)} missions in the store are not in the config (left in "
                     "the tables): " + "; ".join(compress_missing(inv.extra)) + ".")
    for f in inv.failures:
        lines.append(f"Failed mission `{f.get('mission')}`: {f.get('error')}")
    return lines


def provenance_lines(inv: Inventory) -> list[str]:
    """Study, commit, content hash (checked against the files now), versions and the config."""
    m = inv.manifest or {}
    cs = m.get("content_sha256")
    now = inv.content_now
    if cs and now:
        check = ("matches the files" if cs == now else
                 f"**does NOT match** the files now (`{now}`); the store changed after the "
                 "manifest was written: `python -m pipeline verify` says how")
    else:
        check = f"recomputed from the files: `{now}`" if now else "no run files"
    lines = [f"- study `{m.get('study', inv.root.name)}`, config file "
             f"`{m.get('config_file', '?')}`, git commit `{m.get('git_commit')}`",
             f"- content_sha256 `{cs}` ({check}); it covers the four run tables' non-wall-clock "
             "columns; the derived `metrics` / `coverage` tables are rebuilt by this report "
             "and not hashed",
             "- versions: " + ", ".join(f"{k} {v}" for k, v in sorted(m.get("versions",
                                                                          {}).items()))]
    if m.get("config"):
        lines += ["", "Config:", "", "```json", json.dumps(m["config"], indent=2,
                                                         sort_keys=True), "```"]
    return lines
