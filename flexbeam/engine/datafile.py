"""The engine's model data file: named float64/int32 arrays in a versioned, checksummed binary.

The format is documented in ``fmu_src/engine/fb_data.h`` (version :data:`VERSION`, magic and
checksum constants parsed from there by :mod:`flexbeam.engine.binding`).  Python writes it from
a :class:`flexbeam.System`; the C engine reads it and makes no modelling choices of its own.
The checksum (FNV-1a 64) is computed by the engine (``fb_fnv1a``), in Python only where the
engine is unavailable.
"""
from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from .binding import C, fnv1a  # noqa: F401  (fnv1a: part of this API)

MAGIC = C["FB_DATA_MAGIC"].encode("ascii") + b"\0"
VERSION = C["FB_DATA_VERSION"]


class ModelDataError(ValueError):
    """A model data file that cannot be read (wrong magic, version, checksum or layout)."""


def to_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """Serialise named arrays (float -> float64, integer/bool -> int32, C order).

    Parameters
    ----------
    arrays : dict of str -> array_like
        Names up to 63 ASCII characters.

    Returns
    -------
    bytes
    """
    out = bytearray(MAGIC + struct.pack("<II", VERSION, len(arrays)))
    for name, value in arrays.items():
        a = np.asarray(value)
        key = name.encode("ascii")
        if not 0 < len(key) < C["FB_DATA_NAME_LEN"]:
            raise ValueError(f"array name {name!r} must have 1..{C['FB_DATA_NAME_LEN'] - 1} ASCII characters")
        if a.ndim > C["FB_DATA_MAX_NDIM"]:
            raise ValueError(f"array {name!r} has {a.ndim} dimensions; at most {C['FB_DATA_MAX_NDIM']}")
        if a.dtype.kind in "biu":
            code, a = C["FB_DTYPE_I32"], np.array(a, dtype="<i4", order="C")
        elif a.dtype.kind == "f":
            code, a = C["FB_DTYPE_F64"], np.array(a, dtype="<f8", order="C")
        else:
            raise ValueError(f"array {name!r} has dtype {a.dtype}; only real floats and integers are stored")
        out += struct.pack("<H", len(key)) + key + struct.pack("<BB", code, a.ndim)
        out += b"".join(struct.pack("<q", s) for s in a.shape)
        out += b"\0" * (-len(out) % 8)
        out += a.tobytes()
    return bytes(out + struct.pack("<Q", fnv1a(bytes(out))))


def from_bytes(data: bytes) -> dict[str, np.ndarray]:
    """Read arrays written by :func:`to_bytes` (checks magic, version and checksum).

    Raises
    ------
    ModelDataError
    """
    if len(data) < 24 or data[:8] != MAGIC:
        raise ModelDataError("not a flexbeam model file (bad magic or too short)")
    version, count = struct.unpack_from("<II", data, 8)
    if version != VERSION:
        raise ModelDataError(f"model file format version {version}; this flexbeam reads version {VERSION}")
    (stored,) = struct.unpack_from("<Q", data, len(data) - 8)
    if fnv1a(data[:-8]) != stored:
        raise ModelDataError("model file checksum mismatch: truncated or corrupted")
    pos, out = 16, {}
    for _ in range(count):
        (n,) = struct.unpack_from("<H", data, pos)
        name = data[pos + 2:pos + 2 + n].decode("ascii")
        pos += 2 + n
        code, ndim = struct.unpack_from("<BB", data, pos)
        pos += 2
        shape = struct.unpack_from(f"<{ndim}q", data, pos)
        pos += 8 * ndim
        pos += -pos % 8
        dtype = np.dtype("<f8") if code == C["FB_DTYPE_F64"] else np.dtype("<i4")
        size = int(np.prod(shape)) if ndim else 1
        out[name] = np.frombuffer(data, dtype=dtype, count=size, offset=pos).reshape(shape).copy()
        pos += size * dtype.itemsize
    return out


def write(path, arrays: dict[str, np.ndarray]) -> Path:
    """Write named arrays to ``path`` (see :func:`to_bytes`)."""
    path = Path(path)
    path.write_bytes(to_bytes(arrays))
    return path


def read(path) -> dict[str, np.ndarray]:
    """Read a model data file (see :func:`from_bytes`)."""
    return from_bytes(Path(path).read_bytes())
