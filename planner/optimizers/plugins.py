"""User optimizers: a ``"package.module:function"`` spec or an entry point of ``quadmvo.optimizers``
resolved to a function, and its run under the counted evaluator (docs/plugins.md).

A plugin has the contract of :func:`planner.optimizers.minimize`::

    fn(fun, lower, upper, *, pop_size, iterations, rng, **params) -> result with X, F, n_evals

``fun(X)`` maps an (n, d) array of points in the box to an (n, m) array of penalised objectives,
or to ``(F, cv)`` when the function sets ``fn.wants_violation = True``.  The evaluator counts
every row with the cap of our optimizers (:func:`planner.optimizers.driver.budget_cap`), and
:func:`run` turns every breach of the contract (it raises, evaluates or returns the wrong shape,
leaves the box, overspends, misreports its count) into one :class:`PluginError` line, which
fails the mission and nothing else.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import inspect
import os
import site
import sys
import sysconfig
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from importlib import metadata
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from planner.optimizers import driver
from planner.plugin_ids import algorithm_id, is_spec, spec_of, spec_problem

GROUP = "quadmvo.optimizers"
VIOLATION_FLAG = "wants_violation"  # fn.wants_violation = True: fun answers (F, cv)
CALL = ("fun", "lower", "upper", "*", "pop_size", "iterations", "rng")
MAX_ID_BYTES = 255  # a store id is a folder name (algorithm=<id>): most filesystems' limit


class PluginError(ValueError):
    """A plugin that cannot be loaded, or whose run broke the contract: one line."""


@dataclass(frozen=True)
class Plugin:
    """A resolved plugin: its store id, where it comes from and the function."""

    id: str
    spec: str  # "module:function"; for an entry point, the value it points to
    fn: Callable | None = field(repr=False)  # None in a description (:func:`described`)
    entry_point: str | None = None  # the entry-point name it was named by
    distribution: str | None = None  # "name version" of the installed package it comes from
    source_sha256: str | None = None  # of the defining module's file
    # every module of the user's own (not the stdlib's, not an installed package's) the plugin
    # loaded or refers to: its file as shown on the import path -> the file's SHA-256
    sources: dict[str, str] = field(default_factory=dict)
    record_sha256: str | None = None  # of the installed distribution's RECORD (its files)
    wants_violation: bool = False  # fn.wants_violation, read when it was imported
    takes: tuple[str, ...] = ()  # its keyword parameters besides the call's
    takes_any: bool = False  # it takes **params

    @property
    def label(self) -> str:
        return f"plugin {self.entry_point or self.spec}"

    def record(self) -> dict[str, Any]:
        """What the manifest keeps of the plugin (provenance, not a check)."""
        return {"spec": self.spec, "entry_point": self.entry_point,
                "distribution": self.distribution, "source_sha256": self.source_sha256,
                "sources": self.sources, "record_sha256": self.record_sha256,
                "wants_violation": self.wants_violation}


@dataclass(frozen=True)
class PluginParams:
    """A plugin's parameters as ``planner.optimizers.parameters`` gives them: the table the
    config gave, and what the function is: its module's hash, every user module it loaded
    (``sources``) and the installed distribution it comes from with its RECORD's hash, so
    that a changed plugin, or a changed helper of it, is a changed protocol."""

    spec: str
    source_sha256: str | None
    given: dict
    sources: dict = field(default_factory=dict)
    distribution: str | None = None
    record_sha256: str | None = None


def entry_points() -> dict[str, metadata.EntryPoint]:
    """The installed entry points of the group, by name."""
    return {ep.name: ep for ep in metadata.entry_points(group=GROUP)}


def known_names() -> str:
    names = sorted(entry_points())
    return (f"installed plugins: {', '.join(names)}" if names else
            f"no entry point of {GROUP} is installed")


def is_plugin(name: str, builtin: Mapping[str, Any]) -> bool:
    """Whether ``name`` names a plugin rather than a built-in (or nothing)."""
    if name in builtin:
        return False
    return is_spec(name) or spec_of(name) is not None or name in entry_points()


def check_name(name: str, builtin: Mapping[str, Any]) -> str | None:
    """Why a config's algorithm name names neither a built-in nor a plugin, or None.

    Imports nothing (a spec is checked for its form only), so that a manifest can be read
    where the plugin is not installed; :func:`resolve` imports."""
    if name in builtin:
        return None
    if not is_spec(name) and name not in entry_points():
        return (f"unknown id {name!r} (known: {', '.join(builtin)}; {known_names()}; a plugin "
                "is 'package.module:function')")
    return spec_problem(name)


def _file_sha256(path: str | Path) -> str:
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


def _source_sha256(fn: Callable) -> str | None:
    try:
        path = inspect.getsourcefile(inspect.unwrap(fn))
    except TypeError:  # a builtin or a C extension
        return None
    return _file_sha256(path) if path else None


@functools.cache
def _installed_roots() -> tuple[Path, ...]:
    """Where the stdlib and the installed packages live: modules there are versioned by the
    Python version and by their distribution, not hashed file by file."""
    paths = sysconfig.get_paths()
    roots = {paths.get(k) for k in ("stdlib", "platstdlib", "purelib", "platlib")}
    roots |= set(site.getsitepackages()) | {site.getusersitepackages()}
    return tuple(Path(r).resolve() for r in roots if r)


def _user_file(module: ModuleType | None) -> Path | None:
    """The file of a module of the user's own (outside the stdlib and the installed
    packages), or None."""
    file = getattr(module, "__file__", None)
    if not isinstance(file, str):
        return None
    path = Path(file).resolve()
    if not path.is_file() or any(path.is_relative_to(r) for r in _installed_roots()):
        return None
    return path


def _shown(path: Path) -> str:
    """A module's file relative to the import path's entry it was found under (the same on
    every machine that has the package at another place), else as it is."""
    entries = sorted({Path(p or ".").resolve() for p in sys.path}, key=lambda e: -len(e.parts))
    for entry in entries:
        if path.is_relative_to(entry):
            return path.relative_to(entry).as_posix()
    return path.as_posix()


def _referred(module: ModuleType) -> set[str]:
    """The modules ``module``'s namespace holds or takes names from (``import helper``,
    ``from helper import f``), with their parent packages: what it uses even when another
    plugin's import loaded it first."""
    names = set()
    for value in list(vars(module).values()):
        try:
            name = value.__name__ if isinstance(value, ModuleType) else value.__module__
        except Exception:  # no __module__ (most values), or a proxy that raises on access
            continue
        if isinstance(name, str):
            names.update(".".join(name.split(".")[:i]) for i in range(1, name.count(".") + 2))
    return names


