"""A suite's files: one scenario TOML per instance, the README table, the solvability record.

Everything is rendered to text first (pure functions of the suite's entries) and then written
as a whole folder: into a temporary sibling, renamed into place, so a suite folder is never
half-written (docs/suite.md section 5).  The text is byte-stable: numbers are written with
Python's shortest round-trip ``repr``, so a file parses back to exactly the floats the
generator measured.
"""

from __future__ import annotations

import csv
import hashlib
import io
import math
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

from configmodel import ConfigError
from configmodel.readfile import read_text
from planner.difficulty import CORRIDOR_KM, Features
from planner.suite import Entry, SuiteSpec
from planner.world import SCENARIO_DIR

CHECK_FILE = "solvability.csv"  # written by benchmarks/check_suite.py, kept by `generate`
MAX_CHECK_BYTES = 16 * 2**20  # a row per instance, about 150 bytes each
CHECK_FIELDS = ("id", "sha256", "budget", "fallback", "algorithm", "reached_goal",
                "collisions_flown", "flown_min_clearance_km", "solvable")

# (column header, feature, format) of the README table and `scenarios list`
COLUMNS = (
    ("m", "n_obstacles", "d"),
    ("line km", "line_km", ".2f"),
    ("hits", "line_hits", "d"),
    ("blocked", "blocked_share", ".3f"),
    ("corridor", "corridor_share", ".3f"),
    ("load", "corridor_load", ".2f"),
    ("first block", "first_block_frac", ".3f"),
    ("min clr km", "min_clearance_km", ".3f"),
    ("v/v_c mean", "speed_ratio_mean", ".3f"),
    ("v/v_c max", "speed_ratio_max", ".3f"),
    ("a max m/s2", "accel_max_mps2", ".4f"),
)


def fmt(value: float | int, spec: str) -> str:
    if isinstance(value, float) and math.isnan(value):
        return "-"
    return format(value, spec)


def _num(x: float) -> str:
    return repr(float(x))


def _vec(v: list[float]) -> str:
    return "[" + ", ".join(_num(x) for x in v) + "]"


def _rows(name: str, rows: list[list[float]], note: str) -> list[str]:
    return [f"# {note}", f"{name} = ["] + [f"    {_vec(r)}," for r in rows] + ["]"]


def render_scenario(entry: Entry, spec: SuiteSpec, seed: int, candidates: int) -> str:
    """The scenario file of one suite instance: a comment header (tier, provenance, features)
    and a document that ``planner.world.load_scenario`` reads back to the measured instance."""
    doc = entry.candidate.document
    f = entry.candidate.features
    world, obs = doc["world"], doc["obstacles"]
    tier = next(t for t in spec.tiers if t.name == entry.tier)
    lines = [
        f"# {entry.id}: generated instance {entry.rank} of tier {entry.tier} of the suite "
        f"{spec.name} (docs/suite.md).",
        f"# Written by `python -m pipeline scenarios generate` (planner/generator.py): seed "
        f"{seed}, candidate {entry.candidate.index} of {candidates}.",
        "# Do not edit: the suite is regenerated bit for bit from the generator.",
        f"# Tier rule ({entry.tier}): {tier.rule()}.",
        f"# Features of the straight start-goal line flown at {world['cruise_speed_mps']} m/s "
        f"(planner/difficulty.py, corridor {CORRIDOR_KM} km):",
    ]
    width = max(len(k) for k in f.as_dict())
    lines += [f"#   {k:<{width}}  {_feature_text(v)}" for k, v in f.as_dict().items()]
    lines += [
        f'id = "{entry.id}"',
        f"start_km = {_vec(doc['start_km'])}",
        f"goal_km = {_vec(doc['goal_km'])}",
        "",
        "[world]",
        "# Geometry only: the protocol (constraint, penalty, TOPSIS normalisation, fallback, first",
        "# heading) comes from the study config.",
    ]
    for key, value in world.items():
        text = f'"{value}"' if isinstance(value, str) else (
            _vec(value) if isinstance(value, list) else
            str(value) if isinstance(value, int) else _num(value))
        lines.append(f"{key} = {text}")
    lines += ["", "[obstacles]"]
    lines += _rows("center_km", obs["center_km"], "centre at t = 0, km")
    lines += _rows("speed", obs["speed"], f"velocity at t = 0, {world['velocity_unit']}")
    lines += _rows("accel", obs["accel"], f"constant acceleration, {world['velocity_unit']} "
                   "per second")
    lines += ["# radius, km", f"radius_km = {_vec(obs['radius_km'])}"]
    return "\n".join(lines) + "\n"


