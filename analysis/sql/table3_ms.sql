-- Table 3: maximum spread of the first-step front, per scenario x algorithm over the runs.
-- MS is MS_D, the bounding-box diagonal of the preprocessed front (docs/analysis.md 1.1);
-- MS_Z (Zitzler's printed M3*) and MS_N (normalised by the pooled reference) are beside it.
-- Higher is better, so best = max and worst = min. std is the sample SD (NULL for one run).
SELECT
    scenario,
    algorithm,
    count(*) AS n,
    max(ms_diagonal) AS best,
    avg(ms_diagonal) AS mean,
    min(ms_diagonal) AS worst,
    stddev_samp(ms_diagonal) AS std,
    avg(ms_zitzler) AS zitzler_mean,
    avg(ms_normalized) AS normalized_mean,
    avg(front_size) AS front_size_mean,
    count_if(front_size = 0) AS empty_fronts
FROM metrics JOIN algorithms USING (algorithm)
GROUP BY scenario, algorithm, position
ORDER BY scenario, position;
