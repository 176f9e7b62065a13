"""The study's store: one SQLite file (stdlib ``sqlite3``, write-ahead log), one row per finished task.

Each row is committed as its task finishes, by the one process that runs the study; SQLite's transactions make
a kill at any moment (SIGKILL included) lose at most the tasks still running, never a written row. Rows hold the
task's key, label, inputs (JSON), status, solver status, objective, iterations, wall time, error text, values
(JSON) and arrays (in-row raw bytes after a JSON header, ``_pack``). A ``meta`` table names the study, so
``pyrobocop batch show`` can redraw its results without solving.
"""

from __future__ import annotations

import io
import json
import sqlite3
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import IncompatibleOptionsError
from ..results.files import prepare_directory
from .task import SOLVED, STATUSES, Outcome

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


class Store:
    """A study's SQLite file (created when missing). Use as a context manager or call ``close()``."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if self.path.is_dir():
            raise IncompatibleOptionsError(f"store {self.path} is a directory; give a file name such as study.sqlite")
        if self.path.is_symlink():
            raise IncompatibleOptionsError(f"store {self.path} is a symbolic link; pyrobocop does not write through "
                                           "links: give the file itself")
        prepare_directory(self.path.parent)
        try:
            self._db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=NORMAL")  # durable against a killed process (not power loss)
            self._db.executescript(_SCHEMA)
        except sqlite3.DatabaseError as exc:
            raise IncompatibleOptionsError(f"{self.path} is not a pyrobocop study store ({exc})") from exc

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._db.close()

    # ---- study identity
    def get_meta(self, name: str) -> Any:
        row = self._db.execute("SELECT value FROM meta WHERE name = ?", (name,)).fetchone()
        return None if row is None else json.loads(row[0])

    def claim(self, study: Mapping[str, Any]) -> None:
        """Record which study this store holds; a store of another study is refused (results would mix)."""
        text = json.dumps(study, sort_keys=True)
        held = self._db.execute("SELECT value FROM meta WHERE name = 'study'").fetchone()
        if held is None:
            with self._db:
                self._db.execute("INSERT INTO meta VALUES ('study', ?)", (text,))
        elif json.loads(held[0]) != json.loads(text):
            raise IncompatibleOptionsError(
                f"store {self.path} holds another study ({_brief(json.loads(held[0]))}); this one is "
                f"{_brief(study)}. Use another store file, or delete this one to start over")

    # ---- rows
    def statuses(self) -> dict[str, str]:
        """key -> status of every stored task."""
        return dict(self._db.execute("SELECT key, status FROM tasks"))

    def put(self, record: TaskRecord) -> None:
        """Write (or replace) one task's row and commit."""
        if record.status not in STATUSES:
            raise ValueError(f"unknown status {record.status!r}")
        arrays = _pack(record.arrays) if record.arrays else None
        with self._db:
            self._db.execute(
                "INSERT OR REPLACE INTO tasks VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (record.key, record.label, json.dumps(record.inputs, sort_keys=True), record.status,
                 record.solver_status, record.objective, record.iterations, record.wall_s, record.error,
                 json.dumps(record.values, sort_keys=True), arrays, json.dumps(list(record.warnings)), time.time()))

    def records(self, keys: Iterable[str] | None = None) -> list[TaskRecord]:
        """The stored rows (all, in the order written, or those of ``keys`` in that order, skipping missing)."""
        columns = "key, label, inputs, status, solver_status, objective, iterations, wall_s, error, \"values\", " \
                  "arrays, warnings"
        rows = self._db.execute(f"SELECT {columns} FROM tasks ORDER BY finished_at, rowid").fetchall()
        by_key = {r[0]: r for r in rows}
        chosen = rows if keys is None else [by_key[k] for k in keys if k in by_key]
        return [TaskRecord(key=r[0], label=r[1], inputs=json.loads(r[2]), status=r[3], solver_status=r[4],
                           objective=float("nan") if r[5] is None else float(r[5]), iterations=int(r[6]),
                           wall_s=float(r[7]), error=r[8], values=json.loads(r[9]),
                           arrays=_unpack(r[10]) if r[10] is not None else {}, warnings=tuple(json.loads(r[11])),
                           stored=True) for r in chosen]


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


def _unpack(blob: bytes) -> dict[str, np.ndarray]:
    if not blob.startswith(_MAGIC):
        with np.load(io.BytesIO(blob), allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    start = len(_MAGIC) + 4
    end = start + int.from_bytes(blob[len(_MAGIC): start], "little")
    out = {}
    try:
        for name, dtype, shape, offset in json.loads(blob[start:end]):
            dt = np.dtype(dtype)
            if dt.kind not in "biufcSU":  # a store may come from elsewhere: never build objects from its bytes
                raise ValueError(f"dtype {dt}")
            count = int(np.prod(shape, dtype=np.int64))
            out[str(name)] = np.frombuffer(blob, dt, count, end + int(offset)).reshape(tuple(shape)).copy()
    except (ValueError, TypeError) as exc:
        raise IncompatibleOptionsError(f"a row's arrays in the store are damaged ({exc})") from exc
    return out


def _brief(study: Mapping[str, Any]) -> str:
    text = json.dumps(study, sort_keys=True)
    return text if len(text) <= 160 else text[:157] + "..."
