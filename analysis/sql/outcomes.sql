-- What every mission came to, per scenario x algorithm: successes (reached the goal, no flown
-- collision), collisions (status 'collision': the planned path or the flight entered a
-- sphere, radius R, no margin), planned collisions alone, steps with no feasible member, and
-- the steps a fallback (wait or re-solve) made feasible.
SELECT
    scenario,
    algorithm,
    count(*) AS missions,
    count(*) FILTER (success) AS successes,
    count(*) FILTER (status = 'collision') AS collisions,
    count(*) FILTER (planned_min_clearance_km < 0) AS planned_collisions,
    sum(infeasible_steps) AS infeasible_steps,
    sum(fallback_steps) AS fallback_steps
FROM missions JOIN algorithms USING (algorithm)
GROUP BY scenario, algorithm, position
ORDER BY scenario, position;
