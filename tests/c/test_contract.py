"""The public contract header (fmu_src/include/fb_engine.h) as other languages read it, and two
formats it fixes (issue 22 item 4; issue 26 items 9 and 10):

* every constant parses with the regular expression the header states, and the values Python
  still keeps by hand (flexbeam.engine.clib, datafile, data, native; the FMU builder) equal them;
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


def test_every_constant_parses_and_python_agrees():
    c = contract()
    # nothing else at the start of a line looks like a constant definition
    defines = re.findall(r"^#define\s+(FB_[A-Z0-9_]+)\s", HEADER.read_text(), re.M)
    assert set(defines) - set(c) <= {"FB_ENGINE_H", "FB_NODISCARD"}, set(defines) - set(c)
    from flexbeam.fmu import build as fmu_build

    from flexbeam.engine import clib, datafile
    from flexbeam.engine.data import METHODS, OPTIONS
    from flexbeam.engine.native import NativeEngine

    assert c["FB_OK"] == 0 and clib.MSG_LEN == c["FB_MSG_LEN"]
    assert clib.ERROR_NAMES == {v: k for k, v in c.items() if k.startswith("FB_ERR_")}
    assert datafile.MAGIC == c["FB_DATA_MAGIC"].encode() + b"\0" and datafile.VERSION == c["FB_DATA_VERSION"]
    options = sorted((v, k) for k, v in c.items() if k.startswith("FB_OPT_") and isinstance(v, int))
    assert [c[f"{k}_NAME"] for _, k in options] == list(OPTIONS) and len(OPTIONS) == c["FB_N_OPTIONS"]
    assert METHODS == {"bdf2": c["FB_METHOD_BDF2"], "trapezoid": c["FB_METHOD_TRAPEZOID"]}
    trim = {k: v for k, v in c.items() if k.startswith("FB_TRIM_") and k not in ("FB_TRIM_REPORT_LEN",)
            and not k.endswith("_MIN")}
    assert len(NativeEngine.TRIM_REPORT) == c["FB_TRIM_REPORT_LEN"] == len(trim)
    assert fmu_build.TRIM_REPORT == {"alpha": c["FB_TRIM_ALPHA"], "pitch": c["FB_TRIM_PITCH"],
                                     "thrust": c["FB_TRIM_THRUST"], "control": c["FB_TRIM_CONTROL"],
                                     "flight_path_angle": c["FB_TRIM_GAMMA"]}
    assert fmu_build.KIND == {"parameter": c["FB_VAR_PARAMETER"], "input": c["FB_VAR_INPUT"],
                              "output": c["FB_VAR_OUTPUT"], "constant": c["FB_VAR_CONSTANT"],
                              "calculatedParameter": c["FB_VAR_TRIM"]}
    assert fmu_build.PARAM_IDS == {"internal_step_s": c["FB_PAR_INTERNAL_STEP"],
                                   "initial_altitude_m": c["FB_PAR_INITIAL_ALTITUDE"],
                                   "trim_airspeed_m_s": c["FB_PAR_TRIM_AIRSPEED"],
                                   "trim_density_kg_m3": c["FB_PAR_TRIM_DENSITY"],
                                   "trim_flight_path_angle_rad": c["FB_PAR_TRIM_GAMMA"]}
    assert fmu_build.FMU_FORMAT == c["FB_FMU_FORMAT"] and fmu_build.DATA_FILE == c["FB_FMU_DATA_FILE"]
    assert fmu_build.LIMITS == {"internal_step_min": c["FB_INTERNAL_STEP_MIN"],
                                "internal_step_max": c["FB_INTERNAL_STEP_MAX"],
                                "max_internal_steps": c["FB_MAX_INTERNAL_STEPS"],
                                "trim_airspeed_min": c["FB_TRIM_AIRSPEED_MIN"],
                                "trim_density_min": c["FB_TRIM_DENSITY_MIN"]}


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
    from flexbeam.engine.clib import FbData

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
