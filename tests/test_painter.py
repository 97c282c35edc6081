"""The painter's reuse of an earlier report's figures (analysis.painter): a figure is copied
only when its key (drawing code, libraries, inputs) is the one the earlier report recorded."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from analysis.painter import KEYS, Job, Painter, job_key

DRAWN: list[str] = []  # the files write_figure was asked for, in this process


def write_figure(values: np.ndarray, path: Path, title: str) -> Path:
    """A stand-in for a plot: writes its inputs, so a copied file shows what it was drawn from."""
    DRAWN.append(path.name)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"{title}: {values.tolist()}")
    return path


def jobs(folder: Path, second: float = 2.0) -> list[Job]:
    return [Job(write_figure, (np.array([1.0, 2.0]), folder / "figures" / "a.png", "A"), "a"),
            Job(write_figure, (np.array([1.0, second]), folder / "figures" / "b.png", "B"), "b")]


def report(folder: Path, earlier: Path | None, second: float = 2.0) -> Painter:
    painter = Painter(1)
    files = painter.start(jobs(folder, second), earlier)()
    assert [f.path for f in files] == [folder / "figures" / "a.png", folder / "figures" / "b.png"]
    (folder / KEYS).write_text(json.dumps(painter.keys))
    return painter


def test_the_key_ignores_the_output_folder_and_follows_the_inputs(tmp_path):
    a, b = jobs(tmp_path / "one"), jobs(tmp_path / "two")
    assert job_key(a[0]) == job_key(b[0])
    assert job_key(a[0]) != job_key(a[1])
    assert job_key(jobs(tmp_path, second=3.0)[1]) != job_key(a[1])


def test_a_rebuilt_report_copies_the_figures_whose_inputs_are_unchanged(tmp_path):
    DRAWN.clear()
    first = report(tmp_path / "r1", None)
    assert DRAWN == ["a.png", "b.png"] and not first.reused
    DRAWN.clear()
    again = report(tmp_path / "r2", tmp_path / "r1")
    assert DRAWN == [] and again.reused == ["a.png", "b.png"]
    assert (tmp_path / "r2" / "figures" / "b.png").read_text() == "B: [1.0, 2.0]"
    DRAWN.clear()
    changed = report(tmp_path / "r3", tmp_path / "r2", second=5.0)  # b's data changed
    assert DRAWN == ["b.png"] and changed.reused == ["a.png"]
    assert (tmp_path / "r3" / "figures" / "b.png").read_text() == "B: [1.0, 5.0]"


def test_a_missing_or_damaged_earlier_report_draws_everything(tmp_path):
    report(tmp_path / "r1", None)
    (tmp_path / "r1" / "figures" / "a.png").unlink()
    DRAWN.clear()
    report(tmp_path / "r2", tmp_path / "r1")
    assert DRAWN == ["a.png"]
    (tmp_path / "r2" / KEYS).write_text("not json")
    DRAWN.clear()
    report(tmp_path / "r3", tmp_path / "r2")
    assert DRAWN == ["a.png", "b.png"]
