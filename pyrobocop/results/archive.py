"""Reading an untrusted ``.npz`` file within declared bounds: headers first, data only once they are checked.

``numpy.load`` allocates whatever shape a member's header declares, so a small compressed file can claim gigabytes
(a file of zeros compresses about 1000:1). ``read_npz`` first reads every member's ``.npy`` header (magic, dtype,
shape) from the zip stream, checks it against a schema of named dimensions (the same name has the same length in
every member), checks that the zip entry's uncompressed size is exactly the header plus the data it declares, and
bounds the total; only then does it read the data. Any defect of the file (not a zip, truncated, bit-flipped,
pickled objects, missing members, inconsistent shapes) raises ``SolutionFileError`` with one line saying what.
"""

from __future__ import annotations

import tokenize
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np
from numpy.lib import format as npy

from ..errors import SolutionFileError

#: Default bound on the decoded size of all arrays of one file (a T = 10,000 solution needs a few MB).
DEFAULT_MAX_BYTES = 256 * 2**20
MAX_MEMBERS = 1000


@dataclass(frozen=True)
class Member:
    """An expected array: ``dims`` names each axis (one name = one length across members; ``"*"``: any length;
    None: any number of axes of any lengths), ``kinds`` the accepted numpy dtype kinds (``"f"`` float, ``"i"`` int,
    ``"b"`` bool, ``"U"`` text); a member that is not ``required`` may be absent."""

    dims: tuple[str, ...] | None
    kinds: str = "fiub"
    required: bool = True


def read_npz(path: str | Path | BinaryIO, schema: Mapping[str, Member], *, optional_prefix: str = "",
             max_bytes: int = DEFAULT_MAX_BYTES, other: Member | None = None,
             name: str | None = None) -> tuple[dict[str, np.ndarray], dict[str, int]]:
    """The arrays of ``path`` (a file name or an open binary file) named in ``schema`` (the required ones must be
    there) plus those whose name starts with ``optional_prefix`` (1-D, any length) and, when ``other`` is given,
    every other member, checked against it; returns (arrays, lengths of the named dimensions). ``name`` names the
    file in messages (default: the path).

    Other members are not read. Raises ``SolutionFileError`` on any defect (see the module docstring).
    """
    if not hasattr(path, "read"):
        path = Path(path)
    label = name if name is not None else str(path)
    try:
        with zipfile.ZipFile(path) as archive:
            infos = _members(archive, schema, optional_prefix, other is not None)
            specs = {name: schema.get(name, other or Member(("*",))) for name in infos}
            headers = {name: _header(archive, info, specs[name]) for name, info in infos.items()}
            dims = _check_shapes(headers, specs)
            total = sum(int(np.prod(shape)) * dtype.itemsize for shape, dtype in headers.values())
            if total > max_bytes:
                raise SolutionFileError(f"its arrays would take {total / 2**20:.1f} MiB, above the bound of "
                                        f"{max_bytes / 2**20:.0f} MiB (pass a larger max_bytes to read it)")
            arrays = {name: _read(archive, info) for name, info in infos.items()}
    except SolutionFileError as exc:
        raise SolutionFileError(f"{label}: {exc}") from None
    except OSError as exc:
        raise SolutionFileError(f"{label}: cannot read it ({exc.strerror or exc})") from None
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, zlib.error, ValueError, TypeError, KeyError,
            NotImplementedError, RuntimeError, SyntaxError, tokenize.TokenError) as exc:
        # what zipfile and numpy raise on damaged input (numpy parses a header's dict with the tokenizer)
        raise SolutionFileError(f"{label}: damaged or not a pyrobocop solution file "
                                f"({type(exc).__name__}: {exc})") from None
    return arrays, dims


def _members(archive: zipfile.ZipFile, schema: Mapping[str, Member], prefix: str,
             every: bool = False) -> dict[str, zipfile.ZipInfo]:
    infos = archive.infolist()
    if len(infos) > MAX_MEMBERS:
        raise SolutionFileError(f"{len(infos)} zip members (at most {MAX_MEMBERS} expected)")
    found = {info.filename[:-4]: info for info in infos if info.filename.endswith(".npy")}
    missing = [name for name, spec in schema.items() if spec.required and name not in found]
    if missing:
        raise SolutionFileError(f"missing arrays {', '.join(missing)} (not a solution written by Solution.save)")
    return {name: info for name, info in found.items()
            if every or name in schema or (prefix and name.startswith(prefix))}


def _header(archive: zipfile.ZipFile, info: zipfile.ZipInfo, spec: Member) -> tuple[tuple[int, ...], np.dtype]:
    """Shape and dtype from the member's .npy header, checked against ``spec`` and the zip entry's size."""
    name = info.filename[:-4]
    with archive.open(info) as handle:
        version = npy.read_magic(handle)
        read = npy.read_array_header_1_0 if version == (1, 0) else npy.read_array_header_2_0
        shape, fortran, dtype = read(handle, max_header_size=10_000)
        header_size = handle.tell()
    if dtype.hasobject or dtype.kind not in spec.kinds or dtype.fields is not None:
        raise SolutionFileError(f"array {name!r} has dtype {dtype}; expected kind {spec.kinds!r}")
    if (spec.dims is not None and len(shape) != len(spec.dims)) or any(length < 0 for length in shape):
        raise SolutionFileError(f"array {name!r} has shape {shape}; expected {len(spec.dims)} axes {spec.dims}")
    data_size = int(np.prod(shape, dtype=object)) * dtype.itemsize
    if info.file_size != header_size + data_size:
        raise SolutionFileError(f"array {name!r} declares shape {shape} ({data_size} bytes) but its zip entry holds "
                                f"{info.file_size - header_size} bytes")
    return shape, dtype


def _check_shapes(headers: Mapping[str, tuple[tuple[int, ...], np.dtype]],
                  specs: Mapping[str, Member]) -> dict[str, int]:
    dims: dict[str, int] = {}
    seen: dict[str, str] = {}
    for name, (shape, _) in headers.items():
        if specs[name].dims is None:
            continue
        for axis, (dim, length) in enumerate(zip(specs[name].dims, shape)):
            if dim == "*":
                continue
            if dim in dims and dims[dim] != length:
                raise SolutionFileError(f"array {name!r} has {dim} = {length} along axis {axis}, but {seen[dim]!r} "
                                        f"has {dim} = {dims[dim]}")
            dims.setdefault(dim, length)
            seen.setdefault(dim, name)
    return dims


def _read(archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> np.ndarray:
    with archive.open(info) as handle:
        return npy.read_array(handle, allow_pickle=False)
