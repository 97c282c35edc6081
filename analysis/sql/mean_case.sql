-- The mean-case run of every scenario x algorithm (Figs. 4-9): the run whose path length is
-- closest to the algorithm's mean path length there; ties go to the lowest run.
WITH m AS (
    SELECT scenario, algorithm, run, path_length_km,
           avg(path_length_km) OVER (PARTITION BY scenario, algorithm) AS mean_km
    FROM missions
)
SELECT scenario, algorithm, run, path_length_km, mean_km
FROM m JOIN algorithms USING (algorithm)
QUALIFY row_number() OVER (PARTITION BY scenario, algorithm
                           ORDER BY abs(path_length_km - mean_km), run) = 1
ORDER BY scenario, position;
