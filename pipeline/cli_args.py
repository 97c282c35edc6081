"""The command line's arguments, generated from each command's options dataclass.

A command's options are one frozen :class:`configmodel.Validated` dataclass; each field is
declared once, with :func:`arg` (``configmodel.param`` plus where it goes on the command line),
and that declaration gives everything: the argparse argument (flag or positional, its type,
``nargs``, choices, default), its ``--help`` line (the doc, the default, the domain and unit)
and the check of the value (range, choices), whose mistake is one line naming the option
("--max-rows: must be in [0, 1e+06], got -1").

How a field becomes an argument:

* ``bool`` (default False): a ``--flag`` that is off unless given;
* ``int`` / ``float`` (``| None`` when it has no default): ``--name N``, parsed by argparse, so
  a word where a number belongs is argparse's usage error, then checked against the domain;
* ``str``: ``--name VALUE``; with ``choices`` argparse lists and checks them;
* ``tuple[str, ...]``: one or more values (``nargs="+"``);
* ``positional=True``: a positional argument, optional (``nargs="?"``) when it has a default.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import types
import typing
from typing import Any

from configmodel import ConfigError, build, describe, param

_CLI = "pipeline.cli"  # the field metadata key of :func:`arg`


def arg(default: Any = dataclasses.MISSING, *, doc: str, positional: bool = False,
        **domain: Any) -> Any:
    """A command-line option: ``configmodel.param(default, doc=doc, **domain)``, and
    ``positional`` for an argument given by its place rather than by ``--name``."""
    f = param(default, doc=doc, **domain)
    return dataclasses.field(default=f.default, metadata={**f.metadata,
                                                          _CLI: {"positional": positional}})


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def _scalar(hint: Any) -> tuple[Any, bool]:
    """The annotation without ``| None``, and whether it is a list (``tuple[X, ...]``)."""
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        (hint,) = [m for m in typing.get_args(hint) if m is not type(None)]
    if typing.get_origin(hint) is tuple:
        return typing.get_args(hint)[0], True
    return hint, False


def _help(info, hint: Any) -> str:
    """The doc, then what the declaration adds: the default and the domain with its unit."""
    extra = []
    if hint is not bool and info.default is not None:
        extra.append(f"default {info.default}")
    if info.domain and hint in (int, float):
        extra.append(f"range {info.domain}{' ' + info.unit if info.unit else ''}")
    text = info.doc + (f" ({'; '.join(extra)})" if extra else "")
    return text.replace("%", "%%")  # argparse formats help texts with %


def add_arguments(parser: argparse.ArgumentParser, cls: type) -> None:
    """One argparse argument per field of ``cls`` declared with :func:`arg`."""
    hints = typing.get_type_hints(cls)
    infos = {i.name: i for i in describe(cls)}
    for f in dataclasses.fields(cls):
        if _CLI not in f.metadata:
            continue
        info, positional = infos[f.name], f.metadata[_CLI]["positional"]
        kind, many = _scalar(hints[f.name])
        required = f.default is dataclasses.MISSING
        kw: dict[str, Any] = {"help": _help(info, kind)}
        if kind is bool:
            kw["action"] = "store_true"
        else:
            if kind in (int, float):
                kw["type"] = kind
            choices = f.metadata["configmodel"].choices  # param's declaration (configmodel)
            if choices is not None:
                kw["choices"] = list(choices)
            if many:
                kw["nargs"] = "+"
            elif positional and not required:
                kw["nargs"] = "?"
            if not required:
                kw["default"] = f.default
        if positional:
            parser.add_argument(f.name, **kw)
        else:
            parser.add_argument(_flag(f.name), dest=f.name, **kw)


def options(cls: type, args: argparse.Namespace) -> Any:
    """The options of ``cls`` from the parsed arguments, validated; a value outside its
    domain is one ConfigError line naming the option as the user typed it."""
    given = {f.name: getattr(args, f.name) for f in describe(cls)}
    try:
        return build(cls, given, kind="option")
    except ConfigError as e:  # "max_rows: ..." -> "--max-rows: ..."
        name, _, rest = str(e).partition(": ")
        field = next((f for f in dataclasses.fields(cls) if f.name == name), None)
        positional = field is not None and field.metadata.get(_CLI, {}).get("positional")
        raise ConfigError(f"{name if positional else _flag(name)}: {rest}") from None


class Parser(argparse.ArgumentParser):
    """argparse, but a usage mistake is one line like every other refusal."""

    def error(self, message: str):
        print(f"error: {self.prog}: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)
