"""This study's ranking beside the `clean` study's (configs/clean.toml), as data.

The clean study (the `clean` variant, with fixes and equal budgets) shows whether the best
algorithm and the ranking found under the paper's protocol survive without it. The caller
reads the clean study (its manifest and the rank analyses of its `scores` query).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from scipy import stats as sps

from analysis.formatting import alg_order
from analysis.significance import RankAnalysis


@dataclass(frozen=True)
class CriterionChange:
    """One criterion's best algorithm and ranking here and in the clean study."""

    key: str
    reason: str = ""  # why the two cannot be compared; empty when they can
    best_here: tuple[str, ...] = ()
    best_clean: tuple[str, ...] = ()
    kendall_tau: float = float("nan")  # between the two rankings' mean ranks
    clean_p: float = float("nan")  # the clean study's Iman-Davenport p
    clean_rejects: bool = False


@dataclass(frozen=True)
class CleanComparison:
    variant: str | None
    complete: bool
    content_sha256: str
    algorithms: tuple[str, ...]  # both studies' algorithms, the paper's order
    # [criterion][algorithm] -> (mean rank here, in the clean study), None where absent
    mean_ranks: dict[str, dict[str, tuple[float | None, float | None]]]
    criteria: tuple[CriterionChange, ...]


def compare(here: Mapping[str, RankAnalysis], there: Mapping[str, RankAnalysis],
            manifest: Mapping) -> CleanComparison:
    """This study's rank analyses (`here`) beside the clean study's (`there`, its manifest)."""
    algs = alg_order(set(here["path_length"].algorithms) | set(there["path_length"].algorithms))
    ranks = {key: {a: (here[key].mean_ranks().get(a), there[key].mean_ranks().get(a))
                   for a in algs} for key in there}
    criteria = []
    for key in there:
        h, c = here[key], there[key]
        if h.result is None or c.result is None:
            criteria.append(CriterionChange(key, h.reason or c.reason))
            continue
        common = [a for a in h.algorithms if a in c.algorithms]
        tau = sps.kendalltau([h.mean_ranks()[a] for a in common],
                             [c.mean_ranks()[a] for a in common]).statistic
        criteria.append(CriterionChange(key, "", tuple(h.best()), tuple(c.best()), float(tau),
                                        c.result.iman_davenport_p, c.result.rejects_null))
    return CleanComparison(manifest.get("config", {}).get("variant"),
                           bool(manifest.get("complete")), manifest.get("content_sha256", "?"),
                           tuple(algs), ranks, tuple(criteria))
