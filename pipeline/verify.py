"""``python -m pipeline verify DIR``: re-check a study from its files alone.

:func:`check_mission` is the one check of a mission's files, shared with ``run``: every file a
readable Parquet file of the declared columns; its content matching the digest the manifest
records and the one it carries; its fingerprint matching the inputs it carries, the other
files' and the one expected; no NaN or infinity where the schema allows none; the planned
clearance recomputed from the steps and the flown clearance from the logged trajectory against
the true obstacle motion (within a bound: :func:`flown_tolerance_km`).  ``run`` redoes a
mission this check calls damaged, so what ``verify`` says ``run`` will redo, ``run`` redoes
(with the manifest's inputs; ``run`` refuses other inputs unless ``--redo``).  :func:`verify`
adds the study-wide checks: every mission of the manifest's config present, nothing under
``tables/`` that is not the study's, and ``content_sha256`` recomputed.
"""

from __future__ import annotations

import hashlib
import json
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa

from configmodel import first_line
from pipeline import schema, store
from pipeline.tasks import RUN_TABLES

# the endings of verify's lines about files, which :func:`hint` tells apart
FOREIGN = "not a file of this study (queries ignore it; move it away)"
UNRECORDED = "not in the manifest (an interrupted run wrote it; `run` records it)"


@dataclass
class MissionCheck:
    """The verdict on one mission's files (``status``: sound, damaged or stale)."""

    status: str
    problems: list[str] = field(default_factory=list)  # one line each
    digests: dict[str, str] = field(default_factory=dict)  # relative path -> content digest
    inputs: dict | None = None  # the inputs a stale mission's files carry
    unrecorded: list[str] = field(default_factory=list)  # sound files the manifest lacks



@dataclass(frozen=True)
class FlightLimits:
    """What bounds how far the trajectory between two log rows can stray from the straight
    segment joining them: the vehicle's mass, lift coefficient, gravity and largest
    translational drag coefficient, and the simulation step (:meth:`of` a study's flight,
    :meth:`paper` the default one)."""

    mass_kg: float
    b: float
    g_mps2: float
    drag_Nspm: float
    dt_s: float

    @staticmethod
    def of(cfg, scenario) -> FlightLimits:
        """The limits of the flight options ``cfg`` (a StudyConfig) gives ``scenario``."""
        from configmodel import build
        from dynamics.flight import FlightOptions
        from dynamics.params import SimConfig

        opts = build(FlightOptions, cfg.flight_options(scenario), prefix="flight.")
        quad = opts.configs(opts.t_max_s or SimConfig.t_max_s)[0]
        return FlightLimits(quad.mass_kg, quad.b, quad.g_mps2, max(quad.kappa_trans), opts.dt_s)

    @staticmethod
    def paper() -> FlightLimits:
        """The paper's vehicle at the default step."""
        from dynamics.params import QuadParams, SimConfig

        q = QuadParams()
        return FlightLimits(q.mass_kg, q.b, q.g_mps2, max(q.kappa_trans), SimConfig().dt_s)


def _flown_clearance(traj, scenario) -> float:
    """The flown clearance recomputed from the log: the exact swept closest approach
    (planner.collision.closest_approach, the planner's own test) of the straight segment
    between each two consecutive log rows to each moving sphere, minus its radius."""
    from planner.collision import closest_approach

    t = traj["t_s"].to_numpy()
    p = np.column_stack([traj[k].to_numpy().astype(np.float64) for k in ("x_m", "y_m", "z_m")])
    p = p * 1e-3
    if len(t) == 1:  # a single row is a segment of no length
        p, t = np.r_[p, p], np.r_[t, t]
    d = closest_approach(p[:-1], p[1:], t[:-1], t[1:], scenario.center_km,
                         scenario.velocity_kmps, scenario.accel_kmps2)
    return float(np.min(d - scenario.radius_km[None]))


