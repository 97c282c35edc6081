"""The reading family: several studies of the same protocol under different readings of the
paper, side by side (docs/design.md section 6, "the reading family").

`summarize(name, manifest, con)` reduces one study (its manifest and a connection to its
catalog) to what the family index compares: the paper's claims as this study judges them, the
mean path length of every scenario x algorithm cell over the straight line, and the path-length
ranking. `family_index(summaries)` puts the studies together: the claims matrix, each study's
distance to the paper's Table 6, the rank agreement between studies, and which conclusions
survive every reading. Plain data in, plain data out; analysis.markdown.family renders it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import combinations

import duckdb
import pandas as pd
from scipy import stats as sps

from analysis import paper
from analysis.claims import Claim, paper_claims
from analysis.queries import criterion_frames, try_sql
from analysis.significance import RankAnalysis, rank_analyses

PAPER_STUDY = "paper"  # the text as written: the others are described by what they change
QUERIES = ("table3_ms", "table4_hv", "table5_c", "table6_pl_et", "scores", "z_fluctuation")
CELLS = """
SELECT scenario, algorithm, count(*) AS n, avg(path_length_km) AS pl_mean,
       avg(path_length_km / straight_line_km - 1) AS pl_over_line,
       any_value(straight_line_km) AS straight_km
FROM missions GROUP BY ALL ORDER BY ALL
"""


@dataclass(frozen=True, eq=False)
class StudySummary:
    """One study of the family, as the index compares it."""

    name: str
    config: Mapping  # the manifest's resolved config
    complete: bool
    missions: int
    claims: tuple[Claim, ...]
    cells: pd.DataFrame  # scenario, algorithm, n, pl_mean (km), pl_over_line, straight_km
    path_length: RankAnalysis  # Friedman over the scenarios on mean path length

    def pl_mean(self) -> dict[tuple[str, str], float]:
        return {(r.scenario, r.algorithm): float(r.pl_mean) for r in self.cells.itertuples()}


def summarize(name: str, manifest: Mapping, con: duckdb.DuckDBPyConnection) -> StudySummary:
    """Claims, path lengths and the path-length ranking of one study, from its catalog."""
    q, _ = try_sql(con, QUERIES)
    analyses = rank_analyses(criterion_frames(con).means)
    missions = con.execute("SELECT * FROM missions ORDER BY scenario, algorithm, run").df()
    claims = paper_claims(q["table3_ms"], q["table4_hv"], q["table5_c"], q["table6_pl_et"],
                          q["z_fluctuation"], analyses, missions)
    return StudySummary(name, manifest.get("config", {}), bool(manifest.get("complete")),
                        len(missions), tuple(claims), con.execute(CELLS).df(),
                        analyses["path_length"])


def changes(config: Mapping, base: Mapping | None) -> list[str]:
    """What ``config`` sets differently from ``base`` (the paper study's config), as
    ``key = value`` strings; protocol keys only (name, runs and the id lists are not)."""
    if base is None:
        return []
    out = []
    for key in ("variant", "pop_size", "iterations", "seed"):
        if config.get(key) != base.get(key):
            out.append(f"{key} = {config.get(key)!r}")
    for table in ("world", "flight", "algorithm"):
        mine, theirs = config.get(table, {}), base.get(table, {})
        for k in sorted(set(mine) | set(theirs)):
            if mine.get(k) != theirs.get(k):
                out.append(f"{table}.{k} = {mine.get(k, '(default)')!r}")
    return out


def distance_to_paper(pl_mean: Mapping[tuple[str, str], float]) -> tuple[float, int]:
    """Mean absolute log ratio of our mean path length to the paper's Table 6 mean, over the
    cells both have, and how many cells that is (25 for a full study)."""
    logs = [abs(math.log(v / paper.TABLE6_PL[s][a]["mean"]))
            for (s, a), v in pl_mean.items()
            if s in paper.TABLE6_PL and a in paper.TABLE6_PL[s] and v > 0]
    return (sum(logs) / len(logs) if logs else math.nan), len(logs)


def paper_pl_over_line(straight: Mapping[str, float]) -> dict[tuple[str, str], float]:
    """The paper's Table 6 mean path length over our straight line, per cell (the straight
    line of a scenario is the same in every reading)."""
    return {(s, a): paper.TABLE6_PL[s][a]["mean"] / straight[s] - 1.0
            for s in sorted(straight) if s in paper.TABLE6_PL
            for a in paper.ALGORITHMS}


@dataclass(frozen=True)
class ClaimRow:
    claim: str
    verdicts: tuple[str, ...]  # one per study, in the index's study order

    @property
    def robust(self) -> bool:
        """The same verdict in every study that could check it."""
        checked = {v for v in self.verdicts if v != "cannot be checked"}
        return len(checked) == 1


@dataclass(frozen=True, eq=False)
class FamilyIndex:
    studies: tuple[StudySummary, ...]  # the paper study first, then by name
    changes: dict[str, list[str]]  # study -> what it changes against the paper study
    claims: tuple[ClaimRow, ...]
    distances: tuple[tuple[str, float, int], ...]  # (study, distance, cells), closest first
    kendall: dict[tuple[str, str], float]  # rank agreement on path length, pairs of studies
    paper_cells: dict[tuple[str, str], float]  # the paper's Table 6 PL over the straight line


def _order(summaries: Sequence[StudySummary]) -> list[StudySummary]:
    return sorted(summaries, key=lambda s: (s.name != PAPER_STUDY, s.name))


def family_index(summaries: Sequence[StudySummary]) -> FamilyIndex:
    """The studies side by side (see the module docstring)."""
    studies = _order(summaries)
    base = next((s.config for s in studies if s.name == PAPER_STUDY), None)
    texts = list(dict.fromkeys(c.claim for s in studies for c in s.claims))
    rows = tuple(ClaimRow(t, tuple(next((c.verdict for c in s.claims if c.claim == t),
                                        "cannot be checked") for s in studies))
                 for t in texts)
    dist = sorted(((s.name, *distance_to_paper(s.pl_mean())) for s in studies),
                  key=lambda d: (math.isnan(d[1]), d[1], d[0]))
    kendall = {}
    for a, b in combinations(studies, 2):
        ra, rb = a.path_length.mean_ranks(), b.path_length.mean_ranks()
        common = [alg for alg in paper.ALGORITHMS if alg in ra and alg in rb]
        if len(common) >= 3:
            tau = sps.kendalltau([ra[x] for x in common], [rb[x] for x in common]).statistic
            kendall[(a.name, b.name)] = float(tau)
    straight = {r.scenario: float(r.straight_km) for s in studies for r in s.cells.itertuples()}
    return FamilyIndex(tuple(studies), {s.name: changes(s.config, base) for s in studies},
                       rows, tuple(dist), kendall, paper_pl_over_line(straight))
