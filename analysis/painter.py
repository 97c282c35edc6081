"""Drawing figure jobs: here, or in worker processes while the caller goes on."""

from __future__ import annotations

import io
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

from analysis.plotting import plt


@dataclass(frozen=True)
class FigureFile:
    path: Path
    caption: str


@dataclass(frozen=True, eq=False)
class Job:
    """One figure to draw: `plot(*args)` writes the file and returns its path. Plain data, so a
    job can be drawn in another process."""

    plot: Callable[..., Path]
    args: tuple
    caption: str

    def draw(self) -> FigureFile:
        return FigureFile(self.plot(*self.args), self.caption)


def _draw(job: Job) -> tuple[FigureFile, float]:
    """The drawn file and the CPU seconds it took (for the benchmarks' per-figure costs)."""
    start = time.process_time()
    drawn = job.draw()
    return drawn, time.process_time() - start


def _warm() -> None:
    """Load what the first figure of a fresh process would: matplotlib, its fonts."""
    fig = plt.figure(figsize=(1, 1))
    fig.text(0.5, 0.5, "x")
    fig.savefig(io.BytesIO(), format="png")
    plt.close(fig)


class Painter:
    """Draws figure jobs: here, or with workers > 1 in that many fresh ("spawn") processes.

    matplotlib draws on one core and the figures are independent, so the workers draw while
    the caller goes on; they start (and import matplotlib) when the Painter is made, ahead of
    the jobs. The files are the same either way.
    """

    def __init__(self, workers: int = 1) -> None:
        self._pool = None
        self.cpu: dict[str, float] = {}  # CPU seconds per drawn file name, in any process
        if workers > 1:
            self._pool = ProcessPoolExecutor(workers, mp_context=get_context("spawn"))
            for _ in range(workers):
                self._pool.submit(_warm)

    def start(self, jobs: Sequence[Job]) -> Callable[[], list[FigureFile]]:
        """Start drawing; the returned function waits for the files, in the jobs' order."""
        if self._pool is None:
            return lambda: self._booked(_draw(j) for j in jobs)
        futures = [self._pool.submit(_draw, j) for j in jobs]
        return lambda: self._booked(f.result() for f in futures)

    def _booked(self, drawn) -> list[FigureFile]:
        files = []
        for f, cpu in drawn:
            self.cpu[f.path.name] = cpu
            files.append(f)
        return files

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)

    def __enter__(self) -> Painter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
