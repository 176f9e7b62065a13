"""The study's store: one SQLite file (stdlib ``sqlite3``, write-ahead log), one row per finished task.

Each row is committed as its task finishes, by the one process that runs the study; SQLite's transactions make
a kill at any moment (SIGKILL included) lose at most the tasks still running, never a written row. The file is
marked as a store (``application_id``, ``user_version``): other SQLite files are refused, never written into.
Rows are read as untrusted data: a damaged row raises one ``IncompatibleOptionsError`` naming it and its column.
Rows hold the task's key, label, inputs (JSON), status, solver status, objective, iterations, wall time, error
text, values (JSON) and arrays (in-row raw bytes after a JSON header, ``_pack``). A ``meta`` table names the study, so
``pyrobocop batch show`` can redraw its results without solving.
"""

from __future__ import annotations

import io
import json
import sqlite3
import time
import urllib.parse
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import IncompatibleOptionsError, SolutionFileError
from ..results.archive import DEFAULT_MAX_BYTES, Member, read_npz
from ..results.files import prepare_directory
from .task import ERROR, SOLVED, STATUSES, Outcome

_SCHEMA = """
CREATE TABLE IF NOT EXISTS tasks (
    key TEXT PRIMARY KEY, label TEXT NOT NULL, inputs TEXT NOT NULL, status TEXT NOT NULL,
    solver_status TEXT NOT NULL, objective REAL, iterations INTEGER NOT NULL, wall_s REAL NOT NULL,
    error TEXT NOT NULL, "values" TEXT NOT NULL, arrays BLOB, warnings TEXT NOT NULL, finished_at REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT NOT NULL);
"""


@dataclass(frozen=True, eq=False)
class TaskRecord:
    """One task's row: its key, label and inputs, and its outcome. ``stored`` says the row came from the store of
    an earlier run (the task was skipped); ``payload`` is the task's in-memory result of this run (None for stored
    rows)."""

    key: str
    label: str
    inputs: Mapping[str, Any]
    status: str
    solver_status: str
    objective: float
    iterations: int
    wall_s: float
    error: str
    values: Mapping[str, Any] = field(default_factory=dict)
    arrays: Mapping[str, np.ndarray] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    stored: bool = False
    payload: Any = None

    @property
    def success(self) -> bool:
        return self.status == SOLVED

    @classmethod
    def of(cls, key: str, label: str, inputs: Mapping[str, Any], outcome: Outcome) -> TaskRecord:
        return cls(key=key, label=label, inputs=inputs, status=outcome.status, solver_status=outcome.solver_status,
                   objective=float(outcome.objective), iterations=int(outcome.iterations),
                   wall_s=float(outcome.wall_s), error=outcome.error, values=dict(outcome.values),
                   arrays={k: np.asarray(v) for k, v in outcome.arrays.items()}, warnings=tuple(outcome.warnings),
                   payload=outcome.payload)

    def row(self) -> dict[str, Any]:
        """The flat fields (no arrays, no payload), values prefixed ``value.``."""
        out = {"key": self.key, "label": self.label, "status": self.status, "solver_status": self.solver_status,
               "objective": self.objective, "iterations": self.iterations, "wall_s": self.wall_s,
               "error": self.error, "stored": self.stored}
        out.update({f"value.{k}": v for k, v in self.values.items()})
        return out


#: ``PRAGMA application_id`` of a pyrobocop store ("PRBC"): files without it are not written into
APPLICATION_ID = 0x50524243
#: ``PRAGMA user_version``: the layout of the tables (1 = this one)
SCHEMA_VERSION = 1
_COLUMNS = ("key", "label", "inputs", "status", "solver_status", "objective", "iterations", "wall_s", "error",
            "values", "arrays", "warnings")


class UnstorableResult(ValueError):
    """A task's outcome that the store cannot hold (a value JSON cannot encode, an unknown status, an object
    array, a row above SQLite's size limit). ``run_batch`` records it as that task's error and carries on."""