def flown_tolerance_km(traj, mission: dict, scenario, limits: FlightLimits) -> float:
    """How far the clearance of the log's segments (:func:`_flown_clearance`) can be from the
    kernel's, which is the minimum over every simulation step: a bound, so a sound mission
    always passes.

    Between log rows ``h`` apart, a path whose acceleration stays below ``A`` is within
    ``h^2 A / 8`` of the straight segment (the error of linear interpolation), and the centre
    distance moves by no more than the path does.  ``A`` comes from the mission's own
    full-rate maxima: the thrust of four rotors at its peak speed at its largest tilt, less
    gravity (``|T/m b3 - g e3|``, largest at the peak thrust or at none), plus the drag at the
    highest speed the path can reach (the fastest logged speed, plus ``A`` over one gap: drag
    only slows the drone).  The kernel sees the path every ``dt``, so its minimum can exceed
    the continuous one by what the relative motion covers in half a step.  Plus 1 mm for the
    float32 positions (millimetres at 20 km).
    """
    t = traj["t_s"].to_numpy()
    h = float(np.max(np.diff(t))) if len(t) > 1 else 0.0
    v = np.sqrt(sum(traj[k].to_numpy().astype(np.float64) ** 2
                    for k in ("vx_mps", "vy_mps", "vz_mps")))
    lift = 4.0 * limits.b * mission["omega_peak_radps"] ** 2 / limits.mass_kg
    g, cos_tilt = limits.g_mps2, np.cos(np.radians(mission["tilt_max_deg"]))
    force = np.sqrt(max(g * g, lift * lift - 2.0 * lift * g * cos_tilt + g * g))
    speed = float(v.max()) + force * h
    accel = force + limits.drag_Nspm / limits.mass_kg * speed
    t_end = float(t[-1])
    obstacle = float(np.max(np.linalg.norm(scenario.velocity_kmps, axis=1)
                            + np.linalg.norm(scenario.accel_kmps2, axis=1) * t_end)) * 1e3
    metres = h * h * accel / 8.0 + 0.5 * limits.dt_s * (speed + obstacle) + 1e-3
    return metres * 1e-3


def _clearances(label: str, tables: dict[str, pa.Table], scenario,
                limits: FlightLimits) -> list[str]:
    """The stored clearances against those recomputed from the steps and the trajectory."""
    from planner.collision import polyline_clearance
    from planner.mission import timed_polyline

    if tables["missions"].num_rows != 1:
        return [f"{label}: its missions file holds {tables['missions'].num_rows} rows, not 1"]
    m = tables["missions"].to_pylist()[0]
    steps = tables["steps"].sort_by("step")
    sc = scenario
    w = np.column_stack([np.r_[sc.start_km[k], steps[c].to_numpy()]
                         for k, c in enumerate(("x_km", "y_km", "z_km"))])
    t = np.r_[0.0, steps["t_s"].to_numpy()]
    holds = np.r_[steps["hold_s"].to_numpy(), 0.0]  # step k's hold is at waypoint k
    planned = float(polyline_clearance(*timed_polyline(w, t, holds), sc.center_km,
                                       sc.velocity_kmps, sc.accel_kmps2, sc.radius_km).min())
    out = []
    if not abs(planned - m["planned_min_clearance_km"]) <= 1e-9:  # NaN fails too
        out.append(f"{label}: planned clearance {m['planned_min_clearance_km']:.6f} km, "
                   f"recomputed {planned:.6f} km")
    if tables["trajectories"].num_rows:
        traj = tables["trajectories"]
        flown = _flown_clearance(traj, sc)
        stored = m["flown_min_clearance_km"]
        tol = flown_tolerance_km(traj, m, sc, limits)
        if not abs(flown - stored) <= tol:  # NaN fails too
            out.append(f"{label}: flown clearance {stored:.6f} km, recomputed {flown:.6f} km "
                       f"from the trajectory (more than the bound {tol:.6f} km apart)")
    return out


def _declared(name: str) -> list[tuple[str, pa.DataType]]:
    return [(c.name, c.type) for c in schema.RUN_TABLES[name]]