def _sources(fn: Callable, loaded: set[str]) -> dict[str, str]:
    """Shown file -> SHA-256 of every user module the plugin loaded (``loaded``: the modules
    that appeared while its module was imported) or that its module refers to, transitively
    through user modules."""
    module = inspect.getmodule(inspect.unwrap(fn))
    seen: set[str] = set()
    frontier = sorted(loaded) + ([module.__name__] if module is not None else [])
    while frontier:
        name = frontier.pop()
        if name in seen:
            continue
        seen.add(name)
        mod = sys.modules.get(name)
        if _user_file(mod) is not None:
            frontier.extend(_referred(mod) - seen)
    files = {_user_file(sys.modules.get(n)) for n in seen} - {None}
    return dict(sorted((_shown(f), _file_sha256(f)) for f in files))


def _distribution(fn: Callable, ep: metadata.EntryPoint | None) -> metadata.Distribution | None:
    """The installed distribution the plugin comes from: its entry point's, else the one that
    installed its defining module's top-level package into site-packages, else None."""
    if ep is not None and ep.dist is not None:
        return ep.dist
    module = inspect.getmodule(inspect.unwrap(fn))
    file = getattr(module, "__file__", None)
    if module is None or not isinstance(file, str) or _user_file(module) is not None:
        return None
    top = module.__name__.partition(".")[0]
    names = metadata.packages_distributions().get(top) or []
    return metadata.distribution(names[0]) if len(names) == 1 else None


def _record_sha256(dist: metadata.Distribution | None) -> str | None:
    text = dist.read_text("RECORD") if dist is not None else None
    return hashlib.sha256(text.encode()).hexdigest() if text is not None else None


_LOADED: dict[str, frozenset[str]] = {}  # module -> the modules that appeared importing it


