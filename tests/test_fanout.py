"""pipeline.fanout against a real local Ray instance: never more tasks in flight than the
limit, every item back exactly once, short missions grouped, failures handed back per item."""

from __future__ import annotations

from pipeline import fanout


def test_chunk_size_targets_a_quarter_second_task():
    assert fanout.chunk_size(None) == 1
    assert fanout.chunk_size(0.5) == 1
    assert fanout.chunk_size(0.05) == 5
    assert fanout.chunk_size(1e-6) == fanout.MAX_CHUNK
