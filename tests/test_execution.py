"""The execution summary (analysis.execution) against brute force."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from analysis.execution import peak_concurrency, summarize


def _brute(start, end) -> int:
    """Intervals [start, end) open at each start instant: the peak is at some start."""
    return max((int(((start <= t) & (t < end)).sum()) for t in start), default=0)


@given(st.lists(st.tuples(st.integers(0, 50), st.integers(1, 20)), max_size=40))
def test_peak_concurrency_matches_brute_force(spans):
    start = np.array([s for s, _ in spans], dtype=float)
    end = np.array([s + d for s, d in spans], dtype=float)
    assert peak_concurrency(start, end) == _brute(start, end)


def test_summary_of_two_workers_half_busy():
    # worker A runs 0-10 and 10-20, worker B 0-10 on another node: 30 of 40 worker-seconds
    p = {"node": np.array(["a", "a", "b"]), "worker_pid": np.array([1, 1, 2]),
         "start_wall_s": np.array([100.0, 110.0, 100.0]),
         "end_wall_s": np.array([110.0, 120.0, 110.0]), "attempt": np.array([0, 1, 0]),
         "plan_wall_s": np.array([1.0, 1, 1]), "fly_wall_s": np.array([8.0, 8, 8]),
         "write_wall_s": np.array([1.0, 1, 1]), "executor": np.array(["x"] * 3)}
    ex = summarize(p)
    assert (ex.concurrency, ex.span_s, ex.busy_s, ex.retried) == (2, 20.0, 30.0, 1)
    assert ex.utilisation == 0.75 and ex.nodes == {"a": 2, "b": 1}
    assert ex.lanes == [("a", 1), ("b", 2)]
