"""Wall and CPU seconds per phase of a build, for the benchmarks (never in a report)."""

from __future__ import annotations

import time


class Stopwatch:
    """`lap(name)` books the time since the previous lap (or the start) under `name`."""

    def __init__(self) -> None:
        self.wall: dict[str, float] = {}
        self.cpu: dict[str, float] = {}
        self.restart()

    def restart(self) -> None:
        """Start the next lap now; what went before it is booked nowhere."""
        self._wall, self._cpu = time.perf_counter(), time.process_time()

    def lap(self, name: str) -> None:
        wall, cpu = time.perf_counter(), time.process_time()
        self.wall[name] = self.wall.get(name, 0.0) + wall - self._wall
        self.cpu[name] = self.cpu.get(name, 0.0) + cpu - self._cpu
        self._wall, self._cpu = wall, cpu
