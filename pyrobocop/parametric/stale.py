"""What a compiled NLP baked in from the problem object, checked before every re-solve.

A compiled NLP holds, as constants, whatever the problem's methods read while they were traced or evaluated:
numbers on the instance or its classes, lists and dicts (and the objects inside them), nested objects, numpy arrays,
the methods themselves and the module-level values they use. A change to any of these after ``compile`` would be
ignored by a re-solve, so ``Fingerprint.check`` raises ``StaleCompiledProblem`` naming what changed.

The snapshot does not list types. At compile time it walks everything reachable from the problem object:

* objects with a ``__dict__`` or ``__slots__`` (the problem, nested objects, dataclasses): their type and every
  attribute; the problem's declared runtime attributes (``protocol/declared.py``) are excluded, they change
  legitimately;
* classes: the problem's classes through the MRO and the classes of the objects it reaches, each class's own
  attributes (numbers, lists, functions, properties); classes from libraries (the standard library, installed
  packages, pyrobocop's own modules other than the problem's classes) are compared by identity;
* containers (sequences, mappings and sets, builtin or registered with ``collections.abc``): their entries;
* numpy arrays: shape, dtype and a copy of their bytes (object arrays: their entries);
* functions and bound methods (a method replaced on the class, a function set on the instance): their code,
  defaults, closure cells and the module-level names their code reads (``LOAD_GLOBAL``, also in nested code such as
  comprehensions) and the attributes it reads from the user's own modules through them (``config.K`` after
  ``import config``), for functions outside the libraries (``reads.py`` finds those names); library functions
  are compared by identity;
* immutable values (numbers, strings, bytes, ``None``) by value.

Modules are compared by identity and not walked (only the attributes a walked function reads from a user's module
by name, as above; ``self.config.K`` with a module kept on the instance is not seen), as are pyrobocop's own solver
objects (``_compared_by_identity``: a compiled problem, a controller, a plant, a solver, a lean result) that a
problem may keep. Objects that keep their state outside Python and expose neither
``__dict__`` nor ``__slots__`` (CasADi matrices and functions, other C extension objects) are compared by identity:
an in-place change inside them is not seen.

Size: the walk stops at ``MAX_OBJECTS`` objects and ``MAX_ARRAY_BYTES`` bytes of array copies; what lies beyond is
compared by identity only, and compiling logs a warning naming where the walk stopped.

Cost per re-solve: every walked container, object, class and function is one entry of a flat list whose check
compares the ``id``s of its current entries with the kept ones in C (``list(map(id, ...))``) and arrays by their
bytes. Only when an entry differs is the structure compared in full from the problem object down (an equal value
put back, a cycle, an unreachable old object that changed): equal means the snapshot is taken again, different
raises. ``get_info()`` is called and compared too (sizes and grid).
"""

from __future__ import annotations

import functools
import logging
import numbers
import operator
import re
import types
from collections.abc import Mapping, Sequence, Set
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import StaleCompiledProblem
from .reads import MISSING, cell_value, global_names, library, lookup, module_chains

log = logging.getLogger("pyrobocop")

#: the walk stops after this many objects (containers, objects, classes, functions, arrays)
MAX_OBJECTS = 20_000
#: and after copying this many bytes of arrays
MAX_ARRAY_BYTES = 64 * 2 ** 20

_ATOMS = (type(None), bool, int, float, complex, str, bytes, range, slice, type(Ellipsis), np.generic,
          type(NotImplemented))
#: objects whose state is a few read-only attributes (their children are walked, they cannot change themselves)
_WRAPPERS: dict[type, tuple[str, ...]] = {types.MethodType: ("__func__", "__self__"), staticmethod: ("__func__",),
                                          classmethod: ("__func__",), property: ("fget", "fset", "fdel"),
                                          functools.partial: ("func", "args", "keywords")}
#: functions whose module-level names are not followed: they do not run in a solve of an existing instance
_SETUP = frozenset({"__init__", "__new__", "__post_init__", "__init_subclass__", "__repr__", "__str__", "__del__",
                    "__set_name__", "__class_getitem__"})
#: class entries that do not change what a solve computes
_CLASS_IGNORED = frozenset({"__dict__", "__weakref__", "__doc__", "__module__", "__qualname__", "__annotations__",
                            "__firstlineno__", "__static_attributes__"})
