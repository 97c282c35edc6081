"""What a mission's content is a function of, and its fingerprint (docs/design.md section 4).

A mission's *inputs* are everything its four run tables depend on:

* ``mission``: its key (scenario, algorithm, run);
* ``protocol``: the study config's values that reach the mission (seed, pop_size, iterations,
  variant, the algorithm's resolved parameters, the resolved flight options); not the study's
  name nor its lists of scenarios, algorithms and runs, so adding a run, a scenario or an
  algorithm changes no other mission's inputs;
* ``scenario``: the resolved scenario (start, goal, obstacles, world), so editing a scenario
  file changes the inputs of that scenario's missions only;
* ``code``: the source that computes a mission, the Python version, the versions of the
  packages whose arithmetic reaches the tables (numpy, numba, llvmlite, pyarrow) and whether the
  kernels are compiled (``QUADMVO_NO_JIT``).  The source is the project's modules (``PACKAGES``)
  in the import closure of ``pipeline.tasks`` (``analysis.metrics`` included: the convergence
  table's indicators), each hashed as its syntax tree without docstrings, so comments,
  formatting and docstrings do not count.

The code part is scoped per algorithm.  The registry (``planner.optimizers``) imports every
algorithm, so every mission imports every algorithm's module, yet a mission of a built-in
algorithm hashes only

1. the *common* modules: the closure of ``pipeline.tasks`` with the registry's imports of the
   algorithms' own modules left out;
2. its algorithm's own module (the one module of ``planner/optimizers/`` the registry imports
   that declares the algorithm's registry entry) and every module that one imports: a module
   two algorithms import (``archive/grid.py``) counts for both, one the common modules import
   counts for all;
3. the registry as its missions see it: its syntax tree with the other algorithms' modules
   taken out of its imports and their elements taken out of its lists (their registry lines).

So adding an optimizer, or editing one, changes the fingerprints of that optimizer's missions
only.  This is sound (a mission's content is a function of what it hashes) because what a
mission imports without hashing cannot reach its content: the modules it leaves out are
reached only through other algorithms' modules, and each of them only declares names when
imported (its top level is imports, definitions and assignments to plain names; checked, else
every mission hashes every module); the module it hashes as its own is the one that
declares the very entry the registry runs for it (checked by identity, so no other module can
stand in unhashed); and the registry's entries do not interact: a mission
reads its own entry only, and its seeds are keyed by names, not by an entry's place in the
registry.  A plugin's missions, and an algorithm the rule cannot split out, hash the whole
closure (a plugin's own source hash is in its parameters).  The manifest's code record keeps
every file's hash (to name what changed) and the whole closure's ``source`` (a worker running
another tree is refused by it).

The fingerprint is the SHA-256 of the inputs as canonical JSON.  Every run-table file carries
both (Parquet key-value metadata, which ``pipeline.store.table_digest`` ignores), so a store can
be checked, and its manifest rebuilt, from the files alone.
"""

from __future__ import annotations

import ast
import copy
import functools
import hashlib
import json
import sys
from collections import Counter
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from configmodel import build, values

PROJECT = Path(__file__).resolve().parent.parent
# The project's own packages (pyproject.toml's packages.find): the modules the fingerprint
# follows and hashes, and where pipeline.warm looks for numba kernels.
PACKAGES = ("analysis", "configmodel", "dynamics", "pipeline", "planner")
ENTRY = "pipeline.tasks"  # run_mission: everything it imports computes a mission
REGISTRY_MODULE = "planner.optimizers"  # the optimizer registry: imports every algorithm
CONTENT_PACKAGES = ("numpy", "numba", "llvmlite", "pyarrow")
MissionKey = tuple[str, str, int]


