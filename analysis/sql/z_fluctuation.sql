-- Vertical fluctuation of the planned path, to check the paper's remark that MOPSO's path
-- "has many fluctuations along the Z-axis": the summed |dz| between consecutive waypoints
-- (km; the start is left out), averaged over the runs.
WITH dz AS (
    SELECT scenario, algorithm, run,
           abs(z_km - lag(z_km) OVER (PARTITION BY scenario, algorithm, run ORDER BY step)) AS d
    FROM steps
),
per_run AS (
    SELECT scenario, algorithm, run, coalesce(sum(d), 0) AS z_travel_km
    FROM dz
    GROUP BY scenario, algorithm, run
)
SELECT scenario, algorithm, count(*) AS n, avg(z_travel_km) AS z_travel_km
FROM per_run JOIN algorithms USING (algorithm)
GROUP BY scenario, algorithm, position
ORDER BY scenario, position;
