-- Table 7: mean path length per scenario x algorithm (the Friedman scores) and the rank within
-- the scenario, 1 = shortest, ties sharing the average rank (rank() plus half the tied count,
-- which equals scipy's rankdata 'average'). The report re-ranks in Python (analysis.stats)
-- and checks the two agree.
WITH scores AS (
    SELECT scenario, algorithm, count(*) AS n, avg(path_length_km) AS score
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
            + (count(*) OVER (PARTITION BY scenario, score) - 1) / 2.0 AS rank
    FROM scores
)
SELECT cells.*
FROM cells
LEFT JOIN algorithms USING (algorithm)
ORDER BY scenario, position NULLS LAST, algorithm;
