"""The public contract header (fmu_src/include/fb_engine.h) as other languages read it, and two
formats it fixes (issue 22 item 4; issue 26 items 9 and 10):

* every constant parses with the regular expression the header states, and Python reads the same
  values (flexbeam.engine.binding parses the headers; datafile, native and the FMU builder use it);
* the images' checksum is FNV-1a 64 with the standard's offset basis (published test vectors);
* a model data image whose shape product overflows int64 is refused, not read past its end.
"""
from __future__ import annotations

import ctypes
import re
import struct
from pathlib import Path

import numpy as np
import pytest

HEADER = Path(__file__).resolve().parents[2] / "fmu_src" / "include" / "fb_engine.h"
#: the expression the header documents (kept verbatim: the test checks the header says it)
CONSTANT = r'^#define\s+(FB_[A-Z0-9_]+)\s+("[^"]*"|[-+0-9.eE]+)[uUlL]*\s*(?:/\*.*)?$'


def contract() -> dict:
    """FB_* name -> value (int, float or str) of every constant of the header."""
    text = HEADER.read_text()
    assert CONSTANT in text  # the header states the expression this parses with
    out = {}
    for m in re.finditer(CONSTANT, text, re.M):
        raw = m.group(2)
        out[m.group(1)] = raw[1:-1] if raw.startswith('"') else float(raw) if re.search(r"[.eE]", raw) else int(raw)
    return out


def test_every_constant_parses_and_python_reads_them():
    c = contract()
    # nothing else at the start of a line looks like a constant definition
    defines = re.findall(r"^#define\s+(FB_[A-Z0-9_]+)\s", HEADER.read_text(), re.M)
    assert set(defines) - set(c) <= {"FB_ENGINE_H", "FB_NODISCARD"}, set(defines) - set(c)
    from flexbeam.engine import binding, datafile
    from flexbeam.engine.native import NativeEngine
    from flexbeam.fmu import build as fmu_build

    assert {k: v for k, v in binding.C.items() if k in c} == c  # the binding reads the same values
    assert c["FB_OK"] == 0 and binding.MSG_LEN == c["FB_MSG_LEN"]
    assert binding.ERROR_NAMES == {v: k for k, v in c.items() if k.startswith("FB_ERR_")}
    assert datafile.MAGIC == c["FB_DATA_MAGIC"].encode() + b"\0" and datafile.VERSION == c["FB_DATA_VERSION"]
    options = sorted((v, k) for k, v in c.items() if k.startswith("FB_OPT_") and isinstance(v, int))
    assert [c[f"{k}_NAME"] for _, k in options] == list(binding.OPTIONS) and len(binding.OPTIONS) == c["FB_N_OPTIONS"]
    assert binding.METHODS == {"bdf2": c["FB_METHOD_BDF2"], "trapezoid": c["FB_METHOD_TRAPEZOID"]}
    trim = {k for k in c if k.startswith("FB_TRIM_") and k != "FB_TRIM_REPORT_LEN" and not k.endswith("_MIN")}
    assert len(NativeEngine.TRIM_REPORT) == c["FB_TRIM_REPORT_LEN"] == len(trim)
    assert fmu_build.KIND["calculatedParameter"] == c["FB_VAR_TRIM"] and fmu_build.FMU_FORMAT == c["FB_FMU_FORMAT"]
    assert fmu_build.LIMITS["max_internal_steps"] == c["FB_MAX_INTERNAL_STEPS"] == 100000


# FNV-1a 64 test vectors: L. C. Noll, "FNV hash" test suite (isthe.com/chongo/tech/comp/fnv), and
# D. Eastlake et al., IETF draft-eastlake-fnv: "" -> the offset basis, "a", "foobar".
FNV_VECTORS = {b"": 0xCBF29CE484222325, b"a": 0xAF63DC4C8601EC8C, b"foobar": 0x85944171F73967E8}


@pytest.fixture(scope="module")
def lib():
    from flexbeam.engine import build

    try:
        L = ctypes.CDLL(str(build.library(extra=("-Werror",))))
    except build.CompilerNotFound as exc:
        pytest.skip(str(exc))
    L.fb_fnv1a.argtypes, L.fb_fnv1a.restype = [ctypes.c_char_p, ctypes.c_size_t], ctypes.c_uint64
    return L


def test_checksum_is_the_standard_fnv1a(lib):
    from flexbeam.engine import datafile

    c = contract()
    assert c["FB_FNV_OFFSET"] == FNV_VECTORS[b""] and c["FB_FNV_PRIME"] == 1099511628211
    for data, h in FNV_VECTORS.items():
        assert datafile.fnv1a(data) == h and lib.fb_fnv1a(data, len(data)) == h, data


def _image(arrays: list[tuple[str, int, tuple, bytes]]) -> bytes:
    """A model data image written by hand (fb_engine.h, "model data image"), valid checksum."""
    from flexbeam.engine import datafile

    out = bytearray(datafile.MAGIC + struct.pack("<II", datafile.VERSION, len(arrays)))
    for name, dtype, shape, payload in arrays:
        out += struct.pack("<H", len(name)) + name.encode() + struct.pack("<BB", dtype, len(shape))
        out += b"".join(struct.pack("<q", d) for d in shape)
        out += b"\0" * (-len(out) % 8) + payload
    return bytes(out + struct.pack("<Q", datafile.fnv1a(bytes(out))))


def test_a_shape_product_that_overflows_is_refused(lib):
    """Issue 26 item 9: data.c multiplied the dimensions unchecked; four dimensions of 2^20, 2^20,
    2^20, 16 (each below the image's length) multiply to 2^64, which wrapped to a size of 0 and
    passed the bounds check with a shape nothing holds."""
    from flexbeam.engine.binding import FbData

    lib.fb_data_parse.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.POINTER(FbData), ctypes.c_char_p]
    lib.fb_data_free.argtypes = [ctypes.POINTER(FbData)]
    pad = ("pad", 0, (1 << 17,), np.zeros(1 << 17).tobytes())  # makes the image longer than 2^20 bytes
    msg = ctypes.create_string_buffer(512)
    for shape, ok in (((1 << 20, 1 << 20, 1 << 20, 16), False), ((1 << 62, 4), False), ((0, 1 << 20), True),
                      ((3, 0, 5), True)):
        image = _image([pad, ("bad", 0, shape, b"")])
        d = FbData()
        rc = lib.fb_data_parse(image, len(image), ctypes.byref(d), msg)
        assert (rc == 0) == ok, (shape, msg.value)
        if ok:
            lib.fb_data_free(ctypes.byref(d))
        else:
            assert rc == 2 and b"malformed" in msg.value