def _import(spec: str, shown: str) -> tuple[Callable, set[str]]:
    """The function a spec names, and the modules that appeared in ``sys.modules`` while its
    module was imported (here or by an earlier plugin of the same module)."""
    module_name, _, attr = spec.partition(":")
    pid, before = os.getpid(), set(sys.modules)
    try:
        obj: Any = importlib.import_module(module_name)
    except Exception as e:  # ImportError, or the module's own code failing
        _exit_if_forked(pid)
        raise PluginError(f"{shown}: cannot import {module_name!r} ({type(e).__name__}: "
                          f"{one_line(e)})") from None
    except (SystemExit, GeneratorExit) as e:  # the module's top level ends the interpreter
        _exit_if_forked(pid)
        raise PluginError(f"{shown}: importing {module_name!r} raised {type(e).__name__}"
                          + (f": {one_line(e)}" if str(e) else "")) from None
    _exit_if_forked(pid)
    loaded = _LOADED.setdefault(module_name, frozenset(set(sys.modules) - before))
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise PluginError(f"{shown}: {module_name!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    if not callable(obj):
        raise PluginError(f"{shown}: {attr!r} is not callable")
    try:
        inspect.signature(obj).bind(None, None, None, pop_size=2, iterations=1, rng=None)
    except TypeError:
        raise PluginError(f"{shown}: {attr!r} does not take (fun, lower, upper, *, pop_size, "
                          "iterations, rng, **params)") from None
    except ValueError:  # no signature to check (a builtin such as breakpoint)
        raise PluginError(f"{shown}: {attr!r} has no signature to check (a builtin?); a "
                          "plugin is a Python function taking (fun, lower, upper, *, pop_size, "
                          "iterations, rng, **params)") from None
    return obj, set(loaded)


def _exit_if_forked(pid: int) -> None:
    """A plugin that forked: the copy ends at once, before it can go on as another driver or
    worker and finish the study a second time (docs/plugins.md section 3)."""
    if os.getpid() != pid:
        os._exit(0)


@functools.cache
def resolve(name: str) -> Plugin:
    """The plugin a config name or a store id names; imported once per process."""
    spec = spec_of(name) or (name if is_spec(name) else None)
    ep = None
    if spec is not None:
        problem = spec_problem(spec)
        if problem:
            raise PluginError(problem)
        shown, aid, entry = f"plugin {spec}", algorithm_id(spec), None
    else:
        ep = entry_points().get(name)
        if ep is None:
            raise PluginError(f"unknown algorithm {name!r} ({known_names()})")
        if spec_problem(name) or spec_problem(ep.value):
            raise PluginError(f"entry point {name!r} of {GROUP}: "
                              f"{spec_problem(name) or spec_problem(ep.value)}")
        spec, shown, aid, entry = ep.value, f"entry point {name!r} of {GROUP}", name, name
    if len(aid.encode()) > MAX_ID_BYTES:  # its store folder could not be created
        raise PluginError(f"{shown}: its store id is {len(aid.encode())} bytes long; at most "
                          f"{MAX_ID_BYTES} (a folder name)")
    fn, loaded = _import(spec, shown)
    dist = _distribution(fn, ep)
    params = inspect.signature(fn).parameters
    takes = tuple(n for n, p in params.items()
                  if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD) and n not in CALL)
    return Plugin(aid, spec, fn, entry,
                  f"{dist.name} {dist.version}" if dist is not None else None,
                  _source_sha256(fn), _sources(fn, loaded), _record_sha256(dist),
                  bool(getattr(fn, VIOLATION_FLAG, False)), takes,
                  any(p.kind is p.VAR_KEYWORD for p in params.values()))


# Where a driver has the plugins described in another process (pipeline.isolated), so that
# their modules' top level never runs in the process that runs our missions; None: here.
_DESCRIBE: Callable[[str], Plugin] | None = None
_DESCRIPTIONS: dict[str, Plugin] = {}


def describe_elsewhere(describe: Callable[[str], Plugin] | None) -> None:
    """Have :func:`described` ask ``describe(name)`` (a :func:`description` made in another
    process) instead of importing the plugin here; None: import here again."""
    global _DESCRIBE
    _DESCRIBE = describe
    _DESCRIPTIONS.clear()


def description(name: str) -> Plugin:
    """The resolved plugin without its function: what another process sends back."""
    return replace(resolve(name), fn=None)


def described(name: str) -> Plugin:
    """The plugin ``name`` names, for its parameters and its record: resolved here, or
    described by the process :func:`describe_elsewhere` named (once per name)."""
    if _DESCRIBE is None:
        return resolve(name)
    if name not in _DESCRIPTIONS:
        _DESCRIPTIONS[name] = _DESCRIBE(name)
    return _DESCRIPTIONS[name]