#: walked nodes that cannot change themselves (only their children can): no entry in the per-solve check
_IMMUTABLE = frozenset({"wrap", "tuple"})


def _slots(cls: type) -> tuple[str, ...]:
    names: list[str] = []
    for klass in cls.__mro__:
        slots = vars(klass).get("__slots__", ())
        for name in ((slots,) if isinstance(slots, str) else slots):
            if name not in ("__dict__", "__weakref__") and name not in names:
                names.append(name)
    return tuple(names)


def _attributes(obj: Any, exclude: frozenset[str]) -> dict[str, Any] | None:
    """The instance attributes of ``obj`` (``__dict__`` entries and slots), None when it has neither."""
    own = getattr(obj, "__dict__", None)
    slots = _slots(type(obj))
    if not isinstance(own, dict) and not slots:
        return None
    out = {k: v for k, v in own.items() if k not in exclude} if isinstance(own, dict) else {}
    for name in slots:
        out[name] = getattr(obj, name, MISSING)
    return out


def _entries(obj: Any) -> tuple[str, Any] | None:
    """``(kind, entries)`` of a container: ``("seq", list)``, ``("map", dict)`` or ``("set", frozenset)``."""
    if isinstance(obj, (list, tuple)):
        return "seq", list(obj)
    if isinstance(obj, dict):
        return "map", dict(obj)
    if isinstance(obj, (set, frozenset)):
        return "set", frozenset(obj)
    if isinstance(obj, (str, bytes, bytearray, memoryview, np.ndarray)):
        return None
    try:
        if isinstance(obj, Mapping):
            return "map", dict(obj.items())
        if isinstance(obj, Sequence):
            return "seq", list(obj)
        if isinstance(obj, Set):
            return "set", frozenset(obj)
    except Exception:  # noqa: BLE001 - a container that cannot be read is compared by identity
        return None
    return None


def _by_value(value: Any) -> bool:
    """``==`` on ``value`` is as strict as identity for the check: an immutable value, or an object whose type
    keeps ``object.__eq__`` (functions, classes, most objects). Containers, arrays and objects with their own
    ``__eq__`` are compared by id: an equal copy put in their place is a new object the snapshot has not walked."""
    return isinstance(value, (*_ATOMS, types.ModuleType)) or type(value).__eq__ is object.__eq__


def _items(keys: list[Any]) -> Any:
    """A function returning the values of ``keys`` of a mapping as a tuple, in one C call."""
    if not keys:
        return lambda d: ()
    if len(keys) == 1:
        key = keys[0]
        return lambda d: (d[key],)
    return operator.itemgetter(*keys)


def _mapping_probe(own: Mapping[Any, Any], exclude: frozenset[str]) -> Any:
    """The check of an attribute dict or a dict: its size, the values compared by value (``_by_value``) and the
    ids of the others; excluded names are left out. A key removed raises ``KeyError`` (the check then compares in
    full); one added changes the size."""
    values = [k for k, v in own.items() if k not in exclude and _by_value(v)]
    ids = [k for k, v in own.items() if k not in exclude and not _by_value(v)]
    by_value = _items(values)
    if not ids:
        return lambda d: (len(d), by_value(d))
    if len(ids) == 1:
        key = ids[0]
        return lambda d: (len(d), by_value(d), id(d[key]))
    by_id = _items(ids)
    return lambda d: (len(d), by_value(d), list(map(id, by_id(d))))


def _mapping_source(get: str, own: Mapping[Any, Any], exclude: frozenset[str], i: int, ns: dict[str, Any]) -> str:
    """Source for ``_checker``: the mapping ``get`` evaluates to (bound to ``d{i}`` on first use) has the size, the
    values compared by value and the ids of the others that ``own`` has now (kept in ``ns``); excluded names are
    left out. A key removed raises ``KeyError`` (the check then compares in full); one added changes the size."""
    values = [k for k, v in own.items() if k not in exclude and _by_value(v)]
    ids = [k for k, v in own.items() if k not in exclude and not _by_value(v)]
    ns[f"n{i}"], ns[f"g{i}"], ns[f"v{i}"] = len(own), _items(values), _items(values)(own)
    d = f"d{i}"
    parts = [f"_len({d} := {get}) == n{i}", f"g{i}({d}) == v{i}"]
    if ids:
        ns[f"h{i}"], ns[f"w{i}"] = _items(ids), list(map(id, _items(ids)(own)))
        parts.append(f"_list(_map(_id, h{i}({d}))) == w{i}")
    return " and ".join(parts)


