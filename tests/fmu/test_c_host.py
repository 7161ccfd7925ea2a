"""A C host (tests/fmu/host.c) compiled with AddressSanitizer and UBSan loads two different
native FMUs (flying wing, conventional aircraft), two instances of one, steps, rolls back,
serialises, refuses garbage state bytes, resets and unloads, for FMI 2.0 and 3.0.  The FMU
binaries are compiled from the FMUs' own sources/ with the same sanitizers (an instrumented host
needs instrumented libraries to check them), in a folder whose path has spaces (tests/conftest.py,
``sanitized``)."""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux") or shutil.which("gcc") is None,
                                reason="needs Linux and gcc with the sanitizers")


# FMI 3.0's run is in the slow set (CI's second command): the default run stays within its budget
@pytest.mark.parametrize("version", [2, pytest.param(3, marks=pytest.mark.slow)])
def test_c_host_two_fmus_two_instances_under_sanitizers(sanitized, version, tmp_path):
    from flexbeam.fmu.build import fmi_headers

    fw, fw_id, fw_token = sanitized.copy("flying_wing", version)
    conv, conv_id, conv_token = sanitized.copy("conventional", version)
    vr = {d: re.search(r'name="airspeed_m_s" valueReference="(\d+)"', (d / "modelDescription.xml").read_text()).group(1)
          for d in (fw, conv)}
    a = (str(fw), fw_id, fw_token, vr[fw])
    b = (str(conv), conv_id, conv_token, vr[conv])
    host = tmp_path / "host"
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", *sanitized.flags, f"-I{fmi_headers(2)}", f"-I{fmi_headers(3)}",
                    str(HERE / "host.c"), "-o", str(host), "-ldl", "-lm"], check=True)
    trim_vr = re.search(r'name="trim_airspeed_m_s" valueReference="(\d+)"',
                        (fw / "modelDescription.xml").read_text()).group(1)
    out = subprocess.run([str(host), str(version), *a, *b, trim_vr], capture_output=True, text=True, cwd=tmp_path,
                         env=sanitized.env(), timeout=600)
    assert out.returncode == 0, out.stderr[-4000:]
    assert "runtime error" not in out.stderr and "Sanitizer" not in out.stderr, out.stderr[-4000:]
    values = dict(line.split("=") for line in out.stdout.split())
    assert abs(float(values["a"]) - 20.0) < 1e-6  # flying wing: trimmed flight holds at 20 m/s
    assert abs(float(values["b"]) - 20.0) < 1e-6  # conventional aircraft: 20 m/s as well
    assert float(values["rollback_diff"]) == 0.0  # restored and deserialised states repeat bit for bit
    # trimmed at initialisation at 25 m/s (trim_airspeed_m_s), the flight holds; at 8 m/s an Error
    assert abs(float(values["trimmed"]) - 25.0) < 1e-6
    assert int(values["trim_fail_status"]) == 3
    assert float(values["fresh_diff"]) == 0.0  # a state set into a fresh instance continues bit for bit
    assert float(values["reset_diff"]) == 0.0  # a reset instance runs the same again
    assert sanitized.builds() <= 2  # one instrumented binary per FMI version served every FMU
