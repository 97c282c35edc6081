-- Table 5: C(A, B), the share of B's first-step front weakly dominated by A's
-- (docs/analysis.md 1.3), runs paired by run index. A is `algorithm`, B is `versus`.
-- C is NULL when B's front is empty; n_valid counts the runs where it is defined.
-- As the paper prints it, best = max and worst = min, whichever side that favours.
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
ORDER BY scenario,
         (SELECT position FROM algorithms AS o WHERE o.algorithm = coverage.algorithm) NULLS LAST,
         a,
         (SELECT position FROM algorithms AS o WHERE o.algorithm = coverage.versus) NULLS LAST,
         b;
