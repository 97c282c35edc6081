-- Run-level front indicators behind Tables 3 and 4, for the per-scenario Kruskal-Wallis /
-- Mann-Whitney tests: one row per mission.
SELECT
    scenario,
    algorithm,
    run,
    front_size,
    ms_diagonal,
    hv_ref_1_1,
    igd_plus
FROM metrics JOIN algorithms USING (algorithm)
ORDER BY scenario, position, run;
