"""pipeline.atomic: the one text writer and folder swap of report, compare, bundle, index and
sweep leave the old version or the new one, and their temp names are the store's."""

from __future__ import annotations

import os

import pytest

from pipeline import atomic, store


def test_a_text_is_written_whole_and_leaves_no_temp_file(tmp_path):
    path = tmp_path / "README.md"
    path.write_text("old\n")
    atomic.write_text_atomic(path, "new é\n")
    assert path.read_bytes() == "new é\n".encode()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["README.md"]


def test_a_failed_write_keeps_the_old_text(tmp_path, monkeypatch):
    path = tmp_path / "README.md"
    path.write_text("old\n")

    def full_disk(*args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", full_disk)
    with pytest.raises(OSError):
        atomic.write_text_atomic(path, "new\n")
    assert path.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["README.md"]


def test_a_folder_is_swapped_in_whole(tmp_path):
    dest = tmp_path / "report"
    dest.mkdir()
    (dest / "stale.md").write_text("old")
    new = atomic.new_sibling(dest)
    assert new.parent == dest.parent and new.name.startswith(".report")
    assert store.tmp_owner(new) == os.getpid()  # a dead writer's leftover is swept as such
    assert list(new.iterdir()) == []
    (new / "report.md").write_text("new")
    atomic.swap_folder(new, dest)
    assert [p.name for p in dest.iterdir()] == ["report.md"]
    assert not new.exists()
    again = atomic.new_sibling(dest)  # a leftover under this pid's name is emptied first
    (again / "x").write_text("x")
    assert list(atomic.new_sibling(dest).iterdir()) == []
