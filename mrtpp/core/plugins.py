"""Plug-in registries: each extension point maps names to ``module:attr`` targets, imported only when used.

A registry holds the package's own entries (:mod:`mrtpp.core.registry`, one line each) and adds, when a
name is first looked up (never when a module is imported):

1. the packaging entry points of its group (``[project.entry-points."mrtpp.solvers"]`` in a plug-in's
   ``pyproject.toml``, read with :mod:`importlib.metadata`);
2. the entries of its environment variable, ``name=module:attr`` separated by commas
   (``MRTPP_SOLVERS="mine=my_package.module:MySolver"``).

A later entry of the same name replaces an earlier one: the environment wins over an entry point, which
wins over the package's own. A malformed entry (not ``name=module:attr``) is one :class:`InputError`,
whichever registry it is in; the command line shows it as one line and exits with code 2.
"""

from __future__ import annotations

import importlib
import os
import re
from dataclasses import dataclass
from functools import lru_cache
from importlib import metadata
from typing import Any

from mrtpp.core.errors import InputError

_TARGET = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*:[A-Za-z_]\w*$")
"""``module:attr``: a dotted module path and one attribute name."""


def checked_target(target: str, where: str, item: str) -> str:
    """``target`` if it is ``module:attr``, else the one-line :class:`InputError` of a malformed entry.

    ``where`` names the entry's origin (the environment variable, the entry point's group) and ``item``
    the entry as written there.
    """
    target = target.strip()
    if not _TARGET.match(target):
        raise InputError(f"{where}: entry '{item}' is not name=module:attr")
    return target


def environment_entries(variable: str) -> dict[str, str]:
    """The ``name=module:attr`` entries of environment variable ``variable`` (comma-separated), in order."""
    entries = {}
    for item in os.environ.get(variable, "").split(","):
        item = item.strip()
        if not item:
            continue
        name, sep, target = item.partition("=")
        if not sep or not name.strip():
            raise InputError(f"{variable}: entry '{item}' is not name=module:attr")
        entries[name.strip()] = checked_target(target, variable, item)
    return entries


@lru_cache(maxsize=None)
def _entry_points(group: str) -> tuple[tuple[str, str], ...]:
    """``(name, value)`` of every installed entry point of ``group``, read once per process."""
    return tuple((point.name, point.value) for point in metadata.entry_points(group=group))


def entry_point_entries(group: str) -> dict[str, str]:
    """The entry points of ``group`` as ``name -> module:attr``, in the order the environment lists them."""
    return {name: checked_target(value, f"entry point group {group}", f"{name} = {value}")
            for name, value in _entry_points(group)}


@dataclass(frozen=True)
class Registry:
    """One extension point: names resolved lazily to the objects they stand for.

    Attributes
    ----------
    noun : what an entry is, for messages (``solver``, ``instance source``).
    builtin : the package's own entries, ``name -> module:attr`` (the dict itself, so an entry added to
        it is seen at once).
    variable : the environment variable of plug-ins (``MRTPP_SOLVERS``).
    group : the entry-point group of plug-ins (``mrtpp.solvers``).
    """

    noun: str
    builtin: dict[str, str]
    variable: str
    group: str

    def table(self) -> dict[str, str]:
        """Every entry, ``name -> module:attr``: the package's own, then entry points, then the environment's."""
        return {**self.builtin, **entry_point_entries(self.group), **environment_entries(self.variable)}

    def names(self) -> list[str]:
        """Every registered name, in the order of :meth:`table`."""
        return list(self.table())

    def __contains__(self, name: object) -> bool:
        return name in self.table()

    def load(self, name: str) -> Any:
        """The object registered as ``name``, imported now.

        Raises
        ------
        InputError
            ``name`` is not registered (the message lists the known names), its module cannot be
            imported or has no such attribute, or an entry is malformed.
        """
        table = self.table()
        try:
            target = table[name]
        except KeyError:
            raise InputError(f"unknown {self.noun} '{name}' (known: {', '.join(sorted(table))})") from None
        return resolve(target, f"{self.noun} '{name}'")

    def loaded(self) -> dict[str, Any]:
        """Every entry imported, in the order of :meth:`table`."""
        return {name: resolve(target, f"{self.noun} '{name}'") for name, target in self.table().items()}


def resolve(target: str, what: str) -> Any:
    """The attribute ``target`` (``module:attr``) names; :class:`InputError` naming ``what`` if it cannot load."""
    module_name, _, attr = target.partition(":")
    try:
        return getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError) as err:
        raise InputError(f"{what}: cannot load {target} ({err})") from None
