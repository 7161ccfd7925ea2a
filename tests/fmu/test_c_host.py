"""A C host (tests/fmu/host.c) compiled with AddressSanitizer and UBSan loads two different
native FMUs (flying wing, conventional aircraft), two instances of one, steps, rolls back,
serialises, refuses garbage state bytes, resets and unloads, for FMI 2.0 and 3.0.  The FMU
binaries are compiled from the FMUs' own sources/ with the same sanitizers (an instrumented host
needs instrumented libraries to check them), in a folder whose path has spaces."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
SAN = ["-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-fno-sanitize-recover=undefined", "-g", "-O1"]

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux") or shutil.which("gcc") is None,
                                reason="needs Linux and gcc with the sanitizers")


def _sanitized_copy(built, name, version, dest: Path, cache: dict):
    """The extracted FMU copied to ``dest`` with its binary rebuilt from sources/ with the sanitizers;
    returns (dir, model identifier, token, value reference of airspeed_m_s).  FMUs of one FMI
    version carry the same C sources (only resources/ and the build description differ): ``cache`` maps their text to the
    instrumented binary, which is compiled once and copied."""
    from flexbeam.fmu.build import compile_binary

    shutil.copytree(built.unzipped(name, version), dest)
    md = (dest / "modelDescription.xml").read_text()
    ident = re.search(r'<CoSimulation[^>]*modelIdentifier="([^"]+)"', md).group(1)
    token = re.search(r'(?:guid|instantiationToken)="([^"]+)"', md).group(1)
    vr = re.search(r'name="airspeed_m_s" valueReference="(\d+)"', md).group(1)
    binary = next(p for p in (dest / "binaries").rglob("*.so"))
    sources = tuple((p.relative_to(dest).as_posix(), p.read_bytes()) for p in sorted((dest / "sources").rglob("*.[ch]")))
    if sources in cache:
        shutil.copyfile(cache[sources], binary)
    else:
        compile_binary(dest / "sources", version, binary, extra=(*SAN, "-Werror"))
        cache[sources] = binary
    return str(dest), ident, token, vr


# FMI 3.0's run is in the slow set (CI's second command): the default run stays within its budget
@pytest.mark.parametrize("version", [2, pytest.param(3, marks=pytest.mark.slow)])
def test_c_host_two_fmus_two_instances_under_sanitizers(built, version, tmp_path):
    from flexbeam.fmu.build import fmi_headers

    root = tmp_path / "host dir"
    root.mkdir()
    cache = {}
    a = _sanitized_copy(built, "flying_wing", version, root / "fw fmu", cache)
    b = _sanitized_copy(built, "conventional", version, root / "conv fmu", cache)
    assert len(cache) == 1  # one instrumented build served both FMUs
    host = root / "host"
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", *SAN, f"-I{fmi_headers()}", str(HERE / "host.c"),
                    "-o", str(host), "-ldl", "-lm"], check=True)
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME")}
    env["ASAN_OPTIONS"] = "detect_leaks=1:abort_on_error=0:exitcode=23"
    env["UBSAN_OPTIONS"] = "print_stacktrace=1:halt_on_error=1"
    trim_vr = re.search(r'name="trim_airspeed_m_s" valueReference="(\d+)"',
                        (Path(a[0]) / "modelDescription.xml").read_text()).group(1)
    out = subprocess.run([str(host), str(version), *a, *b, trim_vr], capture_output=True, text=True, cwd=tmp_path, env=env,
                         timeout=600)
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
