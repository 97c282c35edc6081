-- Table 6: path length (km, the planned polyline) and elapsed time per scenario x algorithm.
-- ET is mission_time_wall_s = simulated flight time + measured planning time (the paper's ET,
-- where the drone waits for each next waypoint); its two parts are given separately.
-- Lower is better: best = min, worst = max. std is the sample SD. Clearance: distance to the
-- nearest sphere's surface over the mission (negative inside), planned and flown.
SELECT
    scenario,
    algorithm,
    count(*) AS n,
    count_if(reached_goal) AS n_reached_goal,
    count_if(collisions_flown > 0) AS n_collided,
    min(planned_min_clearance_km) AS planned_clearance_min_km,
    min(flown_min_clearance_km) AS flown_clearance_min_km,
    min(straight_line_km) AS straight_line_km,
    min(path_length_km) AS pl_best,
    avg(path_length_km) AS pl_mean,
    max(path_length_km) AS pl_worst,
    stddev_samp(path_length_km) AS pl_std,
    min(mission_time_wall_s) AS et_best,
    avg(mission_time_wall_s) AS et_mean,
    max(mission_time_wall_s) AS et_worst,
    stddev_samp(mission_time_wall_s) AS et_std,
    min(flight_time_s) AS flight_best,
    avg(flight_time_s) AS flight_mean,
    max(flight_time_s) AS flight_worst,
    stddev_samp(flight_time_s) AS flight_std,
    min(planning_wall_s) AS planning_best,
    avg(planning_wall_s) AS planning_mean,
    max(planning_wall_s) AS planning_worst,
    stddev_samp(planning_wall_s) AS planning_std
FROM missions JOIN algorithms USING (algorithm)
GROUP BY scenario, algorithm, position
ORDER BY scenario, position;
