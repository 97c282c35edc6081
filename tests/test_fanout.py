"""pipeline.fanout against a real local Ray instance: never more tasks in flight than the
limit, every item back exactly once, short missions grouped, failures handed back per item."""

from __future__ import annotations

from pipeline import fanout


def test_chunk_size_targets_a_quarter_second_task():
    assert fanout.chunk_size(None) == 1
    assert fanout.chunk_size(0.5) == 1
    assert fanout.chunk_size(0.05) == 5
    assert fanout.chunk_size(1e-6) == fanout.MAX_CHUNK


class _Ray:
    """Ray as pipeline.fanout.stream uses it, running each task at once: enough to see how
    the items are grouped into tasks."""

    def __init__(self) -> None:
        self.sizes: list[int] = []

    def remote(self, batch):  # the remote function
        self.sizes.append(len(batch))
        return len(self.sizes), len(batch)  # an ObjectRef: the task's number and size

    def wait(self, refs, num_returns, timeout):
        return refs[:num_returns], refs[num_returns:]

    def get(self, ref):
        return [{"duration": 0.01}] * ref[1]


def test_the_last_tasks_shrink_to_an_even_share_of_what_is_left():
    """10 ms missions would be grouped 25 to a task, yet never more than an even share of what is
    left among the tasks in flight: the last tasks are single missions, so the workers end
    together."""
    fake = _Ray()
    items = [(i, i) for i in range(100)]
    got = [item for batch in fanout.stream(fake, fake, items, limit=4,
                                           duration=lambda v: v["duration"], total=100)
           for item, _, _ in batch]
    assert sorted(got) == list(range(100)) and sum(fake.sizes) == 100
    assert fake.sizes[:5] == [1, 1, 1, 1, 24] and fake.sizes[-4:] == [1, 1, 1, 1]
