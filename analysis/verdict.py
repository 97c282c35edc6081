"""Section 1 of report.md, "What the study finds", composed from the computed numbers.

Per criterion (path length, ET, flight time): the best algorithm by mean rank, whether the
Iman-Davenport test rejects, and how strongly the post hoc tests (on the scenario means) and
the run-level tests (on the runs) separate the best from each other algorithm. Then the front
quality at the first step and the table of the paper's claims (analysis.claims).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from analysis import paper
from analysis.claims import Claim, per_scenario_best
from analysis.formatting import md_table, names, p_fmt
from analysis.significance import RankAnalysis, RunLevel


def _scenario_evidence(ra: RankAnalysis, best: str) -> str:
    """How the post hoc tests on the N scenario means separate `best` from the others."""
    others = [a for a in ra.algorithms if a != best]
    holm = ra.holm(best)
    groups: dict[tuple[str, ...], list[str]] = {}
    for o in others:
        tests = tuple(name for name, hit in (
            ("LSD", ra.significant(best, o, "lsd")),
            ("Holm", bool(holm.significant[ra.index(o)])),
            ("Nemenyi", ra.significant(best, o, "nemenyi"))) if hit)
        groups.setdefault(tests, []).append(o)
    full = groups.get(("LSD", "Holm", "Nemenyi"), [])
    controlled = [o for t, g in groups.items() if "Holm" in t or "Nemenyi" in t for o in g]
    if not ra.result.rejects_null:
        level = "none (the omnibus test does not reject)"
    elif len(full) == len(others):
        level = "strong"
    elif len(controlled) == len(others):
        level = "moderate"
    elif not controlled:
        level = "weak"
    else:
        level = "partial"

    def who(t: tuple[str, ...]) -> str:
        if not t:
            return "no procedure separates"
        if len(t) == 1:
            return f"{t[0]} alone separates"
        return f"{', '.join(t[:-1])} and {t[-1]} separate"

    parts = [f"{who(t)} it from {names(g)}"
             for t, g in sorted(groups.items(), key=lambda kv: -len(kv[0]))]
    return (f"on the {ra.result.n_blocks} scenario means the evidence is {level} (LSD is "
            "unadjusted; Holm and Nemenyi control multiplicity): " + "; ".join(parts))


def _run_evidence(rl: RunLevel, best: str, others: Sequence[str]) -> str | None:
    """How the per-scenario Mann-Whitney tests on the runs separate `best` from the others."""
    n = len(rl.results)
    if not n:
        return None
    bits = []
    for o in others:
        wins, losses, a12s = rl.better(best, o)
        if not a12s:
            continue
        bit = (f"{paper.label(o)} in {len(wins)} of {n}"
               + (f" and worse in {', '.join(losses)}" if losses else "")
               + f" (median A12 {np.median(a12s):.2f})")
        bits.append(bit)
    runs = "/".join(sorted({str(x) for r in rl.results.values() for x in r.n}))
    return (f"on the runs ({runs} per algorithm and scenario; Mann-Whitney, Holm-adjusted) it "
            "is significantly better than " + "; ".join(bits))


def criterion_verdict(ra: RankAnalysis, rl: RunLevel, tables: str,
                      collisions: Mapping[str, list[tuple[str, int]]] | None = None,
                      same_as: RankAnalysis | None = None) -> list[str]:
    """The verdict on one criterion; `same_as` shortens it when the ranks equal another's."""
    q = rl.quantity
    head = f"**{ra.title}** ({tables})."
    if ra.result is None:
        return [f"{head} No Friedman test: {ra.reason}."]
    r = ra.result
    best = ra.best()
    ranks = ra.mean_ranks()
    order = sorted(ra.algorithms, key=lambda a: (ranks[a], a))
    ranking = " < ".join(f"{paper.label(a)} {ranks[a]:.2f}" for a in order)
    decision = ("the algorithms differ" if r.rejects_null
                else "no significant difference between the algorithms")
    run_line = _run_evidence(rl, best[0], [a for a in ra.algorithms if a != best[0]]) \
        if len(best) == 1 else None
    if (same_as is not None and same_as.result is not None
            and same_as.algorithms == ra.algorithms and same_as.blocks == ra.blocks
            and np.array_equal(same_as.result.ranks, r.ranks)):
        lines = [f"{head} The same ranks as {same_as.title.lower()} in every scenario, so the "
                 f"same Friedman and post hoc results (best {names(best)})."]
        if run_line:
            lines.append(f"{run_line[0].upper()}{run_line[1:]}.")
        return lines
    lines = [f"{head} Best: {names(best)} (mean rank over {r.n_blocks} scenarios; "
             f"{'higher' if q.higher_better else 'lower'} {q.label} is better): {ranking}. "
             f"Iman-Davenport F_F = {r.iman_davenport:.2f} against critical "
             f"{r.critical_f:.2f} ({p_fmt(r.iman_davenport_p)}): {decision}."]
    if len(best) == 1:
        lines.append(f"That {names(best)} is best: {_scenario_evidence(ra, best[0])}"
                     + (f"; {run_line}" if run_line else "") + ".")
    else:
        lines.append(f"{names(best)} tie for the best mean rank.")
    if collisions:
        lines.append("Caveat: a short path is no merit if the flight enters an obstacle; flown "
                     "trajectories that collide, per scenario: " + "; ".join(
                         f"{s} {', '.join(f'{paper.label(a)} {n}' for a, n in c)}"
                         for s, c in sorted(collisions.items())) + ".")
    return lines


