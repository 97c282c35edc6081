-- Table 5: C(A, B), the share of B's first-step front weakly dominated by A's
-- (docs/analysis.md 1.3), runs paired by run index. A is `algorithm`, B is `versus`.
-- C is NULL when B's front is empty; n_valid counts the runs where it is defined.
-- As the paper prints it, best = max and worst = min, whichever side that favours.
SELECT
    scenario,
    coverage.algorithm AS a,
    versus AS b,
    count(*) AS n,
    count(c) AS n_valid,
    max(c) AS best,
    avg(c) AS mean,
    min(c) AS worst,
    stddev_samp(c) AS std
FROM coverage
JOIN algorithms AS pa ON pa.algorithm = coverage.algorithm
JOIN algorithms AS pb ON pb.algorithm = coverage.versus
GROUP BY scenario, coverage.algorithm, versus, pa.position, pb.position
ORDER BY scenario, pa.position, pb.position;
