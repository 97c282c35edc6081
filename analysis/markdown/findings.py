"""Section 1 of report.md, "What the study finds", worded from analysis.verdict's data."""

from __future__ import annotations

from analysis import paper
from analysis.criteria import by_key
from analysis.formatting import names, p_fmt
from analysis.markdown.cells import md_table
from analysis.verdict import (
    CriterionFinding,
    Findings,
    FrontFindings,
    RunSummary,
    Separation,
    TimeReading,
)

LEVELS = {"none": "none (the omnibus test does not reject)"}


def _who(s: Separation) -> str:
    t = s.tests
    if not t:
        return "no procedure separates"
    if len(t) == 1:
        return f"{t[0]} alone separates"
    return f"{', '.join(t[:-1])} and {t[-1]} separate"


def _scenario_evidence(f: CriterionFinding) -> str:
    parts = [f"{_who(s)} it from {names(s.algorithms)}" for s in f.separations]
    return (f"on the {f.analysis.result.n_blocks} scenario means the evidence is "
            f"{LEVELS.get(f.level, f.level)} (LSD is unadjusted; Holm and Nemenyi control "
            "multiplicity): " + "; ".join(parts))


def _run_evidence(rs: RunSummary) -> str:
    bits = [f"{paper.label(v.other)} in {v.wins} of {rs.scenarios}"
            + (f" and worse in {', '.join(v.losses)}" if v.losses else "")
            + f" (median A12 {v.median_a12:.2f})" for v in rs.versus]
    runs = "/".join(str(n) for n in rs.runs)
    return (f"on the runs ({runs} per algorithm and scenario; Mann-Whitney, Holm-adjusted) it "
            "is significantly better than " + "; ".join(bits))


def criterion_lines(f: CriterionFinding) -> list[str]:
    ra, q = f.analysis, f.run_level.criterion
    head = f"**{ra.title}** ({by_key(f.key).tables})."
    if ra.result is None:
        return [f"{head} No Friedman test: {ra.reason}."]
    r = ra.result
    run_line = _run_evidence(f.runs) if f.runs else None
    if f.same_as is not None:
        lines = [f"{head} The same ranks as {f.same_as.title.lower()} in every scenario, so the "
                 f"same Friedman and post hoc results (best {names(f.best)})."]
        if run_line:
            lines.append(f"{run_line[0].upper()}{run_line[1:]}.")
        return lines
    ranking = " < ".join(f"{paper.label(a)} {rank:.2f}" for a, rank in f.ranking)
    decision = ("the algorithms differ" if r.rejects_null
                else "no significant difference between the algorithms")
    lines = [f"{head} Best: {names(f.best)} (mean rank over {r.n_blocks} scenarios; "
             f"{'higher' if q.higher_better else 'lower'} {q.label} is better): {ranking}. "
             f"Iman-Davenport F_F = {r.iman_davenport:.2f} against critical "
             f"{r.critical_f:.2f} ({p_fmt(r.iman_davenport_p)}): {decision}."]
    if len(f.best) == 1:
        lines.append(f"That {names(f.best)} is best: {_scenario_evidence(f)}"
                     + (f"; {run_line}" if run_line else "") + ".")
    else:
        lines.append(f"{names(f.best)} tie for the best mean rank.")
    if f.collisions:
        lines.append("Caveat: a short path is no merit if the flight enters an obstacle; flown "
                     "trajectories that collide, per scenario: " + "; ".join(
                         f"{s} {', '.join(f'{paper.label(a)} {n}' for a, n in c)}"
                         for s, c in sorted(f.collisions.items())) + ".")
    return lines


def time_line(t: TimeReading) -> str:
    """What ET is made of here, and how far our paths are from the straight line."""
    if t.planning_negligible:
        g = t.gap
        example = (f" (e.g. {paper.label(g.slow)} {g.paper_slow} s against "
                   f"{paper.label(g.fast)} {g.paper_fast} s in scenario {g.scenario}, "
                   f"where ours are {g.ours_slow:.1f} s and {g.ours_fast:.1f} s)"
                   if g is not None else "")
        reading = ("so ET is in effect the flight time, which follows the path length; the "
                   f"paper's ET gaps{example} would need planning times our implementation "
                   "does not come near")
    else:
        reading = "so planning time weighs in the ET ranking beside the flight time"
    return (f"Planning is a median {100 * t.planning_share:.2g} % of our ET, {reading}. Our "
            f"mean paths are a median {100 * t.over_straight_line:.1f} % longer than the "
            "straight line.")


FRONT_LABELS = {"ms": "MS (mean, higher is better)",
                "hv": "HV at (1.1, 1.1) (mean, higher is better)",
                "igd_plus": "IGD+ (mean, lower is better)"}


def front_lines(f: FrontFindings) -> list[str]:
    """Front quality at the first step (Tables 3-5): the best per scenario and across them."""
    lines = [f"- {FRONT_LABELS[key]}: " + "; ".join(f"{s} {names(b)}" for s, b in
                                                     sorted(best.items())) + "."
             for key, best in f.best]
    if f.coverage is not None:
        lines.append("- C-metric, highest average C(A, ·) over the other algorithms: "
                     + "; ".join(f"{s} {names([a])} ({c:.2f})" for s, a, c in f.coverage) + ".")
    for ra in f.analyses:
        r = ra.result
        lines.append(f"- across scenarios ({ra.title}): best mean rank {names(ra.best())}; "
                     f"Iman-Davenport {p_fmt(r.iman_davenport_p)} "
                     f"({'significant' if r.rejects_null else 'not significant'}); "
                     f"scenarios where every algorithm ties (e.g. all fronts empty) carry "
                     "no information.")
    if f.empty:
        lines.append("- runs with an empty first-step front (no feasible archive member): "
                     + ", ".join(f"{s}/{a} {k} of {n}" for s, a, k, n in f.empty) + ".")
    return lines


def verdict_lines(f: Findings) -> list[str]:
    """The verdict per criterion, what ET is made of, the front quality (Section 1 but the
    claims)."""
    out = []
    if f.partial:
        out += ["> Built from a partial store (section 2): the verdict below covers the "
                "missions present only.", ""]
    for c in f.criteria:
        out += criterion_lines(c) + [""]
    if f.time is not None:
        out += [time_line(f.time), ""]
    return out + ["**Front quality at the first step** (Tables 3-5):", "",
                  *front_lines(f.fronts), ""]


def findings_section(f: Findings) -> list[str]:
    out = ["## 1. What the study finds", "", *verdict_lines(f)]
    out += ["### The paper's claims against our numbers", "",
            md_table(["claim", "verdict", "evidence"],
                     [[c.claim, c.verdict, c.evidence] for c in f.claims]), ""]
    return out