def front_verdict(t3: pd.DataFrame | None, t4: pd.DataFrame | None, t5: pd.DataFrame | None,
                  analyses: Mapping[str, RankAnalysis]) -> list[str]:
    """Front quality at the first step (Tables 3-5): the best per scenario and across them."""
    lines = []
    for df, label, col, hb in ((t3, "MS (mean, higher is better)", "mean", True),
                               (t4, "HV at (1.1, 1.1) (mean, higher is better)", "mean", True),
                               (t4, "IGD+ (mean, lower is better)", "igd_plus_mean", False)):
        best = per_scenario_best(df, col, hb)
        if best:
            lines.append(f"- {label}: " + "; ".join(f"{s} {names(b)}" for s, b in
                                                    sorted(best.items())) + ".")
    if t5 is not None and not t5.empty:
        bits = []
        for s, sub in t5.groupby("scenario"):
            m = sub.groupby("a")["mean"].mean()
            m = m.dropna()
            if len(m):
                bits.append(f"{s} {names([m.idxmax()])} ({m.max():.2f})")
        lines.append("- C-metric, highest average C(A, ·) over the other algorithms: "
                     + "; ".join(bits) + ".")
    for key in ("ms", "hv"):
        ra = analyses[key]
        if ra.result is not None:
            r = ra.result
            lines.append(f"- across scenarios ({ra.title}): best mean rank {names(ra.best())}; "
                         f"Iman-Davenport {p_fmt(r.iman_davenport_p)} "
                         f"({'significant' if r.rejects_null else 'not significant'}); "
                         f"scenarios where every algorithm ties (e.g. all fronts empty) carry "
                         "no information.")
    empty = t3[t3["empty_fronts"] > 0] if t3 is not None else None
    if empty is not None and not empty.empty:
        lines.append("- runs with an empty first-step front (no feasible archive member): "
                     + ", ".join(f"{r.scenario}/{r.algorithm} {int(r.empty_fronts)} of "
                                 f"{int(r.n)}" for r in empty.itertuples()) + ".")
    return lines


def _time_reading(t6: pd.DataFrame) -> str:
    """What ET is made of here, and how far our paths are from the straight line."""
    share = (t6["planning_mean"] / t6["et_mean"]).median()
    over = (t6["pl_mean"] / t6["straight_line_km"]).median() - 1
    et = paper.TABLE6_ET["s3"]
    if share < 0.01:
        reading = ("so ET is in effect the flight time, which follows the path length; the "
                   f"paper's ET gaps (e.g. NSGA-II {et['nsga2']['mean']} s against MOMVO "
                   f"{et['momvo']['mean']} s in scenario 3) would need planning times our "
                   "implementation does not come near")
    else:
        reading = "so planning time weighs in the ET ranking beside the flight time"
    return (f"Planning is a median {100 * share:.2g} % of our ET, {reading}. Our mean "
            f"paths are a median {100 * over:.1f} % longer than the straight line.")


def findings_section(frames: Mapping[str, pd.DataFrame | None],
                     analyses: Mapping[str, RankAnalysis], levels: Mapping[str, RunLevel],
                     claims: Sequence[Claim], partial: bool) -> list[str]:
    """Section 1 of report.md from the query results (`frames`, keyed by SQL file) and tests."""
    out = ["## 1. What the study finds", ""]
    if partial:
        out += ["> Built from a partial store (section 2): the verdict below covers the "
                "missions present only.", ""]
    t6 = frames.get("table6_pl_et")
    collisions: dict[str, list[tuple[str, int]]] = {}
    if t6 is not None:
        for r in t6[t6["n_collided"] > 0].itertuples():
            collisions.setdefault(r.scenario, []).append((r.algorithm, int(r.n_collided)))
    for key, tables in (("path_length", "Tables 6, 7, 9"), ("elapsed_time", "Tables 6, 8, 10"),
                        ("flight_time", "Table 6, flight columns; Table 8, flight_rank")):
        same = analyses["path_length"] if key != "path_length" else None
        out += criterion_verdict(analyses[key], levels[key], tables,
                                 collisions if key == "path_length" else None, same) + [""]
    if t6 is not None and not t6.empty:
        out += [_time_reading(t6), ""]
    t3, t4, t5 = (frames.get(k) for k in ("table3_ms", "table4_hv", "table5_c"))
    out += ["**Front quality at the first step** (Tables 3-5):", "",
            *front_verdict(t3, t4, t5, analyses), ""]
    out += ["### The paper's claims against our numbers", "",
            md_table(["claim", "verdict", "evidence"],
                     [[c.claim, c.verdict, c.evidence] for c in claims]), ""]
    return out