def check_mission(root: Path, key: store.MissionKey, scenario, expected: str | None,
                  recorded: str | None, known: dict[str, str],
                  limits: FlightLimits | None = None) -> MissionCheck:
    """Check one mission's four files.

    ``expected`` is the fingerprint of the inputs it should have been computed from (run: the
    current config, scenarios and code; verify: the manifest's), ``recorded`` the fingerprint
    the manifest records for it (None without one), ``known`` the manifest's digests.  Files
    carrying another fingerprint are *stale* when the manifest does not vouch for ``expected``
    (the inputs changed: ``run`` refuses them unless ``--redo``), else *damaged*.
    ``limits`` bound the flown clearance's recomputation (:class:`FlightLimits`; default the
    paper's vehicle).
    """
    root = Path(root)
    label = f"{key[0]}/{key[1]}/run={key[2]:03d}"
    problems: list[str] = []
    tables, stamps, digests, unrecorded = {}, {}, {}, []
    for t in RUN_TABLES:
        path = store.mission_path(root, t, *key)
        rel = path.relative_to(root).as_posix()
        if path.exists() and not path.is_file():
            problems.append(f"{rel}: is a folder, not a mission file; move it away")
            continue
        if not path.is_file():
            problems.append(f"{rel}: missing")
            continue
        try:
            table = store.read_file(path)
            digest = store.table_digest(table)
        except Exception as e:  # truncated, not Parquet, or types Arrow IPC cannot stream
            problems.append(f"{rel}: unreadable ({type(e).__name__}: {first_line(e)})")
            continue
        stamp = store.Stamp.of(table.schema.metadata)
        if [(f.name, f.type) for f in table.schema] != _declared(t):
            problems.append(f"{rel}: its columns are not the declared ones (a foreign file)")
            continue
        if rel in known and known[rel] != digest:
            problems.append(f"{rel}: content does not match its digest in the manifest "
                            "(altered)")
        elif stamp.digest is not None and stamp.digest != digest:
            problems.append(f"{rel}: content does not match the digest it carries (altered)")
        if stamp.fingerprint is not None and (
                stamp.inputs is None
                or hashlib.sha256(stamp.inputs.encode()).hexdigest() != stamp.fingerprint):
            problems.append(f"{rel}: its fingerprint does not match the inputs it carries")
        bad = schema.nonfinite(t, table)
        if bad:
            problems.append(f"{rel}: NaN or infinite values in {', '.join(bad)}")
        if rel not in known:
            unrecorded.append(rel)
        tables[t], stamps[t], digests[rel] = table, stamp, digest
    fingerprints = {s.fingerprint for s in stamps.values()}
    if len(fingerprints) > 1:
        problems.append(f"{label}: its files carry different fingerprints (mixed inputs)")
    found = fingerprints.pop() if len(fingerprints) == 1 else None
    if not problems and found != expected:
        if recorded != expected:  # the inputs changed since the manifest was written
            inputs = stamps["missions"].inputs
            try:
                parsed = json.loads(inputs) if inputs else None
            except ValueError:
                parsed = None
            return MissionCheck("stale", inputs=parsed if isinstance(parsed, dict) else None)
        what = "no fingerprint" if found is None else "the fingerprint of other inputs"
        problems.append(f"{label}: its files carry {what} than the manifest records")
    if len(tables) == len(RUN_TABLES):  # recomputed even when something else is wrong
        problems += _clearances(label, tables, scenario, limits or FlightLimits.paper())
    if problems:
        return MissionCheck("damaged", problems)
    return MissionCheck("sound", digests=digests, unrecorded=unrecorded)


def expected_files(root: Path, keys: list[store.MissionKey]) -> set[str]:
    """The run-table and provenance files these missions have when complete."""
    return {store.relative_path(t, *k) for k in keys for t in store.MISSION_FILES}


def foreign(root: Path, keys: list[store.MissionKey]) -> list[str]:
    """Every file under ``tables/`` that is neither a file of these missions nor a derived
    table's file (nor the temp file of a live writer), sorted."""
    from pipeline.catalog import is_derived_file

    root = Path(root)
    tables = root / "tables"
    if not tables.is_dir():
        return []
    ours = expected_files(root, keys)
    out = []
    for path in tables.rglob("*"):
        if path.is_dir() and not path.is_symlink():
            continue
        rel = path.relative_to(root).as_posix()
        owner = store.tmp_owner(path)
        if rel in ours or is_derived_file(root, rel) or (owner and store.pid_alive(owner)):
            continue
        out.append(rel)
    return sorted(out)


