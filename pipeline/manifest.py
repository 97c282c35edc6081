"""A study's record, ``DIR/manifest.json``: what its files hold and what they were computed
from (docs/design.md section 4).

:func:`study_inputs` gives each mission's inputs and fingerprint from the current config,
scenarios and code (pipeline.fingerprint); :func:`write_manifest` writes them with every kept
run file's digest, the combined ``content_sha256``, the package versions and the git commit.
The runner writes it before the first mission runs and again at the end, interrupted or not.
"""

from __future__ import annotations

import functools
import subprocess
import sys
from importlib import metadata
from pathlib import Path

from pipeline import fingerprint, machine, store
from pipeline.config import StudyConfig
from pipeline.tasks import MissionSpec
from planner.optimizers import REGISTRY, plugins
from planner.plugin_ids import algorithm_id

VERSIONED = ("numpy", "scipy", "pyarrow", "duckdb", "numba", "ray", "pandas", "matplotlib")


@functools.cache  # once per process: a run writes two manifests per study
def git_commit() -> str | None:
    """The checkout's commit, or None outside a git checkout."""
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                             cwd=Path(__file__).resolve().parent, timeout=10)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def versions() -> dict[str, str]:
    """The Python version and those of the packages in ``VERSIONED`` ("missing" if absent)."""
    return dict(_versions())


@functools.cache  # importlib.metadata reads every installed package's files: once per process
def _versions() -> tuple[tuple[str, str], ...]:
    out = {"python": sys.version.split()[0]}
    for pkg in VERSIONED:
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "missing"
    return tuple(out.items())


def write_manifest(cfg: StudyConfig, root: Path, specs: list[MissionSpec],
                   digests: dict[str, str], inputs: dict | None = None,
                   execution: dict | None = None) -> str:
    """Write ``manifest.json`` from every kept run file's digest; returns ``content_sha256``.

    ``inputs`` (from :func:`study_inputs`) adds what the missions are bound to: the protocol
    per algorithm, the code record and every mission's fingerprint.  ``complete`` says whether
    every mission of the config is in the store; a partial study still gets a manifest.
    """
    kept = {rel for rel in digests}
    complete = all(set(store.relative_paths(s.key).values()) <= kept for s in specs)
    content = store.combine(digests)
    scenarios = {s.scenario.id: s.scenario for s in specs}
    inputs = inputs or study_inputs(cfg, specs)
    store.write_json(root / "manifest.json", {
        "study": cfg.name,
        "config": cfg.to_dict(),
        "config_file": cfg.source,
        "scenarios": {sid: sc.to_dict() for sid, sc in sorted(scenarios.items())},
        "protocols": inputs["protocols"],
        "code": inputs["code"],
        "fingerprints": dict(sorted(inputs["stamps"].items())),
        "missions": len(specs),
        "complete": complete,
        "versions": versions(),
        "machine": machine.facts(),  # not hashed: what could have moved a last bit
        "git_commit": git_commit(),
        "plugins": plugins.records(cfg.algorithms, REGISTRY),  # spec, source hash (provenance)
        "files": dict(sorted(digests.items())),
        "content_sha256": content,
        **({"execution": execution} if execution else {}),
    })
    return content


def study_inputs(cfg: StudyConfig, specs: list[MissionSpec]) -> dict:
    """Each mission's inputs and fingerprint (pipeline.fingerprint), from the current config,
    scenarios and code."""
    code = fingerprint.code()
    protocols = {algorithm_id(a): fingerprint.protocol(cfg, a) for a in sorted(cfg.algorithms)}
    scenarios = {s.scenario.id: s.scenario.to_dict() for s in specs}

    def inputs_of(spec: MissionSpec) -> dict:
        return fingerprint.mission_inputs(spec.key, protocols[spec.algorithm],
                                          scenarios[spec.scenario.id], code)

    stamps = {spec.label: fingerprint.digest(inputs_of(spec)) for spec in specs}
    return {"code": code, "protocols": protocols, "stamps": stamps, "inputs_of": inputs_of}