def canonical(obj: Any) -> str:
    """One JSON text per value: sorted keys, no spaces, no NaN (a NaN input is a bug)."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def digest(obj: Any) -> str:
    return hashlib.sha256(canonical(obj).encode()).hexdigest()


# ----------------------------------------------------------------------------------------- code

@dataclass(frozen=True)
class _Module:
    path: str  # relative to PROJECT
    tree: ast.Module  # without docstrings
    imports: frozenset[str]  # the project modules it imports, with their parent packages


def _module_file(name: str) -> Path | None:
    parts = name.split(".")
    if parts[0] not in PACKAGES:
        return None
    base = PROJECT.joinpath(*parts)
    for path in (base / "__init__.py", base.with_suffix(".py")):
        if path.is_file():
            return path
    return None


def _absolute(node: ast.ImportFrom, package: str) -> str:
    """The module a ``from ... import`` names, relative imports resolved against ``package``
    (the importing module's package)."""
    if not node.level:
        return node.module or ""
    parts = package.split(".")[:len(package.split(".")) - node.level + 1]
    return ".".join(parts + ([node.module] if node.module else []))


def _imported(tree: ast.Module, module: str, is_package: bool) -> set[str]:
    """Every module name ``tree`` imports (function-level imports included), with each parent
    package, since importing ``a.b.c`` runs ``a`` and ``a.b`` too."""
    package = module if is_package else module.rpartition(".")[0]
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = _absolute(node, package)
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


def _tree_hash(tree: ast.Module) -> str:
    dump = ast.dump(tree, annotate_fields=False, include_attributes=False)
    return hashlib.sha256(dump.encode()).hexdigest()


@functools.cache
def _modules() -> dict[str, _Module]:
    """Every project module in the import closure of ENTRY, by name."""
    found: dict[str, _Module] = {}
    frontier = [ENTRY]
    while frontier:
        name = frontier.pop()
        path = _module_file(name)
        if path is None or name in found:
            continue
        tree = _without_docstrings(ast.parse(path.read_text(encoding="utf-8"),
                                             filename=str(path)))
        imports = {m for m in _imported(tree, name, path.name == "__init__.py")
                   if m != name and _module_file(m) is not None}
        found[name] = _Module(path.relative_to(PROJECT).as_posix(), tree, frozenset(imports))
        frontier.extend(imports - set(found))
    return found


def _closure(start: str, cut: frozenset[str] = frozenset()) -> set[str]:
    """``start`` and every project module it imports, transitively, leaving out the registry's
    imports of the modules in ``cut``."""
    graph, seen, frontier = _modules(), set(), [start]
    while frontier:
        name = frontier.pop()
        if name in seen or name not in graph:
            continue
        seen.add(name)
        frontier.extend(graph[name].imports - (cut if name == REGISTRY_MODULE else set()))
    return seen


@functools.cache
def source_files() -> dict[str, str]:
    """Relative path -> hash of every project module a mission's computation imports."""
    return dict(sorted((m.path, _tree_hash(m.tree)) for m in _modules().values()))


def _declares_only(tree: ast.Module) -> bool:
    """Importing the module binds its own names and does nothing else: its top level holds
    only imports, definitions and assignments to plain names (no call of its own, no
    assignment into another module), so it cannot change what another algorithm computes."""
    def plain(t: ast.expr) -> bool:
        return isinstance(t, ast.Name) or (isinstance(t, ast.Tuple) and all(map(plain, t.elts)))

    declarations = (ast.Import, ast.ImportFrom, ast.FunctionDef, ast.AsyncFunctionDef,
                    ast.ClassDef, ast.Pass)
    return all(isinstance(node, declarations)
               or (isinstance(node, ast.Assign) and all(map(plain, node.targets)))
               or (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name))
               for node in tree.body)


def _algorithm_modules() -> dict[str, str]:
    """Built-in algorithm name -> its own module: the one module the registry imports from its
    own package that declares the registry's entry (holds it as one of its names), so that no
    other module can stand in for it.  An entry no such module declares has none."""
    import importlib

    from planner.optimizers import REGISTRY

    graph = _modules()
    if REGISTRY_MODULE not in graph:
        return {}
    candidates = sorted(m for m in graph[REGISTRY_MODULE].imports
                        if m.rpartition(".")[0] == REGISTRY_MODULE)
    out = {}
    for name, entry in REGISTRY.items():
        declared = [m for m in candidates
                    if any(v is entry for v in vars(importlib.import_module(m)).values())]
        if len(declared) == 1:
            out[name] = declared[0]
    return out


