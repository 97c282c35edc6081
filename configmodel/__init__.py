"""Typed, frozen configuration validated from its field declarations.

Every configurable value of the project (the world of a scenario, the flight options, the
vehicle and controller, each optimizer's parameters, a study config) is a field of a frozen
dataclass declared with :func:`param`: its default, its domain (a finite range, a set of allowed
values, a length) and what it means.  One mechanism checks them all:

* constructing the dataclass validates every field (:class:`Validated`), so a value that is out
  of its domain can never reach a kernel;
* :func:`build` applies a user's table (a parsed TOML table, keyword options) on top of a base
  instance and turns every mistake into one :class:`ConfigError` line that names the place, the
  field and what is allowed;
* :func:`describe` lists the declarations, for help texts and the documentation.

This package sits below ``planner`` and ``dynamics`` and imports neither, so both can declare
their configuration with it without depending on each other.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
import typing
from collections.abc import Callable, Mapping
from reprlib import Repr
from typing import Any

_REPR = Repr()  # Python 3.11's Repr takes no keywords
_REPR.maxstring, _REPR.maxother, _REPR.maxlong, _REPR.maxlevel = 60, 60, 40, 3
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = 8

__all__ = ["ConfigError", "FieldInfo", "Validated", "build", "describe", "first_line", "like",
           "param", "values"]

_META = "configmodel"


class ConfigError(ValueError):
    """A user's file or value is wrong; the message names the place and the field."""


def param(default: Any = dataclasses.MISSING, *, doc: str, unit: str = "",
          factory: Callable[[], Any] | None = None,
          range: tuple[float, float] | None = None, positive: bool = False,
          choices: tuple | None = None, length: int | None = None,
          max_length: int | None = None,
          check: Callable[[Any], str | None] | None = None) -> Any:
    """Declare a field: its default and its domain.

    ``range`` is inclusive and applies to every number (each component of a vector);
    ``positive`` excludes zero from it.  ``choices`` lists the allowed strings (for a union
    such as ``tuple[float, float, float] | str`` it constrains the string member only).
    ``length`` fixes a tuple's size and ``max_length`` bounds a list of any length (so a
    derived size, such as the number of obstacles, has a declared limit too); ``factory``
    makes a mutable default (a table).
    ``check(value)`` returns a message for a cross-component rule the declaration cannot
    express (for example "must not be the zero vector"), or None.
    """
    meta = {_META: _Domain(doc, unit, range, positive, choices, length, check, max_length)}
    if factory is not None:
        return dataclasses.field(default_factory=factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def like(cls: type, name: str, default: Any = dataclasses.MISSING) -> Any:
    """A field with the domain of ``cls.name`` (declared once, used in two places), with its
    default unless ``default`` is given."""
    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    return dataclasses.field(default=f.default if default is dataclasses.MISSING else default,
                             metadata=f.metadata)


@dataclasses.dataclass(frozen=True)
class _Domain:
    doc: str
    unit: str
    range: tuple[float, float] | None
    positive: bool
    choices: tuple | None
    length: int | None
    check: Callable[[Any], str | None] | None
    max_length: int | None = None


class _Invalid(Exception):
    """One field's value is outside its domain (internal; becomes a ConfigError line).

    ``path`` locates the bad component inside a list (``"[2][1]"``), so the line names it.
    """

    def __init__(self, message: str, path: str = "") -> None:
        super().__init__(message)
        self.path = path


class Validated:
    """Mixin for frozen dataclasses whose fields are declared with :func:`param`.

    Construction validates and normalises every field (an int given for a float becomes a
    float, a list given for a tuple becomes a tuple), then calls :meth:`check` for rules that
    span several fields.
    """

    def __post_init__(self) -> None:
        for f in _declared(type(self)):
            try:
                value = _coerce(f, getattr(self, f.name))
            except _Invalid as e:
                raise ConfigError(f"{f.name}{e.path}: {e}") from None
            object.__setattr__(self, f.name, value)
        problem = self.check()
        if problem:
            raise ConfigError(problem)

    def check(self) -> str | None:
        """A message when the fields together are inconsistent (override), else None."""
        return None


@dataclasses.dataclass(frozen=True)
class _Field:
    name: str
    hint: Any
    domain: _Domain


@functools.cache
def _declared(cls: type) -> tuple[_Field, ...]:
    """The fields declared with :func:`param` (the configurable ones); plain dataclass fields
    are internal: not settable from a table and not validated."""
    hints = typing.get_type_hints(cls)
    return tuple(_Field(f.name, hints[f.name], f.metadata[_META])
                 for f in dataclasses.fields(cls) if _META in f.metadata)


def _where(where: str, prefix: str, name: str) -> str:
    return f"{where}: {prefix}{name}" if where else f"{prefix}{name}"


def build(cls: type, table: Any, where: str = "", *, base: Any = None, prefix: str = "",
          kind: str = "field") -> Any:
    """``base`` (default: ``cls()``) with the entries of ``table`` applied, validated.

    Every mistake is one ConfigError: ``"<where>: <prefix><name>: <what is wrong>"``, e.g.
    ``"configs/x.toml: world.radius_km: must be > 0, got -1"``.  An unknown key names the
    known ones (``kind`` says what they are: "field", "parameter", "option").
    """
    if not isinstance(table, Mapping):
        head = f"{where}: {prefix.rstrip('.')}" if where or prefix else "value"
        raise ConfigError(f"{head}: expected a table, got {_short(table)}")
    by_name = {f.name: f for f in _declared(cls)}
    unknown = sorted(set(table) - set(by_name), key=str)
    if unknown:
        raise ConfigError(f"{_where(where, prefix, str(unknown[0]))}: unknown {kind} "
                          f"(known: {', '.join(by_name)})")
    if base is None:
        required = [f.name for f in dataclasses.fields(cls)
                    if f.name in by_name and f.default is dataclasses.MISSING
                    and f.default_factory is dataclasses.MISSING]
        missing = [name for name in required if name not in table]
        if missing:
            raise ConfigError(f"{_where(where, prefix, missing[0])}: missing {kind}")
    given = {}
    for name, value in table.items():
        try:
            given[name] = _coerce(by_name[name], value)
        except _Invalid as e:
            raise ConfigError(f"{_where(where, prefix, name)}{e.path}: {e}") from None
    try:
        return dataclasses.replace(base, **given) if base is not None else cls(**given)
    except ConfigError as e:
        raise ConfigError(f"{where}: {prefix}{e}" if where else f"{prefix}{e}") from None


def values(obj: Any) -> dict[str, Any]:
    """The fields of a configuration instance as a plain dict (tuples as lists: JSON-ready)."""
    return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}