def _sequence_probe(items: Sequence[Any]) -> Any:
    if all(map(_by_value, items)):
        return lambda s: tuple(s)
    return lambda s: list(map(id, s))


class _Node:
    """One walked object: ``ref`` as it is, what it held at the snapshot (``kept``: the children by reference), and
    ``ids``: what ``probe`` returned then (the per-solve check compares them)."""

    __slots__ = ("ref", "kind", "kept", "ids", "extra", "probe")

    def __init__(self, ref: Any, kind: str, kept: Any, extra: Any = ()) -> None:
        self.ref, self.kind, self.kept, self.extra = ref, kind, kept, extra
        self.probe = self._probe()
        self.ids = self.probe()

    def _probe(self) -> Any:
        """A function of no arguments returning the node's current ids, specialised per kind (the check runs
        between millisecond solves: one call per node, values read in C)."""
        kind, ref = self.kind, self.ref
        if kind == "array":
            if self.kept is None:
                return lambda a=ref: (a.shape, a.dtype, a.tobytes())
            return lambda a=ref: (a.shape, a.dtype, list(map(id, a.flat)))
        if kind == "bytes":
            return lambda b=ref: bytes(b)
        if kind in ("seq", "tuple"):
            seq = _sequence_probe(self.kept)
            return lambda s=ref: seq(s)
        if kind == "map":
            mapping = _mapping_probe(self.kept, frozenset())
            return lambda d=ref: mapping(d) if type(d) is dict else mapping(dict(d.items()))
        if kind == "set":
            return lambda s=ref: frozenset(s)
        if kind == "class":
            mapping, mro = _mapping_probe(vars(ref), self.extra), ref.__mro__
            return lambda c=ref: c.__mro__ is mro and mapping(vars(c))
        if kind == "function":
            names, chains = self.extra
            if chains:
                return lambda f=ref: (f.__code__, f.__defaults__, f.__kwdefaults__,
                                      list(map(id, map(cell_value, f.__closure__ or ()))),
                                      list(map(id, map(f.__globals__.get, names))),
                                      [id(lookup(f.__globals__, c)) for c in chains])
            return lambda f=ref: (f.__code__, f.__defaults__, f.__kwdefaults__,
                                  list(map(id, map(cell_value, f.__closure__ or ()))),
                                  list(map(id, map(f.__globals__.get, names))))
        if kind == "object":
            exclude, slots, contents = self.extra
            own = getattr(ref, "__dict__", None)
            mapping = _mapping_probe(own, exclude) if isinstance(own, dict) else None
            if contents is None and not slots and mapping is not None:
                return lambda o=ref: (type(o), mapping(o.__dict__))
            entries = None if contents is None else _sequence_probe(
                list(self.kept[2][1].values()) if contents == "map" else self.kept[2][1])

            def probe(o=ref):
                d = getattr(o, "__dict__", None)
                return (type(o), None if mapping is None else mapping(d),
                        [id(getattr(o, s, MISSING)) for s in slots],
                        None if entries is None else entries(_entries(o)[1].values() if contents == "map"
                                                             else _entries(o)[1]))
            return probe
        return lambda: None  # "wrap": read-only attributes

    def source(self, i: int, ns: dict[str, Any]) -> str:
        """This node's check as one expression (``r{i}`` is ``ref``; names it needs go into ``ns``) for the common
        kinds, else a call of ``probe`` compared with ``ids``."""
        kind, ref = self.kind, self.ref
        ns[f"r{i}"] = ref
        if kind == "array" and self.kept is None:
            ns[f"s{i}"], ns[f"t{i}"], ns[f"b{i}"] = self.ids
            return f"r{i}.tobytes() == b{i} and r{i}.shape == s{i} and r{i}.dtype == t{i}"
        if kind == "map" and type(ref) is dict:
            return _mapping_source(f"r{i}", ref, frozenset(), i, ns)
        if kind == "class":
            ns[f"m{i}"] = ref.__mro__
            return f"r{i}.__mro__ is m{i} and " + _mapping_source(f"_vars(r{i})", vars(ref), self.extra, i, ns)
        if kind == "object" and self.extra[1:] == ((), None) and isinstance(getattr(ref, "__dict__", None), dict):
            ns[f"c{i}"] = type(ref)
            return f"_type(r{i}) is c{i} and " + _mapping_source(f"r{i}.__dict__", ref.__dict__, self.extra[0], i, ns)
        ns[f"p{i}"], ns[f"k{i}"] = self.probe, self.ids
        return f"p{i}() == k{i}"