class _Drop(ast.NodeTransformer):
    """Take every mention of ``names`` out of the registry's lists, calls and imports."""

    def __init__(self, names: set[str]):
        self.names = names

    def mentions(self, node: ast.AST | None) -> bool:
        return node is not None and any(isinstance(n, ast.Name) and n.id in self.names
                                        for n in ast.walk(node))

    def generic_visit(self, node: ast.AST) -> ast.AST | None:
        super().generic_visit(node)
        if isinstance(node, ast.Tuple | ast.List | ast.Set):
            node.elts = [e for e in node.elts if not self.mentions(e)]
        elif isinstance(node, ast.Call):
            node.args = [a for a in node.args if not self.mentions(a)]
            node.keywords = [k for k in node.keywords if not self.mentions(k.value)]
        elif isinstance(node, ast.Dict):
            pairs = [(k, v) for k, v in zip(node.keys, node.values, strict=True)
                     if not (self.mentions(k) or self.mentions(v))]
            node.keys, node.values = [k for k, _ in pairs], [v for _, v in pairs]
        elif isinstance(node, ast.Import | ast.ImportFrom) and not node.names:
            return None
        return node


def _registry_for(others: frozenset[str]) -> ast.Module | None:
    """The registry's syntax tree as the missions of one algorithm see it: the modules of the
    ``others`` taken out of its imports, and every element of a list, call or dict that names
    one of them taken out (its line in the registry).  None when a mention is left that this
    cannot take out: then the registry counts whole."""
    tree = copy.deepcopy(_modules()[REGISTRY_MODULE].tree)
    bound: set[str] = set()  # the local names the others' modules (or their names) are bound to
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = _absolute(node, REGISTRY_MODULE)
            out = [a for a in node.names if base in others or f"{base}.{a.name}" in others]
        elif isinstance(node, ast.Import):
            out = [a for a in node.names if a.name in others and a.asname]
        else:
            continue
        bound.update(a.asname or a.name for a in out)
        node.names = [a for a in node.names if a not in out]
    tree = _Drop(bound).visit(tree)
    return None if _Drop(bound).mentions(tree) else tree


@functools.cache
def _scope(algorithm: str) -> tuple[frozenset[str], str] | None:
    """What the missions of built-in ``algorithm`` compute with (module docstring, "code"):
    the paths of the modules they hash besides the registry, and the registry's hash as they
    see it; None when they hash every module (a plugin, or a tree the rule cannot split)."""
    own = _algorithm_modules()
    if algorithm not in own:
        return None
    cut = frozenset(own.values())
    names = _closure(ENTRY, cut) | _closure(own[algorithm], cut)
    graph = _modules()
    if not all(_declares_only(graph[m].tree) for m in set(graph) - names):
        return None  # a module only other algorithms use does more than declare when imported
    registry = _registry_for(cut - {own[algorithm]})
    if registry is None:
        return None
    paths = frozenset(graph[m].path for m in names if m != REGISTRY_MODULE)
    return paths, _tree_hash(registry)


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


def mission_code(record: dict[str, Any], algorithm: str) -> dict[str, Any]:
    """The code part of the inputs of a mission of ``algorithm`` (a store id): the code record
    of this tree (:func:`code`) without the per-file hashes, its source hash taken over the
    modules that algorithm's missions compute with (module docstring, "code")."""
    summary = code_summary(record)
    scope = _scope(algorithm)
    if scope is None:
        return summary
    key = (record["source"], algorithm)  # a study asks once for each of its missions
    if key not in _MISSION_SOURCES:
        paths, registry = scope
        files = {p: record["files"].get(p) for p in paths}
        files[_modules()[REGISTRY_MODULE].path] = registry
        _MISSION_SOURCES[key] = digest(dict(sorted(files.items())))
    return {**summary, "source": _MISSION_SOURCES[key]}


_MISSION_SOURCES: dict[tuple[str, str], str] = {}  # (the record's source, algorithm) -> source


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
            "scenario": scenario, "code": mission_code(code_, a)}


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