def _feature_text(v: float | int) -> str:
    if isinstance(v, int):
        return str(v)
    return "nan" if math.isnan(v) else f"{v:.6g}"


def sha256(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@dataclass(frozen=True)
class CheckRow:
    """One instance's solvability record (benchmarks/check_suite.py)."""

    id: str
    sha256: str  # of the scenario file checked: a regenerated, changed file is unchecked
    budget: str  # "N x T"
    fallback: str
    algorithm: str
    reached_goal: bool
    collisions_flown: int
    flown_min_clearance_km: float
    solvable: bool


def read_checks(path: Path) -> dict[str, CheckRow]:
    """The solvability record at ``path`` ({} if there is none); a file that is not one (a
    FIFO, a runaway size, other columns) is one ConfigError line naming it."""
    if not path.exists():
        return {}
    text = read_text(path, "solvability record", MAX_CHECK_BYTES)
    try:
        return {r["id"]: CheckRow(r["id"], r["sha256"], r["budget"], r["fallback"],
                                  r["algorithm"], r["reached_goal"] == "yes",
                                  int(r["collisions_flown"]), float(r["flown_min_clearance_km"]),
                                  r["solvable"] == "yes")
                for r in csv.DictReader(io.StringIO(text, newline=""))}
    except (KeyError, TypeError, ValueError, csv.Error) as e:
        raise ConfigError(f"{path}: not a solvability record with the columns "
                          f"{','.join(CHECK_FIELDS)} ({type(e).__name__}: {e})") from None


def render_checks(rows: dict[str, CheckRow]) -> str:
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(CHECK_FIELDS)
    for r in sorted(rows.values(), key=lambda r: r.id):
        w.writerow([r.id, r.sha256, r.budget, r.fallback, r.algorithm,
                    "yes" if r.reached_goal else "no", r.collisions_flown,
                    f"{r.flown_min_clearance_km:.4f}", "yes" if r.solvable else "no"])
    return out.getvalue()


def _check_cell(entry_id: str, digest: str, checks: dict[str, CheckRow]) -> str:
    r = checks.get(entry_id)
    if r is None or r.sha256 != digest:
        return "not checked"
    verdict = "yes" if r.solvable else "NO"
    return f"{verdict} ({r.algorithm}, clearance {r.flown_min_clearance_km:.3f} km)"


def _check_header(checks: dict[str, CheckRow]) -> str:
    budgets = sorted({(r.budget, r.fallback) for r in checks.values()})
    if len(budgets) == 1:
        return f"solvable ({budgets[0][0]}, {budgets[0][1]} fallback)"
    return "solvable (100 x 200, wait fallback)"


def render_readme(entries: list[Entry], texts: dict[str, str], spec: SuiteSpec, seed: int,
                  candidates: int, accepted: int, checks: dict[str, CheckRow]) -> str:
    """The suite's README: what it is, the tier rule, how to regenerate, one row per instance."""
    default = seed == spec.seed and candidates == spec.candidates
    regen = f"python -m pipeline scenarios generate --suite {spec.name}" + (
        "" if default else f" --seed {seed} --candidates {candidates} --out DIR")
    tiers = {t.name: sum(e.tier == t.name for e in entries) for t in spec.tiers}
    lines = [
        f"# Suite `{spec.name}`: generated dynamic 3-D instances in three tiers",
        "",
        f"{len(entries)} scenario files, {', '.join(f'{n} {t}' for t, n in tiers.items())}, "
        f"selected from {candidates} candidates of generator seed {seed} ({accepted} accepted). "
        "Each file is an ordinary scenario (`python -m pipeline scenarios show ID`); a study "
        f"config names the whole suite as `scenarios = [\"{spec.name}/*\"]` or one tier as "
        f"`[\"{spec.name}/easy\"]`. The generator, the features and the selection are described "
        "in [docs/suite.md](../../docs/suite.md).",
        "",
        "Do not edit these files by hand. Regenerate them, bit for bit, with",
        "",
        f"    {regen}",
        "",
        "## Tier rule",
        "",
        "Features of the straight start-goal line flown at the cruise speed (20 m/s) against the "
        "true motion of the spheres; `hits` counts the spheres it meets (swept closest approach "
        "below R + margin), `blocked` is the share of its flight time spent inside an inflated "
        "sphere. Within a tier the candidates are ordered by (blocked, load, candidate index) "
        f"and {spec.per_tier} are taken at evenly spaced positions of that order, both ends "
        "included.",
        "",
        "| tier | rule | instances |",
        "| --- | --- | --- |",
    ]
    lines += [f"| {t.name} | {t.rule()} | {tiers[t.name]} |" for t in spec.tiers]
    if spec.excluded:
        lines += ["", "Candidates excluded after failing the solvability check (each position "
                  "took the next candidate of its tier): "
                  + ", ".join(str(i) for i in spec.excluded) + "."]
    lines += [
        "",
        "## Instances",
        "",
        f"Columns: m spheres; line length; hits; blocked share; corridor share (some sphere's "
        f"surface within {CORRIDOR_KM} km of the drone); load (mean number of such spheres); "
        "first block (time of the first entry over the straight-line time T); the line's "
        "minimum clearance (negative: depth inside); obstacle speed over the cruise speed, mean "
        "and max over spheres (largest speed during [0, T]); largest acceleration. The last "
        "column is written by `benchmarks/check_suite.py`: one planning run per instance at a "
        "high budget, flown; yes means it reached the goal with no flown collision.",
        "",
        "| id | tier | candidate | " + " | ".join(c[0] for c in COLUMNS)
        + f" | {_check_header(checks)} |",
        "| --- | --- | --- | " + " | ".join("---" for _ in COLUMNS) + " | --- |",
    ]
    for e in entries:
        f = e.candidate.features.as_dict()
        cells = [fmt(f[key], spec_) for _, key, spec_ in COLUMNS]
        lines.append(f"| {e.id} | {e.tier} | {e.candidate.index} | " + " | ".join(cells)
                     + f" | {_check_cell(e.id, sha256(texts[e.id]), checks)} |")
    lines += ["", "## Ranges per tier", "",
              "| tier | " + " | ".join(c[0] for c in COLUMNS) + " |",
              "| --- | " + " | ".join("---" for _ in COLUMNS) + " |"]
    for t in spec.tiers:
        fs = [e.candidate.features for e in entries if e.tier == t.name]
        lines.append(f"| {t.name} | " + " | ".join(_range_cell(fs, key, spec_)
                                                  for _, key, spec_ in COLUMNS) + " |")
    return "\n".join(lines) + "\n"


def _range_cell(fs: list[Features], key: str, spec: str) -> str:
    vals = [getattr(f, key) for f in fs if not (isinstance(getattr(f, key), float)
                                                and math.isnan(getattr(f, key)))]
    if not vals:
        return "-"
    return f"{fmt(min(vals), spec)} to {fmt(max(vals), spec)}"


def suite_dir(name: str) -> Path:
    return SCENARIO_DIR / name


def render_suite(entries: list[Entry], spec: SuiteSpec, seed: int, candidates: int,
                 accepted: int, checks: dict[str, CheckRow]) -> dict[str, str]:
    """Every file of a suite folder, name -> text.  Of ``checks`` (a solvability record) only
    the rows of files that are unchanged (same id, same digest) are kept."""
    texts = {e.id: render_scenario(e, spec, seed, candidates) for e in entries}
    checks = {k: r for k, r in checks.items() if k in texts and r.sha256 == sha256(texts[k])}
    files = {f"{sid}.toml": text for sid, text in texts.items()}
    files["README.md"] = render_readme(entries, texts, spec, seed, candidates, accepted, checks)
    if checks:
        files[CHECK_FILE] = render_checks(checks)
    return files


def write_folder(out: Path, files: dict[str, str], suite: str) -> None:
    """Replace ``out`` by a folder holding exactly ``files``: written into a temporary sibling
    and renamed into place, so ``out`` is either the old suite or the new one, never a mix.
    A folder that holds anything but the files of ``suite`` is refused (it is not that suite:
    ``<suite>-*.toml``, README.md, the solvability record)."""
    out = Path(out)
    if out.exists():
        if not out.is_dir():
            raise ConfigError(f"{out}: exists and is not a folder")
        foreign = sorted(p.name for p in out.iterdir() if p.is_dir() or not (
            p.name in ("README.md", CHECK_FILE) or p.name.endswith(".toml")
            and p.name.startswith(f"{suite}-")))
        if foreign:
            raise ConfigError(f"{out}: holds {foreign[0]!r}, not a suite folder; choose another "
                              "--out")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.parent / f".{out.name}.tmp-{os.getpid()}"
    old = out.parent / f".{out.name}.old-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    for name, text in sorted(files.items()):
        with (tmp / name).open("w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
    if out.exists():
        os.replace(out, old)
    os.replace(tmp, out)
    shutil.rmtree(old, ignore_errors=True)
