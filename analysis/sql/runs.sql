-- Run-level values behind Tables 6-8: one row per mission, for the per-scenario
-- Kruskal-Wallis / Mann-Whitney tests, the box plots and the mean-case runs.
SELECT
    scenario,
    algorithm,
    run,
    path_length_km,
    flight_time_s,
    planning_wall_s,
    mission_time_wall_s
FROM missions JOIN algorithms USING (algorithm)
ORDER BY scenario, position, run;
