"""What the store holds against what its config asks for: missing, extra and failed missions.

An `Inventory` is plain data read from the store by the caller (pipeline.report): the
manifest, the complete missions, the failure records and the content hash of the files now.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import product
from pathlib import Path

from analysis.derived_tables import MissionKey
from planner.plugin_ids import algorithm_id  # a plugin's spec -> its store id


@dataclass(frozen=True)
class Inventory:
    """What the store holds against what its config asks for."""

    root: Path
    manifest: dict | None
    present: list[MissionKey]  # complete missions, sorted
    failures: list[dict]  # the records under DIR/failed/
    content_now: str | None  # content_sha256 of the run files now; None without any

    @property
    def config(self) -> dict | None:
        return (self.manifest or {}).get("config")

    @property
    def runs(self) -> int | None:
        return self.config["runs"] if self.config else None

    @property
    def expected(self) -> list[MissionKey]:
        cfg = self.config
        if not cfg:
            return []
        algorithms = sorted(map(algorithm_id, cfg["algorithms"]))
        return list(product(sorted(cfg["scenarios"]), algorithms,
                            range(cfg["runs"])))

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


def status_line(inv: Inventory) -> str:
    """One line for the console: complete, or how many missions are missing."""
    if inv.manifest is None:
        return f"PARTIAL: no manifest, {len(inv.present)} complete missions"
    want = set(inv.expected)
    missing = len(want - set(inv.present))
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
