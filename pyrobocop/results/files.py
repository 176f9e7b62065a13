"""Writing result files safely: atomically, never through a symbolic link, and JSON that is JSON.

Every file pyrobocop writes (``solution.npz``, ``summary.json``, PNG figures, GIF animations) goes through
``replacing``: the content is written to a new temporary file in the target's directory (created with
``O_EXCL | O_NOFOLLOW``, so a link planted under that name is not followed) and then renamed onto the target with
``os.replace``. The rename replaces the directory entry itself: a symbolic link at the target is replaced by the
new file, its target is never opened, and a reader (or an interrupted run) sees the old file or the complete new
one, never half of one.
"""

from __future__ import annotations

import json
import math
import os
import secrets
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np

from ..errors import OutputPathError

_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_BINARY", 0)


def prepare_directory(path: str | Path) -> Path:
    """Create the output directory ``path`` (and its parents) and check that files can be created in it.

    Raises ``OutputPathError`` when ``path`` is an existing file, a symbolic link (output is never written
    through one; pass the link's target instead) or cannot be created or written.
    """
    path = Path(path)
    if path.is_symlink():
        raise OutputPathError(f"{path} is a symbolic link (to {os.path.realpath(path)}); pyrobocop does not write "
                              "through links: give the directory itself")
    if path.exists() and not path.is_dir():
        raise OutputPathError(f"{path} exists and is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with replacing(path / ".pyrobocop-write-test", keep=False):
            pass
    except OSError as exc:
        raise OutputPathError(f"cannot write into {path}: {exc.strerror or exc}") from exc
    return path


@contextmanager
def replacing(path: str | Path, *, keep: bool = True) -> Iterator[IO[bytes]]:
    """A binary file object whose content replaces ``path`` atomically when the block ends without an exception.

    On an exception (or with ``keep=False``) the temporary file is removed and ``path`` is left as it was.
    """
    path = Path(path)
    fd, tmp = _create_temporary(path)
    try:
        with os.fdopen(fd, "wb") as handle:
            yield handle
        if keep:
            os.replace(tmp, path)
    finally:
        if os.path.lexists(tmp):
            os.unlink(tmp)


def _create_temporary(path: Path) -> tuple[int, str]:
    """A new file beside ``path`` (hidden name, mode 0o666 minus the umask); returns (fd, name)."""
    for _ in range(100):
        tmp = os.path.join(path.parent, f".{path.name}.{secrets.token_hex(4)}.tmp")
        try:
            return os.open(tmp, _FLAGS, 0o666), tmp
        except FileExistsError:
            continue
    raise FileExistsError(f"cannot create a temporary file beside {path}")  # pragma: no cover


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Replace ``path`` atomically by ``data``; returns ``path``."""
    with replacing(path) as handle:
        handle.write(data)
    return Path(path)


def write_json(path: str | Path, value: Any) -> Path:
    """Write ``value`` as strict JSON (UTF-8, indented; NaN and ±inf become ``null``, see ``json_safe``)."""
    text = json.dumps(json_safe(value), indent=2, allow_nan=False, ensure_ascii=False) + "\n"
    return write_bytes(path, text.encode("utf-8"))


def json_safe(value: Any) -> Any:
    """``value`` with numpy arrays and scalars as lists and numbers, tuples as lists, ``Path`` as str, and every
    non-finite float (NaN, inf, -inf) as ``None``: JSON (RFC 8259) has no literal for them."""
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Path):
        return str(value)
    if value is None or isinstance(value, (bool, int, str)):
        return value
    raise TypeError(f"cannot write a {type(value).__name__} ({value!r}) as JSON")
