"""What a mission's content is a function of, and its fingerprint (docs/design.md section 4).

A mission's *inputs* are everything its four run tables depend on:

* ``mission``: its key (scenario, algorithm, run);
* ``protocol``: the study config's values that reach the mission (seed, pop_size, iterations,
  variant, the algorithm's resolved parameters, the resolved flight options); not the study's
  name nor its lists of scenarios, algorithms and runs, so adding a run, a scenario or an
  algorithm changes no other mission's inputs;
* ``scenario``: the resolved scenario (start, goal, obstacles, world), so editing a scenario
  file changes the inputs of that scenario's missions only;
* ``code``: the source that computes a mission (the import closure of ``pipeline.tasks`` inside
  this project, each module hashed as its syntax tree without docstrings, so comments,
  formatting and docstrings do not count), the Python version, the versions of the packages
  whose arithmetic reaches the tables (numpy, numba, llvmlite, pyarrow) and whether the kernels
  are compiled (``QUADMVO_NO_JIT``).

The fingerprint is the SHA-256 of the inputs as canonical JSON.  Every run-table file carries
both (Parquet key-value metadata, which ``pipeline.store.table_digest`` ignores), so a store can
be checked, and its manifest rebuilt, from the files alone.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import json
import sys
from collections import Counter
from importlib import metadata
from pathlib import Path
from typing import Any

from configmodel import build, values

PROJECT = Path(__file__).resolve().parent.parent
PACKAGES = ("configmodel", "dynamics", "pipeline", "planner")  # the project's own packages
ENTRY = "pipeline.tasks"  # run_mission: everything it imports computes a mission
CONTENT_PACKAGES = ("numpy", "numba", "llvmlite", "pyarrow")
MissionKey = tuple[str, str, int]


def canonical(obj: Any) -> str:
    """One JSON text per value: sorted keys, no spaces, no NaN (a NaN input is a bug)."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def digest(obj: Any) -> str:
    return hashlib.sha256(canonical(obj).encode()).hexdigest()


# ----------------------------------------------------------------------------------------- code

def _module_file(name: str) -> Path | None:
    parts = name.split(".")
    if parts[0] not in PACKAGES:
        return None
    base = PROJECT.joinpath(*parts)
    for path in (base / "__init__.py", base.with_suffix(".py")):
        if path.is_file():
            return path
    return None


def _imported(tree: ast.Module, module: str, is_package: bool) -> set[str]:
    """Every module name ``tree`` imports (function-level imports included), with each parent
    package, since importing ``a.b.c`` runs ``a`` and ``a.b`` too."""
    package = module if is_package else module.rpartition(".")[0]
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            names.add(base)
            names.update(f"{base}.{alias.name}" for alias in node.names)  # maybe submodules
    return {".".join(n.split(".")[:i]) for n in names for i in range(1, n.count(".") + 2)}


def _without_docstrings(tree: ast.Module) -> ast.Module:
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                node.body = body[1:] or [ast.Pass()]
    return tree


@functools.cache
def source_files() -> dict[str, str]:
    """Relative path -> hash of every project module a mission's computation imports."""
    seen: dict[str, Path] = {}
    frontier = [ENTRY]
    while frontier:
        name = frontier.pop()
        path = _module_file(name)
        if path is None or name in seen:
            continue
        seen[name] = path
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        frontier.extend(_imported(tree, name, path.name == "__init__.py") - set(seen))
    out = {}
    for path in seen.values():
        tree = _without_docstrings(ast.parse(path.read_text(encoding="utf-8")))
        dump = ast.dump(tree, annotate_fields=False, include_attributes=False)
        out[path.relative_to(PROJECT).as_posix()] = hashlib.sha256(dump.encode()).hexdigest()
    return dict(sorted(out.items()))


def _version(pkg: str) -> str:
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:
        return "missing"


@functools.cache
def code() -> dict[str, Any]:
    """The code record: the source hash (and each file's, for naming what changed), the Python
    and package versions, and whether the kernels are compiled."""
    from dynamics.jit import JIT_ENABLED

    files = source_files()
    return {"source": digest(files), "files": files, "python": sys.version.split()[0],
            "packages": {p: _version(p) for p in CONTENT_PACKAGES}, "jit": JIT_ENABLED}


def code_summary(record: dict[str, Any]) -> dict[str, Any]:
    """The code record without the per-file hashes: what each file carries."""
    return {k: v for k, v in record.items() if k != "files"}


# ------------------------------------------------------------------------------------- missions

def protocol(cfg, algorithm: str) -> dict[str, Any]:
    """The values of a study config that reach one mission of ``algorithm`` (as the config names
    it: a built-in id or a plugin), resolved (defaults filled in), so a value written out and the
    same value left to its default agree.  A plugin's parameters carry its source hash: an
    edited plugin changes its missions' fingerprint as an edited scenario does."""
    from dynamics.flight import FlightOptions
    from planner.optimizers import parameters
    from planner.plugin_ids import algorithm_id

    given = cfg.params(algorithm_id(algorithm))
    return {
        "seed": cfg.seed, "pop_size": cfg.pop_size, "iterations": cfg.iterations,
        "variant": cfg.variant,
        "params": values(parameters(algorithm, cfg.variant, given)),
        "flight": values(build(FlightOptions, cfg.flight, prefix="flight.")),
    }


def mission_inputs(key: MissionKey, protocol_: dict, scenario: dict, code_: dict) -> dict:
    s, a, r = key
    return {"mission": {"scenario": s, "algorithm": a, "run": r}, "protocol": protocol_,
            "scenario": scenario, "code": code_summary(code_)}


def fingerprint(inputs: dict) -> str:
    return digest(inputs)


# ---------------------------------------------------------------------------- naming a change

def _flat(obj: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            out.update(_flat(v, f"{prefix}{k}."))
        return out
    return {prefix[:-1]: obj}


def _shown(v: Any) -> str:
    text = "(none)" if v is None else canonical(v)
    return text if len(text) <= 32 else text[:14] + "..." + text[-12:]


def changes(old: dict | None, new: dict) -> list[str]:
    """What differs between two missions' inputs, one phrase per value (``old -> new``);
    the mission's own key is left out, so the same change reads the same for every mission."""
    if old is None:
        return ["no fingerprint (written before fingerprints, or by another tool)"]
    a = _flat({k: v for k, v in old.items() if k != "mission"})
    b = _flat({k: v for k, v in new.items() if k != "mission"})
    out = []
    for name in sorted(set(a) | set(b)):
        if a.get(name) != b.get(name):
            shown = name
            if name.startswith("scenario."):
                shown = f"scenario {new.get('mission', {}).get('scenario')}: {name[9:]}"
            out.append(f"{shown} {_shown(a.get(name))} -> {_shown(b.get(name))}")
    return out or ["the same inputs, another fingerprint (a foreign file?)"]


def summarize(per_mission: list[list[str]], limit: int = 3) -> str:
    """The most common changes over several missions, for one line."""
    counts = Counter(c for cs in per_mission for c in dict.fromkeys(cs))
    top = [c for c, _ in counts.most_common(limit)]
    more = len(counts) - len(top)
    return "; ".join(top) + (f"; and {more} more" if more > 0 else "")


def code_changes(old: dict | None, new: dict) -> list[str]:
    """Source files that differ between two code records (a manifest's and the current)."""
    if not old or "files" not in old:
        return []
    a, b = old["files"], new["files"]
    return sorted(f for f in set(a) | set(b) if a.get(f) != b.get(f))