def _plain(v: Any) -> Any:
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return values(v)
    return v


# ---------------------------------------------------------------------------------------------
# coercion: one function per kind of annotation


def _coerce(f: _Field, value: Any) -> Any:
    d = f.domain
    out = _as_type(f.hint, value, d)
    if d.check is not None and out is not None:
        problem = d.check(out)
        if problem:
            raise _Invalid(problem)
    return out


def _as_type(hint: Any, value: Any, d: _Domain) -> Any:
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        members = typing.get_args(hint)
        if value is None and type(None) in members:
            return None
        problems = []
        for member in members:
            if member is type(None):
                continue
            try:
                return _as_type(member, value, d)
            except _Invalid as e:
                problems.append(e)
        if len(problems) == 1:  # X | None: the one member's message, with its path
            raise problems[0]
        raise _Invalid(" or ".join(dict.fromkeys(map(str, problems))))
    if origin is tuple:
        return _as_tuple(hint, value, d)
    if hint is dict or origin is dict:  # a sub-table, validated by its own model later
        if not isinstance(value, Mapping):
            raise _Invalid(f"expected a table, got {_short(value)}")
        return dict(value)
    if hint is bool:
        if not isinstance(value, bool):
            raise _Invalid(f"expected true or false, got {_short(value)}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _Invalid(f"expected an integer, got {_short(value)}")
        return int(_in_range(value, d))
    if hint is float:
        return _number(value, d)
    if hint is str:
        if not isinstance(value, str):
            raise _Invalid(f"expected a string, got {_short(value)}")
        if d.choices is not None and value not in d.choices:
            raise _Invalid(f"{_short(value)} is not allowed (allowed: "
                           f"{', '.join(map(str, d.choices))})")
        return value
    if isinstance(hint, type):  # a configuration object, e.g. QuadParams
        if not isinstance(value, hint):
            raise _Invalid(f"expected a {hint.__name__}, got {type(value).__name__}")
        return value
    raise TypeError(f"configmodel cannot validate the annotation {hint!r}")  # a declaration bug


def _number(value: Any, d: _Domain) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _Invalid(f"expected a number, got {_short(value)}")
    try:
        x = float(value)
    except OverflowError:
        raise _Invalid(f"{_short(value)} is too large") from None
    if not math.isfinite(x):
        raise _Invalid(f"{_short(value)} is not finite")
    return _in_range(x, d, value)


def _in_range(x: float, d: _Domain, given: Any = None) -> float:
    shown = x if given is None else given
    if d.positive and not x > 0:
        raise _Invalid(f"must be > 0, got {_short(shown)}")
    if d.range is not None and not d.range[0] <= x <= d.range[1]:
        raise _Invalid(f"must be in {_range_text(d)}, got {_short(shown)}")
    return x


def _as_tuple(hint: Any, value: Any, d: _Domain) -> tuple:
    if hasattr(value, "tolist") and not isinstance(value, str):  # a numpy array
        value = value.tolist()
        value = value if isinstance(value, list) else [value]
    args = typing.get_args(hint)
    variable = len(args) == 2 and args[1] is Ellipsis
    if variable and isinstance(args[0], type) and isinstance(value, args[0]) \
            and not isinstance(value, bool):
        value = [value]  # one value where a list of any length is expected
    if isinstance(value, str) or not isinstance(value, list | tuple):
        raise _Invalid(f"expected a list, got {_short(value)}")
    if variable:
        element, n = args[0], d.length
    else:
        element, n = (args[0] if args else float), len(args)
    if n is not None and len(value) != n:
        raise _Invalid(f"expected {n} values, got {len(value)} ({_short(value)})")
    if d.max_length is not None and len(value) > d.max_length:
        raise _Invalid(f"at most {d.max_length} values, got {len(value)}")
    out = []
    for i, x in enumerate(value):
        try:
            out.append(_as_type(element, x, d))
        except _Invalid as e:
            raise _Invalid(str(e), f"[{i}]{e.path}") from None
    return tuple(out)


# ---------------------------------------------------------------------------------------------
# description, for help texts and docs


@dataclasses.dataclass(frozen=True)
class FieldInfo:
    name: str
    type: str
    default: Any
    domain: str
    unit: str
    doc: str


def describe(cls: type) -> list[FieldInfo]:
    """One entry per declared field of ``cls``: type, default, domain, unit and meaning."""
    defaults = {f.name: f.default for f in dataclasses.fields(cls)}
    out = []
    for f in _declared(cls):
        default = defaults[f.name]
        hint = getattr(f.hint, "__name__", None) if isinstance(f.hint, type) else None
        out.append(FieldInfo(f.name, hint or str(f.hint).replace("typing.", ""),
                             None if default is dataclasses.MISSING else _plain(default),
                             _domain_text(f.domain), f.domain.unit, f.domain.doc))
    return out


def _domain_text(d: _Domain) -> str:
    parts = []
    if d.range is not None:
        parts.append(_range_text(d))
    elif d.positive:
        parts.append("> 0")
    if d.choices is not None:
        parts.append(" | ".join(map(str, d.choices)))
    if d.length is not None:
        parts.append(f"{d.length} values")
    if d.max_length is not None:
        parts.append(f"at most {d.max_length} values")
    return "; ".join(parts)


def first_line(e: BaseException, limit: int = 200) -> str:
    """An exception as one line: its message's first line (at most ``limit`` characters), or
    its type when it has no message; what a one-line refusal quotes of a lower layer's error."""
    text = str(e).strip()
    return text.splitlines()[0][:limit] if text else type(e).__name__


def _short(value: Any, limit: int = 60) -> str:
    """``repr(value)`` cut to ``limit`` characters: a message stays one readable line whatever a
    hostile file holds (a megabyte string, a list of a million numbers)."""
    text = _REPR.repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _range_text(d: _Domain) -> str:
    low = "(" if d.positive and d.range[0] <= 0 else "["
    return f"{low}{d.range[0]:g}, {d.range[1]:g}]"