def records(names, builtin: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Store id -> :meth:`Plugin.record` of every plugin among ``names`` (the manifest's
    ``plugins``); one that does not load is recorded with its error instead of raising."""
    out = {}
    for name in names:
        if name in builtin:
            continue
        try:
            out[algorithm_id(name)] = described(name).record()
        except PluginError as e:
            out[algorithm_id(name)] = {"spec": name, "error": str(e)}
    return out


def parameters(name: str, given: Mapping[str, Any], where: str = "") -> PluginParams:
    """The plugin's parameters, checked against its signature: an unknown name is one line,
    ``"<where>: algorithm.<name>.<p>: unknown parameter (the plugin takes: ...)"``."""
    plugin = described(name)
    given = dict(given)
    takes = plugin.takes
    for key in given:
        if key in CALL or (not plugin.takes_any and key not in takes):
            prefix = f"{where}: algorithm.{name}." if where else f"{plugin.label}: "
            raise PluginError(f"{prefix}{key}: unknown parameter (the plugin takes: "
                              f"{', '.join(takes) or 'none'})")
    return PluginParams(plugin.spec, plugin.source_sha256, given, plugin.sources,
                        plugin.distribution, plugin.record_sha256)


def one_line(e: BaseException) -> str:
    text = " ".join(str(e).split())
    return text if len(text) <= 300 else text[:297] + "..."


class _Guard:
    """What stands between a plugin and our objective: our counted
    :class:`~planner.optimizers.driver.Evaluator` (same cap, same row count) behind checks of
    what the plugin asks it to evaluate, and a copy of every row it evaluated with its F, so
    that only evaluated rows, with their true F, are accepted back (:func:`_checked`).

    The plugin never gets this object: it gets :func:`_objective`'s function, which exposes
    nothing but the call (the counter, the cap and the raw objective stay here).  The first
    breach is kept, so a plugin that catches the exception still fails its run.
    """

    def __init__(self, fun: driver.Objective, cap: int, lower: np.ndarray, upper: np.ndarray,
                 violation: bool):
        self.evaluate = driver.Evaluator(fun, cap, violation=violation)
        self.lower, self.upper, self.violation = lower, upper, violation
        self.failure: str | None = None
        self.m: int | None = None  # objectives per point, once something was evaluated
        self.rows: list[tuple[np.ndarray, np.ndarray]] = []  # (X, F) of every evaluation

    def fail(self, message: str) -> None:
        self.failure = self.failure or message
        raise PluginError(message)

    def __call__(self, X):
        try:
            X = np.array(X, dtype=np.float64)  # a copy: the plugin may write into its array
        except (TypeError, ValueError):
            self.fail("asked to evaluate something that is not an array of numbers")
        d = len(self.lower)
        if X.ndim != 2 or X.shape[1] != d:
            self.fail(f"asked to evaluate an array of shape {X.shape}; expected (n, {d})")
        if not np.all(np.isfinite(X)):
            self.fail("asked to evaluate a point that is not finite")
        outside(self, X, "asked to evaluate")
        try:
            F, cv = self.evaluate(X)
        except driver.BudgetExceeded as e:
            self.fail(f"overspent: {e}")
        self.m = F.shape[1]
        self.rows.append((X, F.copy()))
        return (F, cv) if self.violation else F

    def evaluated(self) -> tuple[dict[bytes, int], np.ndarray]:
        """Every evaluated row's bytes (-0.0 as 0.0) -> its index in the stacked F."""
        X = np.vstack([x for x, _ in self.rows]) + 0.0
        F = np.vstack([f for _, f in self.rows])
        return {row.tobytes(): i for i, row in enumerate(X)}, F


def _objective(guard: _Guard) -> Callable[[Any], Any]:
    """The function a plugin gets as ``fun``: a plain closure over the guard, no attributes
    of its own to change (``fun.evaluate.cap = ...`` is an AttributeError)."""
    def fun(X):
        return guard(X)
    return fun


def outside(guard: _Guard, X: np.ndarray, what: str) -> None:
    """Fail when a row of X leaves the box [lower, upper] (exactly: clip to stay inside)."""
    bad = np.flatnonzero(np.any((X < guard.lower) | (X > guard.upper), axis=1))
    if bad.size:
        guard.fail(f"{what} a point outside the box: row {bad[0]} = {X[bad[0]].tolist()} "
                   f"(box {guard.lower.tolist()} .. {guard.upper.tolist()})")


def _field(out: Any, name: str) -> Any:
    if isinstance(out, Mapping):
        return out.get(name)
    return getattr(out, name, None)


def _checked(guard: _Guard, out: Any) -> tuple[np.ndarray, np.ndarray, int]:
    """The result's X, the evaluated F of its rows, and n_evals, or the first way it breaks
    the contract."""
    if any(_field(out, k) is None for k in ("X", "F", "n_evals")):
        guard.fail(f"returned {type(out).__name__}; expected an object or mapping with X, F "
                   "and n_evals")
    try:
        X = np.asarray(_field(out, "X"), dtype=np.float64)
        F = np.asarray(_field(out, "F"), dtype=np.float64)
    except (TypeError, ValueError):
        guard.fail("returned X or F that is not an array of numbers")
    if guard.m is None:
        guard.fail("returned without evaluating any point")
    d = len(guard.lower)
    if X.ndim != 2 or X.shape[0] < 1 or X.shape[1] != d:
        guard.fail(f"returned X of shape {X.shape}; expected (k, {d}) with k >= 1")
    if F.shape != (len(X), guard.m):
        guard.fail(f"returned F of shape {F.shape} for X of shape {X.shape}; expected "
                   f"({len(X)}, {guard.m})")
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(F))):
        guard.fail("returned X or F with values that are not finite")
    outside(guard, X, "returned")
    n = _field(out, "n_evals")
    counted = guard.evaluate.n_evals
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or int(n) != counted \
            or counted != sum(len(x) for x, _ in guard.rows):
        guard.fail(f"reports n_evals = {n!r}; the evaluator counted "
                   f"{sum(len(x) for x, _ in guard.rows)}")
    index, evaluated = guard.evaluated()
    rows = [index.get(row.tobytes()) for row in X + 0.0]
    if None in rows:
        k = rows.index(None)
        guard.fail(f"returned a point it did not evaluate: row {k} = {X[k].tolist()}")
    true_f = evaluated[rows]
    differs = np.flatnonzero(np.any(true_f != F, axis=1))
    if differs.size:
        k = differs[0]
        guard.fail(f"returned F that is not the evaluated F: row {k} = {F[k].tolist()} "
                   f"(evaluated {true_f[k].tolist()})")
    return np.ascontiguousarray(X), np.ascontiguousarray(true_f), int(n)


