-- Tables 7-10: the Friedman scores, each criterion's mean over the runs per scenario x
-- algorithm: path length (Table 7), elapsed time ET = mission_time_wall_s (Table 8, the
-- paper's "path travel time") and the deterministic simulated flight time (no wall clock).
-- Lower is better. The ranks, rank sums and pairwise differences of Tables 7-10 are computed
-- from these means in one place, analysis.stats.
SELECT
    scenario,
    algorithm,
    count(*) AS n,
    avg(path_length_km) AS path_length,
    avg(mission_time_wall_s) AS elapsed_time,
    avg(flight_time_s) AS flight_time
FROM missions JOIN algorithms USING (algorithm)
GROUP BY scenario, algorithm, position
ORDER BY scenario, position;
