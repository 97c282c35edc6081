-- Table 10: |R_i - R_j| of the elapsed-time (ET) rank sums for every pair of algorithms, the paper's
-- rows i before columns j. Rank sums run over the complete scenarios only (every algorithm
-- of the study present with a finite mean), the blocks the Friedman test uses; the report adds
-- the LSD, Nemenyi and Conover decisions from analysis.stats.
WITH scores AS (
    SELECT scenario, algorithm, avg(mission_time_wall_s) AS score
    FROM missions
    GROUP BY scenario, algorithm
),
complete AS (
    SELECT scenario
    FROM scores
    GROUP BY scenario
    HAVING count(*) FILTER (WHERE score IS NOT NULL AND NOT isnan(score))
        = (SELECT count(DISTINCT algorithm) FROM missions)
),
ranked AS (
    SELECT
        algorithm,
        rank() OVER (PARTITION BY scenario ORDER BY score)
            + (count(*) OVER (PARTITION BY scenario, score) - 1) / 2.0 AS rank
    FROM scores
    WHERE scenario IN (SELECT scenario FROM complete)
),
sums AS (
    SELECT algorithm, count(*) AS blocks, sum(rank) AS rank_sum
    FROM ranked
    GROUP BY algorithm
),
ordered AS (
    SELECT sums.*, coalesce(position, 99) AS pos
    FROM sums
    LEFT JOIN algorithms USING (algorithm)
)
SELECT
    i.algorithm AS algorithm_i,
    j.algorithm AS algorithm_j,
    i.blocks AS blocks,
    i.rank_sum AS rank_sum_i,
    j.rank_sum AS rank_sum_j,
    abs(i.rank_sum - j.rank_sum) AS difference
FROM ordered AS i
JOIN ordered AS j ON (i.pos, i.algorithm) < (j.pos, j.algorithm)
ORDER BY i.pos, i.algorithm, j.pos, j.algorithm;
