"""Drawing figure jobs: here, or in worker processes while the caller goes on; a figure an
earlier report drew from the same inputs with the same code is copied rather than drawn again.

A job's key (:func:`job_key`) is the SHA-256 of what decides the file's bytes: the source of
every module of `analysis` (the drawing code and what it imports: labels, colours), the
versions of matplotlib and Pillow, and the job's arguments as pickled (its output path by file
name only, since each build writes into a new folder). The
keys of a report's figures are kept beside them (KEYS); the next report of the same study
reads them and copies every figure whose key it would draw again, so a report rebuilt over an
unchanged store draws nothing.
"""

from __future__ import annotations

import hashlib
import io
import pickle
import shutil
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from functools import cache
from importlib.metadata import version
from multiprocessing import get_all_start_methods, get_context
from pathlib import Path

from analysis.plotting import plt
from configmodel import ConfigError
from configmodel.readfile import load_json

KEYS = "figure-keys.json"  # in the report folder: {figure file name: job_key}
KEYS_LIMIT = 2**20  # bytes; a study's few dozen figures need a few kB
# How the workers start: forked where the platform can, so a worker has the caller's modules
# (matplotlib, numpy) already imported; a "spawn" worker imports the command's whole module
# tree again first, 2-3 s of CPU each, a third of what the paper study's figures cost. A worker
# only draws (numpy and matplotlib on the job's plain arrays), never touches the caller's
# DuckDB or Arrow state, and leaves by os._exit, so the caller's threads do not matter to it.
START = "fork" if "fork" in get_all_start_methods() else "spawn"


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

    @property
    def path(self) -> Path:
        """The file the job writes: its one Path argument."""
        return next(a for a in self.args if isinstance(a, Path))


@cache
def _code_digest() -> str:
    """SHA-256 of every analysis module's source and of the drawing libraries' versions."""
    h = hashlib.sha256(f"matplotlib {version('matplotlib')} pillow {version('pillow')}".encode())
    here = Path(__file__).resolve().parent
    for path in sorted(here.rglob("*.py")):
        h.update(path.relative_to(here).as_posix().encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def job_key(job: Job) -> str:
    """SHA-256 of the drawing code, the libraries' versions and the job's inputs."""
    h = hashlib.sha256(_code_digest().encode())
    h.update(f"{job.plot.__module__}.{job.plot.__qualname__}".encode())
    args = tuple(a.name if isinstance(a, Path) else a for a in job.args)
    h.update(pickle.dumps((args, job.caption), protocol=5))
    return h.hexdigest()


def earlier_keys(report: Path) -> dict[str, str]:
    """The keys an earlier report in the folder ``report`` recorded (none if unreadable)."""
    try:  # the project's bounded reader: a FIFO or a runaway file there is no key either
        keys = load_json(Path(report) / KEYS, "figure keys", KEYS_LIMIT)
    except ConfigError:
        return {}
    return keys if isinstance(keys, dict) else {}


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
    """Draws figure jobs: here, or with workers > 1 in that many worker processes.

    matplotlib draws on one core and the figures are independent, so the workers draw while
    the caller goes on; with ``warm`` they start (and import matplotlib) when the Painter is
    made, ahead of the jobs, otherwise only once a job has to be drawn (a report rebuilt over
    an unchanged store copies every figure and needs none). The files are the same either way.
    """

    def __init__(self, workers: int = 1, warm: bool = True) -> None:
        self._pool = None
        self._workers = workers
        self.cpu: dict[str, float] = {}  # CPU seconds per drawn file name, in any process
        self.keys: dict[str, str] = {}  # job_key per file name, of every job started
        self.reused: list[str] = []  # the file names copied from an earlier report
        if workers > 1 and warm:
            for _ in range(workers):
                self._workers_pool().submit(_warm)

    def _workers_pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(self._workers, mp_context=get_context(START))
        return self._pool

    def start(self, jobs: Sequence[Job], earlier: Path | None = None,
              ) -> Callable[[], list[FigureFile]]:
        """Start drawing; the returned function waits for the files, in the jobs' order.
        ``earlier``: the folder of an earlier report of the same study, whose figures are
        copied where their keys match (module docstring)."""
        known = earlier_keys(earlier) if earlier is not None else {}
        copied: dict[int, FigureFile] = {}
        todo = []
        for i, job in enumerate(jobs):
            key = self.keys[job.path.name] = job_key(job)
            old = earlier / "figures" / job.path.name if earlier is not None else None
            if known.get(job.path.name) == key and old.is_file() and not old.is_symlink():
                job.path.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(old, job.path)
                copied[i] = FigureFile(job.path, job.caption)
                self.reused.append(job.path.name)
            else:
                todo.append(job)
        if self._workers <= 1 or not todo:
            return lambda: self._merged(len(jobs), copied, (_draw(j) for j in todo))
        futures = [self._workers_pool().submit(_draw, j) for j in todo]
        return lambda: self._merged(len(jobs), copied, (f.result() for f in futures))

    def _merged(self, n: int, copied: dict[int, FigureFile], drawn) -> list[FigureFile]:
        """The copied and the drawn files in the jobs' order; the drawing's CPU booked."""
        drawn = iter(drawn)
        files = []
        for i in range(n):
            if i in copied:
                files.append(copied[i])
                continue
            f, cpu = next(drawn)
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