def run(name: str, fun: driver.Objective, lower, upper, *, pop_size: int, iterations: int,
        rng: np.random.Generator, variant: str = "reference", x0=None,
        observe: driver.Observer | None = None, **given) -> driver.OptimizeResult:
    """One run of the plugin ``name`` (a config name or a store id) on ``fun``.

    The cap is ``budget_cap(variant, N, T)``: exactly N T evaluations at most in the clean
    variant, the reference cap (1.2 N T) otherwise; spending less is allowed and counted.
    ``observe`` sees the result once, at the end (a plugin has no steps to show).
    """
    plugin = resolve(name)
    if variant not in driver.VARIANTS:
        raise ValueError(f"unknown variant {variant!r} (known: {', '.join(driver.VARIANTS)})")
    if x0 is not None:
        raise ValueError(f"{plugin.label}: x0 is not part of the plugin contract")
    lower, upper = driver.check_call(pop_size, iterations, rng, lower, upper)
    guard = _Guard(fun, driver.budget_cap(variant, pop_size, iterations), lower, upper,
                   plugin.wants_violation)
    try:
        # copies: a plugin that writes into its box must not move ours
        pid = os.getpid()
        try:
            out = plugin.fn(_objective(guard), lower.copy(), upper.copy(), pop_size=pop_size,
                            iterations=iterations, rng=rng, **given)
        finally:
            _exit_if_forked(pid)
        X, F, n_evals = _checked(guard, out)
    except PluginError as e:
        raise PluginError(f"{plugin.label}: {guard.failure or e}") from None
    except (Exception, SystemExit, GeneratorExit) as e:
        # the plugin's own failure, or its attempt to end the process (sys.exit): one line,
        # and the mission fails; a KeyboardInterrupt is the user's and goes on up
        if guard.failure:
            raise PluginError(f"{plugin.label}: {guard.failure}") from None
        text = one_line(e)
        raise PluginError(f"{plugin.label} raised {type(e).__name__}"
                          + (f": {text}" if text else "")) from e
    if guard.failure:  # caught by the plugin, and it went on
        raise PluginError(f"{plugin.label}: {guard.failure}")
    if observe is not None:
        observe(1, 1, n_evals, X, F)
    return driver.OptimizeResult(X, F, n_evals, plugin.id, variant, dict(given))
