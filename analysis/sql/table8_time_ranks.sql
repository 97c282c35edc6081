-- Table 8: mean elapsed time per scenario x algorithm (the Friedman scores; ET =
-- mission_time_wall_s, the paper's "path travel time") with the within-scenario average rank,
-- and beside it the deterministic simulated flight time with its own rank (no wall clock).
WITH scores AS (
    SELECT scenario, algorithm, count(*) AS n, avg(mission_time_wall_s) AS score,
           avg(flight_time_s) AS flight_score
    FROM missions
    GROUP BY scenario, algorithm
),
cells AS (
    SELECT
        scenario,
        algorithm,
        n,
        score,
        rank() OVER (PARTITION BY scenario ORDER BY score)
            + (count(*) OVER (PARTITION BY scenario, score) - 1) / 2.0 AS rank,
        flight_score,
        rank() OVER (PARTITION BY scenario ORDER BY flight_score)
            + (count(*) OVER (PARTITION BY scenario, flight_score) - 1) / 2.0 AS flight_rank
    FROM scores
)
SELECT cells.*
FROM cells
LEFT JOIN algorithms USING (algorithm)
ORDER BY scenario, position NULLS LAST, algorithm;
