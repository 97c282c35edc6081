-- Table 5: C(A, B), the share of B's first-step front weakly dominated by A's
-- (specs/analysis.md 1.3), runs paired by run index. A is `algorithm`, B is `versus`.
-- C is NULL when B's front is empty; n_valid counts the runs where it is defined.
-- As the paper prints it, best = max and worst = min, whichever side that favours.
WITH cells AS (
    SELECT
        scenario,
        algorithm AS a,
        versus AS b,
        count(*) AS n,
        count(c) AS n_valid,
        max(c) AS best,
        avg(c) AS mean,
        min(c) AS worst,
        stddev_samp(c) AS std
    FROM coverage
    GROUP BY scenario, algorithm, versus
)
SELECT cells.*
FROM cells
LEFT JOIN algorithms AS oa ON oa.algorithm = cells.a
LEFT JOIN algorithms AS ob ON ob.algorithm = cells.b
ORDER BY scenario, oa.position NULLS LAST, a, ob.position NULLS LAST, b;