class Store:
    """A study's SQLite file (created when missing). Use as a context manager or call ``close()``.

    A store marks its file (``PRAGMA application_id`` = ``APPLICATION_ID``, ``user_version`` = ``SCHEMA_VERSION``)
    and refuses to write into any other SQLite file (an unmarked file holding exactly a store's tables, written by
    an earlier version, is marked and used). ``readonly=True`` opens an existing store with SQLite's read-only mode
    (``file:...?mode=ro``): nothing in the file changes, and writing raises. ``max_row_bytes`` lowers SQLite's
    limit on one text or blob value (``SQLITE_LIMIT_LENGTH``, 1e9 bytes by default); a task whose row exceeds it is
    recorded as an error by ``run_batch``.
    """

    def __init__(self, path: str | Path, *, readonly: bool = False, max_row_bytes: int | None = None) -> None:
        self.path = Path(path)
        self.readonly = bool(readonly)
        if self.path.is_dir():
            raise IncompatibleOptionsError(f"store {self.path} is a directory; give a file name such as study.sqlite")
        if self.path.is_symlink():
            raise IncompatibleOptionsError(f"store {self.path} is a symbolic link; pyrobocop does not write through "
                                           "links: give the file itself")
        if readonly and not self.path.is_file():
            raise IncompatibleOptionsError(f"store {self.path}: no such file")
        if not readonly:
            prepare_directory(self.path.parent)
        try:
            if readonly:
                # Without a write-ahead log beside it no connection is writing (a writer keeps the -wal file while
                # open), so the file is read as immutable: SQLite then creates no -wal/-shm files either. Rows a
                # writer adds later go to its -wal first, never under this read.
                idle = not self.path.with_name(self.path.name + "-wal").exists()
                uri = f"file:{urllib.parse.quote(str(self.path.resolve()))}?mode=ro{'&immutable=1' if idle else ''}"
                self._db = sqlite3.connect(uri, uri=True, timeout=30.0, isolation_level=None)
            else:
                self._db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            if max_row_bytes is not None and hasattr(self._db, "setlimit"):  # 3.11+; on 3.10 SQLite's own limit
                self._db.setlimit(sqlite3.SQLITE_LIMIT_LENGTH, int(max_row_bytes))
            self._claim_file()
            if not readonly:
                self._db.execute("PRAGMA journal_mode=WAL")
                self._db.execute("PRAGMA synchronous=NORMAL")  # durable against a killed process (not power loss)
        except sqlite3.DatabaseError as exc:
            raise IncompatibleOptionsError(f"{self.path} is not a pyrobocop study store ({exc})") from exc

    def _claim_file(self) -> None:
        """Check the file's mark; a new (empty) file or an unmarked store of an earlier version gets it."""
        app = self._db.execute("PRAGMA application_id").fetchone()[0]
        version = self._db.execute("PRAGMA user_version").fetchone()[0]
        tables = {r[0] for r in self._db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if app == APPLICATION_ID:
            if version > SCHEMA_VERSION:
                raise IncompatibleOptionsError(
                    f"{self.path} is a pyrobocop study store of a newer layout (version {version}; this pyrobocop "
                    f"reads up to {SCHEMA_VERSION}); update pyrobocop")
            return
        earlier = tables == {"tasks", "meta"} and app == 0 and self._columns() == _COLUMNS
        if not (earlier or (app == 0 and not tables)):
            what = f"application_id {app:#x}" if app else "no application_id"
            listed = ", ".join(sorted(tables)) or "no tables"
            raise IncompatibleOptionsError(
                f"{self.path} is a SQLite database but not a pyrobocop study store ({what}; tables: {listed}); "
                "pyrobocop writes only into its own stores: give another file name")
        if self.readonly:
            if not tables:
                raise IncompatibleOptionsError(f"{self.path} is an empty SQLite file, not a pyrobocop study store")
            return  # an earlier version's store: read as it is
        with self._db:
            self._db.executescript(_SCHEMA)
            self._db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
            self._db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")

    def _columns(self) -> tuple[str, ...]:
        return tuple(r[1] for r in self._db.execute("PRAGMA table_info(tasks)"))[:-1]  # all but finished_at

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._db.close()

    # ---- study identity
    def get_meta(self, name: str) -> Any:
        row = self._db.execute("SELECT value FROM meta WHERE name = ?", (name,)).fetchone()
        if row is None:
            return None
        try:
            return json.loads(row[0])
        except (TypeError, ValueError) as exc:
            raise IncompatibleOptionsError(f"store {self.path}: its study identity ({name!r} in the meta table) is "
                                           f"damaged ({type(exc).__name__}: {exc})") from None

    def claim(self, study: Mapping[str, Any]) -> None:
        """Record which study this store holds; a store of another study is refused (results would mix)."""
        text = json.dumps(study, sort_keys=True)
        held = self.get_meta("study")
        if held is None:
            with self._db:
                self._db.execute("INSERT INTO meta VALUES ('study', ?)", (text,))
        elif held != json.loads(text):
            raise IncompatibleOptionsError(
                f"store {self.path} holds another study ({_brief(held)}); this one is "
                f"{_brief(study)}. Use another store file, or delete this one to start over")

    # ---- rows
    def statuses(self) -> dict[str, str]:
        """key -> status of every stored task."""
        return {str(k): str(v) for k, v in self._db.execute("SELECT key, status FROM tasks")}

    def put(self, record: TaskRecord, row: tuple | None = None) -> None:
        """Write (or replace) one task's row and commit. ``row``: ``encode(record)`` when already computed. Raises
        ``UnstorableResult`` (and writes nothing) when the row cannot be held."""
        row = encode(record) if row is None else row
        try:
            with self._db:
                self._db.execute("INSERT OR REPLACE INTO tasks VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                                 (*row, time.time()))
        except (sqlite3.DataError, OverflowError) as exc:  # above SQLITE_LIMIT_LENGTH (1e9 bytes by default)
            size = sum(len(v) for v in row if isinstance(v, (str, bytes)))
            raise UnstorableResult(f"its row ({size / 2**20:.1f} MiB) exceeds SQLite's size limit ({exc})") from None

    def records(self, keys: Iterable[str] | None = None, *, max_bytes: int = DEFAULT_MAX_BYTES) -> list[TaskRecord]:
        """The stored rows (all, in the order written, or those of ``keys`` in that order, skipping missing). A
        row's arrays may decode to at most ``max_bytes``; a damaged row raises ``IncompatibleOptionsError`` naming
        the row and the column."""
        columns = ", ".join(f'"{c}"' for c in _COLUMNS)
        rows = self._db.execute(f"SELECT {columns} FROM tasks ORDER BY finished_at, rowid").fetchall()
        by_key = {r[0]: r for r in rows}
        chosen = rows if keys is None else [by_key[k] for k in keys if k in by_key]
        return [self._decode(r, max_bytes) for r in chosen]

    def _decode(self, r: tuple, max_bytes: int) -> TaskRecord:
        column = "key"
        try:
            fields: dict[str, Any] = {}
            for column, kind, value in zip(_COLUMNS, _KINDS, r, strict=True):
                fields[column] = _decode_column(kind, value, max_bytes)
            if fields["status"] not in STATUSES:
                raise ValueError(f"unknown status {fields['status']!r}")
        except (ValueError, TypeError, KeyError, OverflowError, SolutionFileError) as exc:
            raise IncompatibleOptionsError(
                f"store {self.path}: the row of task {str(r[0])[:40]!r} is damaged: {column}: "
                f"{_clip(f'{type(exc).__name__}: {exc}')}") from None
        return TaskRecord(**fields, stored=True)


def _clip(text: str, n: int = 200) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= n else text[: n - 3] + "..."


#: how each column is decoded (``_decode_column``)
_KINDS = ("text", "text", "mapping", "text", "text", "real", "integer", "real", "text", "mapping", "arrays",
          "texts")


def _decode_column(kind: str, value: Any, max_bytes: int) -> Any:
    if kind == "text":
        if not isinstance(value, str):
            raise TypeError(f"expected text; got {type(value).__name__}")
        return value
    if kind == "real":
        if value is None:
            return float("nan")
        if not isinstance(value, (int, float)):
            raise TypeError(f"expected a number; got {type(value).__name__} {_clip(repr(value), 40)}")
        return float(value)
    if kind == "integer":
        if not isinstance(value, int):
            raise TypeError(f"expected an integer; got {type(value).__name__} {_clip(repr(value), 40)}")
        return value
    if kind == "arrays":
        if value is None:
            return {}
        if not isinstance(value, bytes):
            raise TypeError(f"expected a blob; got {type(value).__name__}")
        return _unpack(value, max_bytes)
    decoded = json.loads(value)
    if kind == "mapping" and not isinstance(decoded, dict):
        raise TypeError(f"expected a JSON object; got {type(decoded).__name__}")
    if kind == "texts":
        if not (isinstance(decoded, list) and all(isinstance(v, str) for v in decoded)):
            raise TypeError("expected a JSON list of strings")
        return tuple(decoded)
    return decoded


def _json(value: Any, what: str) -> str:
    def numpy_scalar(obj: Any) -> Any:
        if isinstance(obj, np.generic) and obj.dtype.kind in "biuf":
            return obj.item()
        raise TypeError(f"{type(obj).__name__} {_clip(repr(obj), 60)}")

    try:
        return json.dumps(value, sort_keys=True, default=numpy_scalar)
    except (TypeError, ValueError, RecursionError) as exc:
        raise UnstorableResult(f"its {what} cannot be written as JSON ({exc}); values must be numbers, strings, "
                               "lists and dicts with string keys (arrays go in Outcome.arrays)") from None


def encode(record: TaskRecord) -> tuple:
    """The row a record is stored as (without the finishing time); raises ``UnstorableResult`` saying why not."""
    if record.status not in STATUSES:
        raise UnstorableResult(f"unknown status {record.status!r} (expected one of {', '.join(STATUSES)})")
    if not all(isinstance(v, str) for v in (record.key, record.label, record.solver_status, record.error)):
        raise UnstorableResult("its solver status and error must be text")
    try:
        numbers = (float(record.objective), int(record.iterations), float(record.wall_s))
    except (TypeError, ValueError, OverflowError) as exc:
        raise UnstorableResult(f"objective, iterations and wall time must be numbers ({exc})") from None
    if not all(isinstance(v, str) for v in record.warnings):
        raise UnstorableResult("its warnings must be text")
    try:
        arrays = _pack(record.arrays) if record.arrays else None
    except (TypeError, ValueError) as exc:
        raise UnstorableResult(str(exc)) from None
    return (record.key, record.label, _json(record.inputs, "inputs"), record.status, record.solver_status,
            numbers[0], numbers[1], numbers[2], record.error, _json(record.values, "values"), arrays,
            json.dumps(list(record.warnings)))


def storable(key: str, label: str, inputs: Mapping[str, Any], outcome: Outcome) -> tuple[TaskRecord, tuple]:
    """The record of a finished task and its row (``encode``); an outcome that cannot be stored
    (``UnstorableResult``) becomes an ``ERROR`` record saying why, with the task's wall time and warnings."""
    try:
        record = TaskRecord.of(key, label, inputs, outcome)
    except (TypeError, ValueError, OverflowError) as exc:
        record = unstorable(key, label, inputs, outcome, UnstorableResult(
            f"objective, iterations and wall time must be numbers, values a dict and arrays a dict of arrays ({exc})"))
        return record, encode(record)
    try:
        return record, encode(record)
    except UnstorableResult as exc:
        record = unstorable(key, label, inputs, outcome, exc)
        return record, encode(record)


def unstorable(key: str, label: str, inputs: Mapping[str, Any], outcome: Outcome, exc: Exception) -> TaskRecord:
    """The ``ERROR`` record of a task whose outcome could not be stored (``exc`` says why)."""
    texts = tuple(str(w) for w in outcome.warnings) if isinstance(outcome.warnings, (tuple, list)) else ()
    wall = outcome.wall_s if isinstance(outcome.wall_s, (int, float)) else float("nan")
    error = f"the task's result cannot be stored: {exc}"
    return TaskRecord(key=key, label=label, inputs=inputs, status=ERROR, solver_status="", objective=float("nan"),
                      iterations=0, wall_s=float(wall), error=error, warnings=texts, payload=outcome.payload)


#: the arrays blob: this magic, the header's length (4 bytes, little endian), the JSON header
#: ``[[name, dtype, shape, offset], ...]`` and the arrays' bytes (C order). An ``.npz`` costs 1-2 ms per row to write
#: and as much to read, several per cent of a 40 ms estimate; this costs microseconds. Rows written as ``.npz`` by
#: earlier versions are still read.
_MAGIC = b"PYRBARR1"


def _pack(arrays: Mapping[str, np.ndarray]) -> bytes:
    header, chunks, offset = [], [], 0
    for name, value in arrays.items():
        a = np.asarray(value)
        if a.dtype.kind not in "biufcSU":  # never an object array (its bytes are pointers)
            raise TypeError(f"array {name!r} has dtype {a.dtype}; a store holds numeric or string arrays only")
        header.append([str(name), a.dtype.str, list(a.shape), offset])
        chunks.append(a.tobytes(order="C"))
        offset += a.nbytes
    text = json.dumps(header).encode()
    return b"".join([_MAGIC, len(text).to_bytes(4, "little"), text, *chunks])


def _unpack(blob: bytes, max_bytes: int = DEFAULT_MAX_BYTES) -> dict[str, np.ndarray]:
    """The arrays of a row's blob; anything else than what ``_pack`` (or an earlier version's ``.npz``) writes
    raises ``IncompatibleOptionsError``. Decoded sizes are bounded by the blob's own length (raw bytes) or by
    ``max_bytes`` (an ``.npz``, read with ``results.archive.read_npz``)."""
    try:
        return _unpack_checked(blob, max_bytes)
    except (ValueError, TypeError, OverflowError, SolutionFileError) as exc:
        raise IncompatibleOptionsError(f"a row's arrays in the store are damaged ({exc})") from None


def _unpack_checked(blob: bytes, max_bytes: int) -> dict[str, np.ndarray]:
    if not blob.startswith(_MAGIC):
        arrays, _ = read_npz(io.BytesIO(blob), {}, other=Member(None, kinds="biufcSU"), max_bytes=max_bytes,
                             name="its arrays")
        return arrays
    start = len(_MAGIC) + 4
    end = start + int.from_bytes(blob[len(_MAGIC): start], "little")
    out = {}
    header = json.loads(blob[start:end])
    if not isinstance(header, list):
        raise TypeError("the arrays' header is not a list")
    for name, dtype, shape, offset in header:
        dt = np.dtype(dtype)
        if dt.kind not in "biufcSU":  # a store may come from elsewhere: never build objects from its bytes
            raise ValueError(f"array {name!r} has dtype {dt}")
        shape = tuple(int(n) for n in shape)
        count = int(np.prod(shape, dtype=object))
        if min(shape, default=0) < 0 or int(offset) < 0 or end + int(offset) + count * dt.itemsize > len(blob):
            raise ValueError(f"array {name!r} of shape {shape} at offset {offset} does not fit in the row's blob")
        out[str(name)] = np.frombuffer(blob, dt, count, end + int(offset)).reshape(shape).copy()
    return out


def _brief(study: Mapping[str, Any]) -> str:
    text = json.dumps(study, sort_keys=True)
    return text if len(text) <= 160 else text[:157] + "..."
