-- Table 4: hypervolume of the first-step front after pooled min-max normalisation with the
-- ideal and nadir of the scenario's reference front (docs/analysis.md 1.2). Reference point
-- (1.1, 1.1) is the documented default (maximum 1.21); (1, 1) is the paper's [0, 1] scale.
-- IGD+ (normalised, against the reference front; lower is better, inf for an empty front).
-- Higher HV is better: best = max, worst = min.
SELECT
    scenario,
    algorithm,
    count(*) AS n,
    max(hv_ref_1_1) AS best,
    avg(hv_ref_1_1) AS mean,
    min(hv_ref_1_1) AS worst,
    stddev_samp(hv_ref_1_1) AS std,
    max(hv_ref_1_0) AS best_ref_1_0,
    avg(hv_ref_1_0) AS mean_ref_1_0,
    min(hv_ref_1_0) AS worst_ref_1_0,
    stddev_samp(hv_ref_1_0) AS std_ref_1_0,
    avg(igd_plus) AS igd_plus_mean,
    count_if(front_size = 0) AS empty_fronts
FROM metrics JOIN algorithms USING (algorithm)
GROUP BY scenario, algorithm, position
ORDER BY scenario, position;
