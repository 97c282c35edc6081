"""The paper's Section 5 claims, each checked against the study's numbers.

A claim holds when it holds in every scenario, partly when in some, and cannot be checked when
the table or algorithm it is about is missing from the store. The evidence names the numbers,
in plain words (no markup), so any renderer can print it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import pandas as pd

from analysis import paper
from analysis.formatting import alg_order, fmt, names, p_fmt
from analysis.significance import RankAnalysis, paper_ff_lsd

M = paper.PROPOSED  # the claims are all about the paper's MOMVO, or measured against it
L = paper.LABELS
F_CRIT = paper.CRITICAL_VALUES["f_crit"]


@dataclass(frozen=True)
class Claim:
    claim: str
    verdict: str  # holds | partly | does not hold | cannot be checked
    evidence: str


def per_scenario_best(df: pd.DataFrame | None, column: str, higher_better: bool) -> dict:
    """Per scenario, the algorithms (paper order) with the best value of `column`."""
    if df is None or df.empty:
        return {}
    out = {}
    for s, sub in df.groupby("scenario"):
        v = sub.set_index("algorithm")[column].astype(float)
        target = v.max() if higher_better else v.min()
        out[s] = [a for a in alg_order(v.index) if v[a] == target]
    return out


def _majority(hits: Sequence[str], total: Sequence[str]) -> str:
    """The verdict of a claim made for every scenario, from the scenarios where it holds."""
    if not total:
        return "cannot be checked"
    if len(hits) == len(total):
        return "holds"
    return "partly" if hits else "does not hold"


def _tally(hits: Sequence[str], total: Sequence[str]) -> str:
    return f"{len(hits)} of {len(total)} scenarios" + (f" ({', '.join(hits)})" if hits else "")


def _ms_claim(t3: pd.DataFrame | None) -> Claim:
    if t3 is None or M not in set(t3["algorithm"]):
        return Claim("Table 3: MOMVO has the largest MS", "cannot be checked",
                     "MOMVO or the table is missing")
    best = per_scenario_best(t3, "mean", True)
    scen = sorted(best)
    hits = [s for s in scen if M in best[s] and len(best[s]) < len(
        set(t3[t3["scenario"] == s]["algorithm"]))]
    ev = "; ".join(f"{s}: top {names(best[s])}" for s in scen)
    return Claim("Table 3: MOMVO has the largest maximum spread", _majority(hits, scen),
                 f"MOMVO on top (ties counted unless every algorithm ties) in "
                 f"{_tally(hits, scen)}. {ev}.")


def _hv_claim(t4: pd.DataFrame | None) -> Claim:
    if t4 is None or M not in set(t4["algorithm"]):
        return Claim("Table 4: MOMVO has the largest HV after MOGWO", "cannot be checked",
                     "MOMVO or the table is missing")
    scen = sorted(per_scenario_best(t4, "mean", True))
    hits = []
    tops = []
    for s in scen:
        v = t4[t4["scenario"] == s].set_index("algorithm")["mean"].astype(float)
        order = sorted(v.index, key=lambda a: (-v[a], a))
        tops.append(f"{s}: {' > '.join(L.get(a, a) for a in order[:2])}")
        if order[:2] == ["mogwo", M]:
            hits.append(s)
    return Claim("Table 4: MOGWO, then MOMVO, have the best HV", _majority(hits, scen),
                 f"Order MOGWO > MOMVO on top in {_tally(hits, scen)}. Top two: "
                 f"{'; '.join(tops)}.")


def _coverage_claim(t5: pd.DataFrame) -> Claim:
    scen = sorted(t5["scenario"].unique())
    hits, parts = [], []
    for s in scen:
        sub = t5[t5["scenario"] == s].set_index(["a", "b"])["mean"]
        others = [o for o in alg_order(t5["b"]) if o != M and (M, o) in sub.index]
        ok = [o for o in others if (sub[(M, o)] if not pd.isna(sub[(M, o)]) else -1)
              > (sub[(o, M)] if not pd.isna(sub[(o, M)]) else -1)]
        if others and len(ok) == len(others):
            hits.append(s)
        parts.append(f"{s}: " + ", ".join(
            f"C(MOMVO,{L.get(o, o)}) {fmt(sub[(M, o)])} vs {fmt(sub[(o, M)])}"
            for o in others))
    return Claim("Table 5: MOMVO surpasses every other algorithm on the C-metric "
                 "(C(MOMVO, X) > C(X, MOMVO))", _majority(hits, scen),
                 f"Holds against every X in {_tally(hits, scen)}. "
                 + "; ".join(parts[:2]) + ("; ..." if len(parts) > 2 else "")
                 + " (full pairs in Table 5).")


def _rank_claims(ra: RankAnalysis, tab: str, pairs_tab: str,
                 published_sums: Mapping[str, float]) -> list[Claim]:
    """Tables 7/8 (lowest rank sum), Section 5 (Iman-Davenport), Tables 9/10 (LSD)."""
    if ra.result is None or M not in ra.algorithms:
        return [Claim(f"{tab}: MOMVO has the lowest rank sum ({ra.title})",
                      "cannot be checked", ra.reason or "MOMVO missing")]
    sums = ra.rank_sums()
    best = ra.best()
    verdict = "holds" if best == [M] else "partly" if M in best else "does not hold"
    out = [Claim(
        f"{tab}: MOMVO has the lowest rank sum ({ra.title}; paper: MOMVO {published_sums[M]})",
        verdict, "Ours: " + ", ".join(f"{L.get(a, a)} {fmt(sums[a])}"
                                      for a in sorted(sums, key=lambda a: sums[a])) + ".")]
    r = ra.result
    ff, _ = paper_ff_lsd(ra.criterion)
    out.append(Claim(
        f"Section 5: Iman-Davenport rejects equal performance on {ra.title} "
        f"(paper: F_F = {ff} > {F_CRIT})",
        "holds" if r.rejects_null else "does not hold",
        f"Ours: F_F = {r.iman_davenport:.3f}, critical {r.critical_f:.3f}, "
        f"{p_fmt(r.iman_davenport_p)}."))
    others = [a for a in ra.algorithms if a != M]
    beaten = [o for o in others if ra.significant(M, o, "lsd") and sums[M] < sums[o]]
    out.append(Claim(
        f"{pairs_tab}: MOMVO outperforms every other algorithm (LSD) on {ra.title}",
        "holds" if len(beaten) == len(others) else "partly" if beaten else "does not hold",
        (f"MOMVO's rank sum is lower by more than the LSD ({r.lsd:.3f}) against "
         f"{names(beaten)}" + (f"; not against {names(set(others) - set(beaten))}"
                               if len(beaten) < len(others) else "") + "."
         if beaten else f"MOMVO's rank sum is not lower by more than the LSD "
         f"({r.lsd:.3f}) than any other algorithm's.")))
    return out


def _mission_claim(missions: pd.DataFrame) -> Claim:
    """Judged from `success` (reached the goal, no flown collision), with the planned
    collisions beside it: a plan that enters a sphere is a failure of the planner even when the
    flight happens to miss it."""
    n = len(missions)
    if "success" in missions:  # stores of the first version have no success column
        success = missions["success"].astype(bool)
    else:
        success = missions["reached_goal"].astype(bool) & (missions["collisions_flown"] == 0)
    failed = missions[~success]
    planned = missions[missions["planned_min_clearance_km"] < 0]
    by_alg = ", ".join(f"{L.get(a, a)} {len(g)}" for a, g in failed.groupby("algorithm"))
    ok = failed.empty and planned.empty
    return Claim(
        "Section 5: all algorithms complete the mission avoiding all moving obstacles",
        "holds" if ok else "does not hold",
        f"{int(success.sum())} of {n} missions succeed (reach the goal with no flown "
        f"collision, radius R, no margin)" + (f"; the failures: {by_alg}" if by_alg else "")
        + f"; {len(planned)} of {n} planned paths enter a sphere.")


def _few_solutions_claim(t3: pd.DataFrame) -> Claim:
    best_small = per_scenario_best(t3, "front_size_mean", False)
    scen = sorted(best_small)
    hits = [s for s in scen if "nsga2" in best_small[s]]
    return Claim(
        "Section 5: NSGA-II finds only a few feasible solutions (first step)",
        _majority(hits, scen),
        f"NSGA-II has the smallest mean preprocessed front in {_tally(hits, scen)}; "
        f"mean sizes in {scen[0]}: " + ", ".join(
            f"{L.get(r.algorithm, r.algorithm)} {r.front_size_mean:.1f}"
            for r in t3[t3["scenario"] == scen[0]].itertuples()) + ".")


def _z_claim(zfl: pd.DataFrame) -> Claim:
    top = per_scenario_best(zfl, "z_travel_km", True)
    scen = sorted(top)
    hits = [s for s in scen if "mopso" in top[s]]
    return Claim(
        "Section 5: MOPSO's path fluctuates most along Z", _majority(hits, scen),
        f"MOPSO has the largest summed |dz| of the planned path in {_tally(hits, scen)}; "
        + "; ".join(f"{s}: {names(top[s])}" for s in scen) + ".")


def _direct_path_claim(t6: pd.DataFrame) -> Claim:
    best = per_scenario_best(t6, "pl_mean", False)
    scen = sorted(best)
    hits = [s for s in scen if M in best[s]]
    return Claim("Section 5: MOMVO gives the most direct (shortest) path",
                 _majority(hits, scen),
                 f"MOMVO has the shortest mean path in {_tally(hits, scen)}; "
                 + "; ".join(f"{s}: {names(best[s])}" for s in scen) + ".")


def paper_claims(t3: pd.DataFrame | None, t4: pd.DataFrame | None, t5: pd.DataFrame | None,
                 t6: pd.DataFrame | None, zfl: pd.DataFrame | None,
                 analyses: Mapping[str, RankAnalysis],
                 missions: pd.DataFrame | None) -> list[Claim]:
    """The paper's Section 5 claims, each checked against our numbers (Tables 3-10 order).

    A claim whose table or algorithm is absent is left out, except those of Tables 3, 4, 7
    and 8, which say they cannot be checked.
    """
    claims = [_ms_claim(t3), _hv_claim(t4)]
    if t5 is not None and M in set(t5["a"]):
        claims.append(_coverage_claim(t5))
    claims += _rank_claims(analyses["path_length"], "Table 7", "Table 9",
                           paper.TABLE7_RANK_SUMS)
    claims += _rank_claims(analyses["elapsed_time"], "Table 8", "Table 10",
                           paper.TABLE8_RANK_SUMS)
    if missions is not None and not missions.empty:
        claims.append(_mission_claim(missions))
    if t3 is not None and "nsga2" in set(t3["algorithm"]):
        claims.append(_few_solutions_claim(t3))
    if zfl is not None and "mopso" in set(zfl["algorithm"]):
        claims.append(_z_claim(zfl))
    if t6 is not None and M in set(t6["algorithm"]):
        claims.append(_direct_path_claim(t6))
    return claims
