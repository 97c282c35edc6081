"""The paper's errata: the fixed list of how the project reads them (docs/design.md section 5),
and the checks computed on the paper's own published tables (analysis.paper).

The list is documentation, not findings; the checks recompute what the paper prints (rank
sums, F_F, LSD, feasible standard deviations, Pareto compliance) from its own numbers.
"""

from __future__ import annotations

from collections.abc import Mapping

from analysis import paper
from analysis import stats as st

ERRATA = (
    "Eq. 2: phi is printed as w_{i-1} - w_i, which makes minimising f2 reward U-turns; read as "
    "the turning angle between consecutive legs.",
    "Eqs. 4-6: v(t+dt) dt + a dt^2 / 2 double-counts the acceleration; exact kinematics used.",
    "Eq. 7 writes x_{i-1} where the text means the segment w_i -> w_{i+1}.",
    "Eq. 13 tests the infinite line at one instant; the text means the segment, and the "
    "obstacle moves (default constraint: swept closest approach).",
    "Eqs. 16-18 (MOMVO) are garbled; read as in docs/optimizers.md section 3 (wormhole "
    "Best +- TDR((ub-lb) r4 + lb), second branch r3 >= 0.5, TDR = 1 - t^(1/p)/T^(1/p), p = 6).",
    "Table 1, scenario 3: the last speed [3, 0.5, 0, 2] has four components; read as "
    "[3, 0.5, 2].",
    "Table 1 prints speeds in km/s (read as m/s); R, dt, n, bounds, mu, archive size and p are "
    "not given (docs/design.md section 2 fixes them).",
    "Table 6: Best > Mean (scenario 2), best path lengths below the straight-line lower bound "
    "(scenarios 3 and 5), most STD cells impossible for 10 runs (checked below).",
    "Section 5 calls F_F = 27.25 the elapsed-time statistic; it is the path-length one "
    "(Table 7); 79.33 is Table 8's.",
    "Tables 4 and 5 contradict each other (C(MOMVO, MOGWO) = 0.99 with HV(MOMVO) < "
    "HV(MOGWO)); no Pareto-compliant HV reproduces both.",
)


def paper_checks() -> list[str]:
    """Checks on the paper's own published tables (analysis.paper), computed, not copied."""
    out = []
    for key, scores, ff, lsd in (("path length", paper.TABLE7_SCORES, "ff_path_length",
                                  "lsd_path_length"),
                                 ("travel time", paper.TABLE8_SCORES, "ff_travel_time",
                                  "lsd_travel_time")):
        r = st.friedman(paper.as_matrix(scores), paper.ALPHA)
        sums = dict(zip(paper.ALGORITHMS, r.rank_sums, strict=True))
        printed = paper.TABLE7_RANK_SUMS if key == "path length" else paper.TABLE8_RANK_SUMS
        same = all(sums[a] == printed[a] for a in paper.ALGORITHMS)
        out.append(f"From the paper's own Table {7 if key == 'path length' else 8} means "
                   f"({key}): rank sums {'match' if same else 'DO NOT match'} the printed ones; "
                   f"F_F = {r.iman_davenport:.4f} (printed {paper.CRITICAL_VALUES[ff]}), LSD = "
                   f"{r.lsd:.4f} (printed {paper.CRITICAL_VALUES[lsd]}), critical F = "
                   f"{r.critical_f:.4f} (printed {paper.CRITICAL_VALUES['f_crit']}).")
    bad: dict[str, int] = {}
    total: dict[str, int] = {}

    def check(name: str, cell: Mapping[str, float], higher_better: bool) -> None:
        lo, hi = ((cell["worst"], cell["best"]) if higher_better
                  else (cell["best"], cell["worst"]))
        total[name] = total.get(name, 0) + 1
        if not st.sd_possible(cell["std"], lo, cell["mean"], hi, paper.N_RUNS):
            bad[name] = bad.get(name, 0) + 1

    for alg in paper.ALGORITHMS:
        check("Table 3 MS", paper.TABLE3_MS[alg], True)
        check("Table 4 HV", paper.TABLE4_HV[alg], True)
        for s in paper.SCENARIOS:
            check("Table 6 PL", paper.TABLE6_PL[s][alg], False)
            check("Table 6 ET", paper.TABLE6_ET[s][alg], False)
    for cell in paper.TABLE5_C.values():
        check("Table 5 C", cell, True)
    out.append(f"Printed STD impossible for {paper.N_RUNS} runs with the printed best, mean "
               f"and worst (range / sqrt({2 * paper.N_RUNS}) <= SD <= Bhatia-Davis bound): "
               + ", ".join(f"{k} {bad.get(k, 0)} of {total[k]}" for k in total) + ".")
    outside = [f"{s} {paper.LABELS[a]} {name}" for s in paper.SCENARIOS
               for a in paper.ALGORITHMS
               for name, t in (("PL", paper.TABLE6_PL), ("ET", paper.TABLE6_ET))
               if not min(t[s][a]["best"], t[s][a]["worst"]) <= t[s][a]["mean"]
               <= max(t[s][a]["best"], t[s][a]["worst"])]
    out.append("Table 6 means outside [best, worst]: " + (", ".join(outside) or "none") + ".")
    below = [f"{s} {paper.LABELS[a]} {stat} {paper.TABLE6_PL[s][a][stat]} < "
             f"{paper.STRAIGHT_LINE_KM[s]:.3f}"
             for s in paper.SCENARIOS for a in paper.ALGORITHMS for stat in ("best", "mean")
             if paper.TABLE6_PL[s][a][stat] < paper.STRAIGHT_LINE_KM[s]]
    out.append("Table 6 path lengths below the straight-line lower bound (km): "
               + (", ".join(below) or "none") + ".")
    contra = [f"C({paper.LABELS[a]}, {paper.LABELS[b]}) mean {c['mean']} while HV best of "
              f"{paper.LABELS[a]} {paper.TABLE4_HV[a]['best']} < HV worst of {paper.LABELS[b]} "
              f"{paper.TABLE4_HV[b]['worst']}"
              for (a, b), c in paper.TABLE5_C.items()
              if c["mean"] >= 0.95 and paper.TABLE4_HV[a]["best"] < paper.TABLE4_HV[b]["worst"]]
    out.append("Tables 4 and 5 against Pareto compliance (A covering almost all of B needs "
               "HV(A) >= HV(B)): " + ("; ".join(contra) or "no contradiction") + ".")
    return out