def _checker(order: tuple[_Node, ...]) -> Any:
    """One function checking every node of ``order`` (True: nothing moved): the nodes' checks written out as one
    expression each, so a re-solve makes one Python call for the whole snapshot."""
    ns: dict[str, Any] = {"_len": len, "_type": type, "_vars": vars, "_list": list, "_map": map, "_id": id}
    lines = ["def check():"]
    lines += [f"    if not ({node.source(i, ns)}):\n        return False" for i, node in enumerate(order)]
    lines.append("    return True")
    exec(compile("\n".join(lines), "<staleness check>", "exec"), ns)  # noqa: S102 - source built above
    return ns["check"]


@dataclass(frozen=True, eq=False)
class _Graph:
    """Everything reachable from ``root`` at the snapshot: ``nodes`` by the id of their object, ``order`` the ones
    the per-solve check compares."""

    root: Any
    exclude: frozenset[str]
    nodes: dict[int, _Node]
    order: tuple[_Node, ...]
    truncated: str | None
    check: Any  # () -> bool: nothing in ``order`` moved (``_checker``)


def _walk(root: Any, exclude: frozenset[str]) -> _Graph:
    nodes: dict[int, _Node] = {}
    budget = {"objects": MAX_OBJECTS, "bytes": MAX_ARRAY_BYTES}
    truncated: list[str] = []
    # (object, path, mode): "root" the problem, "own" its classes (walked even from a library), "" the rest
    stack: list[tuple[Any, str, str]] = [(root, type(root).__name__, "root")]
    while stack:
        obj, path, mode = stack.pop()
        if id(obj) in nodes or isinstance(obj, (*_ATOMS, types.ModuleType)):
            continue
        if budget["objects"] <= 0:
            truncated.append(path)
            break
        node = _node(obj, exclude if mode in ("root", "own") else frozenset(), mode, budget, truncated, path)
        if node is None:
            continue
        budget["objects"] -= 1
        nodes[id(obj)] = node
        own = mode in ("root", "own") and node.kind in ("object", "class")
        for suffix, child, is_class in reversed(list(_children(node))):
            stack.append((child, path + suffix, "own" if own and is_class else ""))
    if truncated:
        log.warning("%s: the staleness check of its compiled problem stops at %d objects / %d MB of arrays (at %s); "
                    "objects beyond are compared by identity only, changes inside them are not detected",
                    type(root).__name__, MAX_OBJECTS, MAX_ARRAY_BYTES // 2 ** 20, truncated[0])
    order = tuple(n for n in nodes.values() if n.kind not in _IMMUTABLE)
    return _Graph(root=root, exclude=exclude, nodes=nodes, order=order, truncated=truncated[0] if truncated else None,
                  check=_checker(order))


def _node(obj: Any, exclude: frozenset[str], mode: str, budget: dict[str, int], truncated: list[str],
          path: str) -> _Node | None:
    if isinstance(obj, type):
        if mode != "own" and library(obj):
            return None
        exclude = exclude | _CLASS_IGNORED
        return _Node(obj, "class", {k: v for k, v in vars(obj).items() if k not in exclude}, extra=exclude)
    if isinstance(obj, types.FunctionType):
        if library(obj):
            return None
        names = () if obj.__name__ in _SETUP else global_names(obj.__code__)
        chains = module_chains(obj, names)
        return _Node(obj, "function", (obj.__code__, obj.__defaults__, obj.__kwdefaults__,
                                       tuple(map(cell_value, obj.__closure__ or ())),
                                       tuple(map(obj.__globals__.get, names)),
                                       tuple(lookup(obj.__globals__, c) for c in chains)), extra=(names, chains))
    if getattr(type(obj), "_compared_by_identity", False) and mode != "root":
        return None  # pyrobocop's own solver objects (a problem may keep its compiled problem or controller)
    wrapped = _WRAPPERS.get(type(obj))
    if wrapped is not None:
        return _Node(obj, "wrap", tuple(getattr(obj, a, None) for a in wrapped), extra=wrapped)
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind == "O":
            return _Node(obj, "array", list(obj.flat))
        if obj.nbytes > budget["bytes"]:
            truncated.append(path)  # beyond the cap: by identity
            return None
        budget["bytes"] -= obj.nbytes
        return _Node(obj, "array", None)
    if isinstance(obj, bytearray):
        return _Node(obj, "bytes", None)
    contents = _entries(obj)
    attrs = _attributes(obj, exclude)
    if contents is not None and not attrs and type(obj) in (list, tuple, dict, set, frozenset):
        kind, kept = contents
        return _Node(obj, "tuple" if type(obj) in (tuple, frozenset) and kind == "seq" else kind, kept)
    if attrs is None and contents is None:
        return None  # opaque: compared by identity
    slots = _slots(type(obj))
    return _Node(obj, "object", (type(obj), attrs or {}, contents),
                 extra=(exclude, slots, None if contents is None else contents[0]))


def _children(node: _Node):
    """(path suffix, child, is a class of the object) of every child of ``node`` the walk follows."""
    kind, kept = node.kind, node.kept
    if kind == "array":
        if kept is not None:
            yield from ((f"[{i}]", v, False) for i, v in enumerate(kept))
    elif kind in ("seq", "tuple"):
        yield from ((f"[{i}]", v, False) for i, v in enumerate(kept))
    elif kind == "map":
        for k, v in kept.items():
            yield f"[{k!r}]", k, False
            yield f"[{k!r}]", v, False
    elif kind == "set":
        yield from (("{...}", v, False) for v in kept)
    elif kind == "object":
        cls, attrs, contents = kept
        yield "", cls, True
        yield from ((f".{k}", v, False) for k, v in attrs.items())
        if contents is not None:
            entries = contents[1].items() if contents[0] == "map" else enumerate(contents[1])
            yield from ((f"[{k!r}]", v, False) for k, v in entries)
    elif kind == "class":
        name = node.ref.__name__
        yield from ((f".{k} (a class attribute, on {name})", v, False) for k, v in kept.items())
        yield from (("", base, True) for base in node.ref.__mro__[1:-1])
    elif kind == "function":
        code, defaults, kwdefaults, cells, globals_, attributes = kept
        names, chains = node.extra
        yield " (defaults)", defaults, False
        yield " (keyword defaults)", kwdefaults, False
        yield from ((f" (closure {name})", v, False) for name, v in zip(code.co_freevars, cells, strict=True))
        yield from ((f" (global {name})", v, False) for name, v in zip(names, globals_, strict=True))
        yield from ((f" (global {'.'.join(c)})", v, False) for c, v in zip(chains, attributes, strict=True))
    elif kind == "wrap":
        yield from ((f" ({a})", v, False) for a, v in zip(node.extra, kept, strict=True))


def _numbers_equal(a: Any, b: Any) -> bool:
    if isinstance(a, numbers.Number) and isinstance(b, numbers.Number) and not isinstance(a, (bool, np.bool_)) \
            and not isinstance(b, (bool, np.bool_)):
        try:
            return bool(a == b) or (bool(a != a) and bool(b != b))  # NaN kept is not a change
        except (TypeError, ValueError):
            return False
    try:
        return type(a) is type(b) and bool(a == b)
    except (TypeError, ValueError):
        return False


class _Compare:
    """The current object graph against the snapshot's, from the root down. ``differs`` returns the path of the
    first difference (None: equal); ``values`` holds (was, now) when that difference is between two values."""

    def __init__(self, graph: _Graph) -> None:
        self.graph = graph
        self.seen: set[tuple[int, int]] = set()
        self.values: tuple[Any, Any] | None = None

    def differs(self, now: Any, was: Any, path: str) -> str | None:
        node = self.graph.nodes.get(id(was))
        if node is None:  # an immutable value, a module, a library object or an opaque one
            if now is was:
                return None
            if isinstance(was, _ATOMS) and isinstance(now, _ATOMS) and _numbers_equal(now, was):
                return None
            self.values = (was, now)
            return path
        key = (id(now), id(was))
        if key in self.seen:
            return None
        self.seen.add(key)
        return getattr(self, "_" + node.kind)(now, node, path)

    def _all(self, pairs, path: str) -> str | None:
        for suffix, now, was in pairs:
            found = self.differs(now, was, path + suffix)
            if found is not None:
                return found
        return None

    def _array(self, now: Any, node: _Node, path: str) -> str | None:
        shape, dtype, data = node.ids
        if type(now) is not type(node.ref) or now.shape != shape or now.dtype != dtype:
            return path
        if node.kept is None:
            if now.tobytes() == data:
                return None
            old = np.frombuffer(data, dtype=dtype).reshape(shape)
            return None if np.array_equal(now, old, equal_nan=old.dtype.kind in "fc") else path
        return self._all(((f"[{i}]", a, b) for i, (a, b) in enumerate(zip(now.flat, node.kept, strict=True))), path)

    def _bytes(self, now: Any, node: _Node, path: str) -> str | None:
        return None if type(now) is bytearray and bytes(now) == node.ids else path

    def _seq(self, now: Any, node: _Node, path: str) -> str | None:
        if type(now) is not type(node.ref) or len(now) != len(node.kept):
            return path
        return self._all(((f"[{i}]", a, b) for i, (a, b) in enumerate(zip(now, node.kept, strict=True))), path)

    _tuple = _seq

    def _map(self, now: Any, node: _Node, path: str) -> str | None:
        if type(now) is not type(node.ref):
            return path
        return self._mapping(dict(now.items()), node.kept, path)

    def _mapping(self, items: dict, kept: dict, path: str) -> str | None:
        if items.keys() != kept.keys():
            key = sorted(items.keys() ^ kept.keys(), key=repr)[0]
            self.values = (kept.get(key, MISSING), items.get(key, MISSING))
            return f"{path}[{key!r}]"
        return self._all(((f"[{k!r}]", items[k], v) for k, v in kept.items()), path)

    def _set(self, now: Any, node: _Node, path: str) -> str | None:
        return None if type(now) is type(node.ref) and frozenset(now) == node.kept else path

    def _wrap(self, now: Any, node: _Node, path: str) -> str | None:
        if type(now) is not type(node.ref):
            return path
        pairs = zip(node.extra, node.kept, strict=True)
        return self._all(((f" ({a})", getattr(now, a, None), v) for a, v in pairs), path)

    def _object(self, now: Any, node: _Node, path: str) -> str | None:
        cls, attrs, contents = node.kept
        found = self.differs(type(now), cls, path)
        if found is not None:
            return found
        current = _attributes(now, node.extra[0]) or {}
        for key in sorted(current.keys() ^ attrs.keys()):
            # an attribute set on (or deleted from) the instance: what ``self.key`` reads, before and after
            was = attrs[key] if key in attrs else self._class_value(cls, key)
            is_ = current[key] if key in current else getattr(type(now), key, MISSING)
            if was is MISSING or is_ is MISSING or self.differs(is_, was, f"{path}.{key}") is not None:
                self.values = (was, is_)
                return f"{path}.{key}"
        found = self._all(((f".{k}", current[k], v) for k, v in attrs.items() if k in current), path)
        if found is not None or contents is None:
            return found
        entries = _entries(now)
        if entries is None or entries[0] != contents[0]:
            return path
        if contents[0] == "map":
            return self._mapping(entries[1], contents[1], path)
        if len(entries[1]) != len(contents[1]):
            return path
        return self._all(((f"[{i}]", a, b) for i, (a, b) in enumerate(zip(entries[1], contents[1], strict=True))), path)

    def _class_value(self, cls: type, key: str) -> Any:
        """What ``cls.key`` was at the snapshot (through the MRO; MISSING if not known)."""
        for klass in cls.__mro__:
            node = self.graph.nodes.get(id(klass))
            if node is not None and key in node.kept:
                return node.kept[key]
            if node is None and key in vars(klass):  # a library class: as it is
                return vars(klass)[key]
        return MISSING

    def _class(self, now: Any, node: _Node, path: str) -> str | None:
        was = node.ref
        if not isinstance(now, type) or now.__qualname__ != was.__qualname__ \
                or len(now.__mro__) != len(was.__mro__):
            return path
        own, kept, name = {k: v for k, v in vars(now).items() if k not in node.extra}, node.kept, was.__name__
        if own.keys() != kept.keys():
            return f"{path}.{sorted(own.keys() ^ kept.keys())[0]} (a class attribute, on {name})"
        found = self._all(((f".{k} (a class attribute, on {name})", own[k], v) for k, v in kept.items()), path)
        if found is not None:
            return found
        return self._all((("", a, b) for a, b in zip(now.__mro__[1:-1], was.__mro__[1:-1], strict=True)), path)

    def _function(self, now: Any, node: _Node, path: str) -> str | None:
        code, defaults, kwdefaults, cells, globals_, attributes = node.kept
        if not isinstance(now, types.FunctionType) or now.__code__ != code:
            return path
        found = self.differs(now.__defaults__, defaults, path + " (defaults)") or \
            self.differs(now.__kwdefaults__, kwdefaults, path + " (keyword defaults)")
        if found is not None:
            return found
        now_cells = tuple(map(cell_value, now.__closure__ or ()))
        if len(now_cells) != len(cells):
            return path
        closure = zip(code.co_freevars, now_cells, cells, strict=True)
        found = self._all(((f" (closure {n})", a, b) for n, a, b in closure), path)
        if found is not None:
            return found
        names, chains = node.extra
        found = self._all(((f" (global {n})", now.__globals__.get(n), b)
                           for n, b in zip(names, globals_, strict=True)), path)
        if found is not None:
            return found
        return self._all(((f" (global {'.'.join(c)})", lookup(now.__globals__, c), b)
                          for c, b in zip(chains, attributes, strict=True)), path)


def _shown(value: Any) -> str:
    if value is MISSING:
        return "<missing>"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _info(problem: Any) -> tuple:
    info = tuple(problem.get_info())
    return tuple(int(v) for v in info[:6]) + (np.asarray(info[6], dtype=float).copy(),)


def _same_info(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == b.shape \
            and bool(np.array_equal(a, b, equal_nan=True))
    return bool(a == b)


class Fingerprint:
    """``get_info()`` (sizes, times) and a snapshot of everything reachable from the problem object (module doc),
    taken at compile time; ``check`` raises ``StaleCompiledProblem`` when either changed."""

    def __init__(self, problem: Any, runtime_names: tuple[str, ...]) -> None:
        self.exclude = frozenset(runtime_names)
        self.info = _info(problem)
        self.times = self.info[6].tobytes()
        self.graph = _walk(problem, self.exclude)

    @classmethod
    def of(cls, problem: Any, runtime_names: tuple[str, ...]) -> Fingerprint:
        return cls(problem, runtime_names)

    @property
    def size(self) -> int:
        """Objects in the snapshot (walked containers, objects, classes, functions and arrays)."""
        return len(self.graph.order)

    def check(self, problem: Any) -> None:
        now = tuple(problem.get_info())
        if not (tuple(now[:6]) == self.info[:6] and isinstance(now[6], np.ndarray) and now[6].tobytes() == self.times):
            self._check_info(problem)
        graph = self.graph
        try:
            same = graph.check()
        except Exception:  # noqa: BLE001 - an entry that cannot be read as before (e.g. a __dict__ replaced)
            same = False
        if not same:
            self._compare(problem)

    def _compare(self, problem: Any) -> None:
        """An entry changed: compare the whole structure; equal (a value put back, an old object no longer reached)
        takes the snapshot again, different raises naming the first difference."""
        graph = self.graph
        compare = _Compare(graph)
        path = compare.differs(problem, graph.root, type(problem).__name__)
        if path is not None:
            values = "" if compare.values is None else \
                f" (was {_shown(compare.values[0])}, now {_shown(compare.values[1])})"
            top = re.fullmatch(r"\w+\.(\w+)", path)
            numeric = compare.values is not None and all(
                isinstance(v, (numbers.Number, np.ndarray)) for v in compare.values)
            hint = f"declare it as a runtime parameter (compile(..., parameters={{{top.group(1)!r}: ...}})) or " \
                if top and numeric else ""
            raise StaleCompiledProblem(f"{path} changed after compile{values}; the compiled NLP holds the old value: "
                                       f"{hint}compile the problem again")
        self.graph = _walk(problem, self.exclude)

    def _check_info(self, problem: Any) -> None:
        """``get_info()`` compared entry by entry, as numbers (the fast comparison in ``check`` failed)."""
        labels = ("n_d", "n_a", "n_u", "n_p", "n_cc", "T", "times")
        for label, was, is_ in zip(labels, self.info, _info(problem), strict=True):
            if not _same_info(was, is_):
                raise StaleCompiledProblem(
                    f"{type(problem).__name__}.get_info() now returns {label} = {is_!r}, compiled with {was!r}: the "
                    "compiled NLP has another structure; compile the problem again")
