"""What a function reads, for the staleness snapshot (``stale.py``): whether it belongs to a library (its code does
not change while a program runs), the module-level names its code reads, the attributes it reads from the user's
own modules through them (``config.K``), and the values behind those names and its closure cells now."""

from __future__ import annotations

import dis
import functools
import sys
import types
from collections.abc import Mapping
from typing import Any

#: the value of a name, attribute or cell that is not there (compared like any other value: gone is a change)
MISSING = object()
#: top-level packages treated as libraries besides the standard library and anything installed
_LIBRARIES = frozenset({"builtins", "numpy", "casadi", "scipy", "pyrobocop", "matplotlib", "dask", "distributed"})
_GLOBAL_OPS = frozenset({"LOAD_GLOBAL", "LOAD_NAME", "STORE_GLOBAL", "DELETE_GLOBAL"})


@functools.lru_cache(maxsize=256)
def library_package(top: str) -> bool:
    if top in _LIBRARIES or top in sys.stdlib_module_names:
        return True
    path = getattr(sys.modules.get(top), "__file__", None)  # ``__main__`` of a notebook has none: the user's
    return isinstance(path, str) and ("site-packages" in path or "dist-packages" in path)


def library(obj: Any) -> bool:
    """A function or class from a library: its code does not change while a program runs."""
    name = getattr(obj, "__module__", None)
    return not isinstance(name, str) or library_package(name.partition(".")[0])


@functools.lru_cache(maxsize=4096)
def global_names(code: types.CodeType) -> tuple[str, ...]:
    """The module-level names ``code`` (and the code nested in it) reads."""
    names: dict[str, None] = {}
    for ins in dis.get_instructions(code):
        if ins.opname in _GLOBAL_OPS:
            names[ins.argval] = None
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names.update(dict.fromkeys(global_names(const)))
    return tuple(names)


@functools.lru_cache(maxsize=4096)
def attribute_chains(code: types.CodeType) -> tuple[tuple[str, ...], ...]:
    """The ``name.attr.attr`` chains ``code`` (and the code nested in it) reads from module-level names: a
    ``LOAD_GLOBAL`` followed by ``LOAD_ATTR`` / ``LOAD_METHOD``s (``config.K`` of an imported module of the user)."""
    chains: dict[tuple[str, ...], None] = {}
    chain: list[str] = []
    for ins in dis.get_instructions(code):
        if ins.opname in ("LOAD_ATTR", "LOAD_METHOD") and chain:
            chain.append(ins.argval)
            chains[tuple(chain)] = None
        else:
            chain = [ins.argval] if ins.opname == "LOAD_GLOBAL" else []
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            chains.update(dict.fromkeys(attribute_chains(const)))
    return tuple(chains)


def user_module(obj: Any) -> bool:
    return isinstance(obj, types.ModuleType) and not library_package(obj.__name__.partition(".")[0])


def module_chains(function: types.FunctionType, names: tuple[str, ...]) -> tuple[tuple[str, ...], ...]:
    """The chains of ``function`` that read an attribute of a module of the user (``config.K``, ``config.sub.K``
    while ``config.sub`` is such a module too): the values behind them are part of the snapshot. Modules themselves
    are not walked (their whole namespace is not what a solve reads)."""
    out = []
    for chain in attribute_chains(function.__code__):
        if chain[0] not in names:
            continue
        parent = function.__globals__.get(chain[0], MISSING)
        for i, attr in enumerate(chain[1:], start=1):
            if not user_module(parent):
                break
            if i == len(chain) - 1:
                out.append(chain)
            parent = getattr(parent, attr, MISSING)
    return tuple(out)


def lookup(namespace: Mapping[str, Any], chain: tuple[str, ...]) -> Any:
    """The value of ``chain`` (``name.attr...``) from the module namespace ``namespace`` (``MISSING`` if gone)."""
    value = namespace.get(chain[0], MISSING)
    for attr in chain[1:]:
        try:
            value = getattr(value, attr, MISSING)
        except Exception:  # noqa: BLE001 - something else is there now: a change
            return MISSING
    return value


def cell_value(cell: Any) -> Any:
    try:
        return cell.cell_contents
    except ValueError:  # an empty cell
        return MISSING
