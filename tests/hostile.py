"""Helpers of the hostile-use tests (tests/test_hostile_*.py, issue 10): a tiny study, the
command line in a subprocess, and the one-line check every refusal must pass."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

from pipeline import store
from pipeline.config import config_from_dict
from pipeline.environment import child_env

ROOT = Path(__file__).resolve().parent.parent
TINY = ROOT / "tests" / "data" / "tiny.toml"
ENV = child_env()  # the environment of every subprocess of the tests


def tiny(**change) -> dict:
    """tests/data/tiny.toml as a dict, three runs, with ``change`` applied."""
    data = tomllib.loads(TINY.read_text())
    return {**data, "runs": 3, **change}


def config(where: str = "tiny.toml", **change):
    return config_from_dict(tiny(**change), where)


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and value != value:
        return "nan"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(value)


def write_config(path: Path, data: dict) -> Path:
    """``data`` as a TOML file (top-level values, then one level of tables and sub-tables)."""
    lines = [f"{k} = {_toml(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if isinstance(v, dict):
            lines.append(f"[{k}]")
            lines += [f"{kk} = {_toml(vv)}" for kk, vv in v.items() if not isinstance(vv, dict)]
            for kk, vv in v.items():
                if isinstance(vv, dict):
                    lines.append(f"[{k}.{kk}]")
                    lines += [f"{a} = {_toml(b)}" for a, b in vv.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


def cli(*argv, cwd=ROOT, env=None, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pipeline", *map(str, argv)], cwd=cwd,
                          capture_output=True, text=True, env=env or ENV, **kw)


def one_line(r: subprocess.CompletedProcess, needle: str, code: int = 2) -> str:
    """The refusal is exactly one line on stderr, containing ``needle``, with exit ``code``."""
    assert "Traceback" not in r.stderr, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == code, (r.returncode, r.stderr)
    assert len(lines) == 1, r.stderr
    assert needle in lines[0], lines[0]
    return lines[0]


def last_line(r: subprocess.CompletedProcess, needle: str, code: int) -> str:
    """A run that started: its progress lines, then one line that says how it ended."""
    assert "Traceback" not in r.stderr, r.stderr
    assert r.returncode == code, (r.returncode, r.stderr)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert needle in lines[-1], lines[-1]
    assert sum(ln.startswith(("error:", "interrupted")) for ln in lines) <= 1, r.stderr
    return lines[-1]


def snapshot(root: Path) -> dict[str, bytes]:
    """Every file of a study's tables, by relative path (to prove nothing moved)."""
    root = Path(root)
    return {p.relative_to(root).as_posix(): p.read_bytes()
            for p in sorted((root / "tables").rglob("*")) if p.is_file()}


def content(root: Path) -> str:
    return json.loads((Path(root) / "manifest.json").read_text())["content_sha256"]


def temp_files(root: Path) -> list[Path]:
    return [p for p in Path(root).rglob(f"*{store.TMP_MARK}*")]


MISSION = "tables/{}/scenario=s1/algorithm=momvo/run={:03d}.parquet"
