"""pipeline.fanout against a real local Ray instance: never more tasks in flight than the limit,
every item back exactly once, short missions grouped, failures handed back per item."""

from __future__ import annotations

import time

import pytest

from pipeline import fanout


@pytest.fixture(scope="module")
def ray():
    import ray as ray_module

    ray_module.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False,
                    object_store_memory=80 * 2**20)
    try:
        yield ray_module
    finally:
        ray_module.shutdown()


@pytest.fixture(scope="module")
def work(ray):
    """The task: each args is (value, seconds); a negative value stands for a failed mission.
    Defined here, not at module level, so Ray ships it by value (workers cannot import the
    tests)."""

    def _work(batch):
        out = []
        for value, seconds in batch:
            time.sleep(seconds)
            out.append(ValueError(f"mission {value} failed") if value < 0 else
                       {"value": value, "duration": seconds})
        return out

    return ray.remote(num_cpus=1)(_work)


class Counted:
    """The real remote function, with the driver-side count of tasks submitted."""

    def __init__(self, remote):
        self.remote_fn, self.tasks, self.items = remote, 0, 0

    def remote(self, batch):
        self.tasks += 1
        self.items += len(batch)
        return self.remote_fn.remote(batch)


def test_the_limit_of_cpus_times_two_is_read_from_ray(ray):
    assert fanout.in_flight_limit(ray) == 4
    assert fanout.in_flight_limit(ray, per_cpu=1) == 2


def test_never_more_than_the_limit_in_flight_and_every_item_back_once(ray, work):
    remote = Counted(work)
    items = [(i, (i, 0.01)) for i in range(30)]
    seen, most_in_flight, batches = [], 0, 0
    for batch in fanout.stream(ray, remote, items, limit=3):
        # tasks submitted minus tasks finished (one item per task without a duration)
        most_in_flight = max(most_in_flight, remote.tasks - len(seen))
        seen += [item for item, _, _ in batch]
        batches += 1
        assert all(error is None and value["value"] == item for item, value, error in batch)
    assert sorted(seen) == list(range(30)) and remote.tasks == 30
    assert most_in_flight <= 3
    assert batches <= 30


def test_short_missions_are_grouped_once_their_duration_is_known(ray, work):
    remote = Counted(work)
    items = [(i, (i, 0.002)) for i in range(200)]
    got = [item for batch in fanout.stream(ray, remote, items, limit=2,
                                           duration=lambda v: v["duration"])
           for item, _, _ in batch]
    assert sorted(got) == list(range(200)) and remote.items == 200
    # 2 ms missions against a 0.25 s target: after the first tasks, chunks of MAX_CHUNK (64)
    assert remote.tasks < 20, remote.tasks


def test_a_failed_mission_comes_back_as_its_error_and_the_rest_go_on(ray, work):
    remote = Counted(work)
    items = [(i, (-i if i == 3 else i, 0.0)) for i in range(8)]
    out = {item: (value, error) for batch in fanout.stream(ray, remote, items, limit=2)
           for item, value, error in batch}
    assert sorted(out) == list(range(8))
    assert isinstance(out[3][1], ValueError) and out[3][0] is None
    assert all(out[i][1] is None for i in range(8) if i != 3)