def verify(root: Path) -> list[str]:
    """All problems found, one line each (empty when the study is sound)."""
    from pipeline.config import config_from_dict
    from pipeline.tasks import mission_specs
    from planner.world import scenario_from_resolved

    root = Path(root)
    where = root / "manifest.json"
    manifest = store.read_manifest(root)
    if manifest is None:
        return [f"{where}: missing or unreadable; `python -m pipeline run CONFIG --out {root}` "
                "rebuilds it from the files' own fingerprints"]
    try:
        cfg = config_from_dict(manifest["config"], f"{where}: config")
        resolved = {sid: scenario_from_resolved(d) for sid, d in manifest["scenarios"].items()}
        specs = mission_specs(cfg, resolved)
        known = dict(manifest.get("files") or {})
        fingerprints = dict(manifest.get("fingerprints") or {})
    except Exception as e:  # a manifest edited by hand or by another version
        return [f"{where}: malformed ({type(e).__name__}: {first_line(e)})"]
    problems: list[str] = []
    if not fingerprints:
        problems.append(f"{where}: written before fingerprints; `python -m pipeline run CONFIG "
                        f"--out {root} --redo` recomputes the study with them")
    digests: dict[str, str] = {}
    for spec in specs:
        fp = fingerprints.get(spec.label)
        chk = check_mission(root, spec.key, spec.scenario, fp, fp, known,
                            FlightLimits.of(cfg, spec.scenario))
        problems += chk.problems
        problems += [f"{rel}: {UNRECORDED}" for rel in chk.unrecorded]
        digests.update(chk.digests)
    problems += [f"{rel}: {FOREIGN}" for rel in foreign(root, [s.key for s in specs])]
    if not problems:
        content = store.combine(digests)
        if content != manifest.get("content_sha256"):
            problems.append(f"content_sha256 {content} does not match the manifest's "
                            f"{manifest.get('content_sha256')}")
    return problems


def hint(problems: list[str], where: str) -> str:
    """What to do about ``problems`` (from :func:`verify`), saying only what is true: ``run``
    redoes damaged missions and records unrecorded files; it leaves foreign files alone."""
    foreign_ = [p for p in problems if p.endswith(FOREIGN)]
    unrecorded = [p for p in problems if p.endswith(UNRECORDED)]
    damaged = len(problems) - len(foreign_) - len(unrecorded)
    run = f"`python -m pipeline run CONFIG --out {where}`"
    out = []
    if damaged and unrecorded:
        out.append(f"{run} redoes the damaged missions and records the unrecorded files")
    elif damaged:
        out.append(f"{run} redoes the damaged missions")
    elif unrecorded:
        out.append(f"{run} records the unrecorded files")
    if foreign_:
        out.append(f"move the {len(foreign_)} file(s) that are not the study's out of "
                   f"{where}/tables/ (`run` leaves them where they are)")
    return "; ".join(out)


def manifest_problems(root: Path, manifest: dict) -> list[str]:
    """The quick check of a store another command is about to trust (``compare``'s inputs, an
    archive's extraction): every run file the manifest lists present and holding the content
    its digest records, and ``content_sha256`` the combination of those digests; one line per
    problem, naming the file.  :func:`verify` is the full check (fingerprints, clearances,
    foreign files)."""
    root = Path(root)
    files = manifest.get("files")
    if not isinstance(files, dict) or not all(
            isinstance(k, str) and isinstance(v, str) for k, v in files.items()):
        return [f"{root / 'manifest.json'}: its `files` are not a table of digests"]
    listed = sorted(files)
    problems = [f"{root / rel}: listed in the manifest but not a run file of the layout"
                for rel in listed if not store.is_run_file(rel)]
    if problems:
        return problems

    def digest(rel: str) -> str:
        path = root / rel
        if path.is_symlink() or not path.is_file():
            return f"{path}: listed in the manifest but missing"
        try:
            got = store.file_digest(path)
        except Exception as e:  # truncated, not Parquet
            return f"{path}: unreadable ({type(e).__name__}: {first_line(e)})"
        return "" if got == files[rel] else (f"{path}: content does not match its digest in "
                                             "the manifest (altered)")

    # pyarrow's decoding and hashlib release the GIL (as store.content_digests)
    with ThreadPoolExecutor(max_workers=min(4, os.cpu_count() or 1)) as pool:
        problems = [p for p in pool.map(digest, listed) if p]
    if not problems and store.combine(files) != manifest.get("content_sha256"):
        problems.append(f"{root / 'manifest.json'}: content_sha256 is not the combination of "
                        "its files' digests (altered)")
    return problems


def outcomes(root: Path) -> list[str]:
    """Successes and collisions per scenario and algorithm, one line each."""
    from pipeline.catalog import query

    cols, rows = query(root, "SELECT scenario, algorithm, count(*), count(*) FILTER (success), "
                             "count(*) FILTER (status = 'collision') FROM missions "
                             "GROUP BY ALL ORDER BY ALL")
    return [f"{s}/{a}: {ok} of {n} succeeded, {hit} collision(s)" for s, a, n, ok, hit in rows]
