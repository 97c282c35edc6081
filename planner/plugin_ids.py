"""Store ids of user optimizers (docs/plugins.md section 2): pure string rules, no import.

A config names an algorithm three ways: a built-in id (``momvo``), a plugin spec
``"package.module:function"``, or the name of an entry point of the group ``quadmvo.optimizers``
(``mu-lambda``).  The store path is ``algorithm=<id>``, so every name has one path-safe id:
a built-in or entry-point name is its own id, a spec is spelled with ``-`` for ``.`` and ``--``
for ``:`` (``examples.plugins.mu_lambda:optimize`` -> ``examples-plugins-mu_lambda--optimize``).
Python names hold no ``-``, so the spelling is one-to-one and :func:`spec_of` undoes it; an
entry-point name may not hold ``--``, so the two kinds of id never meet.

This module sits outside ``planner.optimizers`` so that ``analysis`` (the inventory) can map a
manifest's names to store ids without importing the optimizers.
"""

from __future__ import annotations

import re

_NAME = r"[A-Za-z_][A-Za-z0-9_]*"
SPEC = re.compile(rf"{_NAME}(?:\.{_NAME})*:{_NAME}(?:\.{_NAME})*")
SPEC_ID = re.compile(rf"{_NAME}(?:-{_NAME})*--{_NAME}(?:-{_NAME})*")
PATH_SAFE = re.compile(r"[A-Za-z0-9_-]+")


def is_spec(name: str) -> bool:
    """Whether ``name`` is written as ``module:function`` (a well-formed one or not)."""
    return ":" in name


def spec_problem(name: str) -> str | None:
    """Why ``name`` is not a usable spec or entry-point name, or None when it is."""
    if is_spec(name):
        if not SPEC.fullmatch(name):
            return (f"{name!r} is not a plugin spec 'package.module:function' (ASCII Python "
                    "names separated by '.', one ':')")
        return None
    if not PATH_SAFE.fullmatch(name) or "--" in name:
        return (f"{name!r} is neither a plugin spec 'package.module:function' nor a path-safe "
                "name (letters, digits, _ and -, no '--')")
    return None


def algorithm_id(name: str) -> str:
    """The store id of a config's algorithm name (module docstring); the identity for a
    built-in or entry-point name."""
    if not is_spec(name):
        return name
    module, _, attr = name.partition(":")
    return module.replace(".", "-") + "--" + attr.replace(".", "-")


def spec_of(aid: str) -> str | None:
    """The spec a store id spells, or None when the id is a built-in or entry-point name."""
    if not SPEC_ID.fullmatch(aid):
        return None
    module, _, attr = aid.partition("--")
    return module.replace("-", ".") + ":" + attr.replace("-", ".")
