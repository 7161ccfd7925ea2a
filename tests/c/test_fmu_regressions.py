"""Issue 26's findings as regressions, FMI 2.0 and 3.0, through a C host (tests/c/regress_fmu.c)
compiled with AddressSanitizer, UBSan and -fsanitize=float-cast-overflow against FMU binaries
built from their sources/ the same way (tests/conftest.py, ``sanitized``).  Each check failed
before its fix (the numbers are the issue's):

* long_step (1): a doStep of 3e7 s returned OK with the aircraft held (the sub-step count
  overflowed an int); 1000.01 s at 0.01 s (100 001 internal steps) ran for ~7 s; internal_step_s
  had no maximum.  Now Discard beyond FB_MAX_INTERNAL_STEPS, nothing computed.
* double_free (2): a state freed through a stale copy was read after its free (ASan:
  heap-use-after-free in is_state; under jemalloc it returned OK).  Now Error, from the registry.
* tiny_trim (3): trim_airspeed_m_s = 1e-17 was "trimmed" in 0 iterations and the aircraft fell.
* uri (4): FMI 3.0 folders "a%20b" and "50%off" were decoded or refused; an FMI 2.0 "%00" cut the
  path.
* get_instantiated (5): fmi3GetFloat64 was refused in Instantiated.
* leak (7): freeInstance left the states the importer did not free (LeakSanitizer).
* error_state (8): a state taken in the error state did not deserialise.
* forged (9): forged states with valid checksums were accepted (a NaN mode was converted to int),
  and the host's standard FNV-1a did not match the FMU's (a digit of the offset basis dropped).
* calc_param (10): setting a calculated parameter said "is an output".
"""
from __future__ import annotations

import re
import shutil
import subprocess
import urllib.parse
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
CHECKS = ["long_step", "double_free", "leak", "tiny_trim", "get_instantiated", "error_state", "forged", "calc_param"]


@pytest.fixture(scope="module")
def host(sanitized, tmp_path_factory):
    from flexbeam.fmu.build import fmi_headers

    exe = tmp_path_factory.mktemp("regress") / "regress_fmu"
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", *sanitized.flags, f"-I{fmi_headers(2)}",
                    f"-I{fmi_headers(3)}", str(HERE / "regress_fmu.c"), "-o", str(exe), "-ldl", "-lm"], check=True)
    return exe


def _vr(folder: Path, name: str) -> str:
    return re.search(rf'name="{name}" valueReference="(\d+)"', (folder / "modelDescription.xml").read_text()).group(1)


def run_check(host, sanitized, version, check, *args, env=None):
    folder, ident, token = sanitized.copy("flying_wing", version)
    vrs = [_vr(folder, n) for n in ("airspeed_m_s", "internal_step_s", "trim_airspeed_m_s", "trim_alpha_rad")]
    out = subprocess.run([str(host), str(version), str(folder), ident, token, *vrs, check, *args], capture_output=True,
                         text=True, env=env or sanitized.env(), timeout=600)
    assert out.returncode == 0, out.stderr[-4000:]
    assert "runtime error" not in out.stderr and "Sanitizer" not in out.stderr, out.stderr[-4000:]
    assert f"{check}: ok" in out.stdout


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("check", CHECKS)
def test_fmu_regression(host, sanitized, version, check):
    run_check(host, sanitized, version, check)


@pytest.mark.parametrize("version", [2, 3])
def test_resource_locations(host, sanitized, version, tmp_path):
    """FMI 3.0: a native path, not decoded (folders named "a%20b" and "50%off" work, "a%20b" is
    not "a b"); FMI 2.0: a file URI, decoded (a space as %20 works), "%00" refused."""
    folder, _, _ = sanitized.copy("flying_wing", version)
    locations = []
    for name in ("a%20b", "50%off", "with space"):
        d = tmp_path / name
        shutil.copytree(folder / "resources", d / "resources")
        if version == 3:
            locations.append(f"1:{d / 'resources'}/")
        else:
            locations.append(f"1:file://{urllib.parse.quote(str(d / 'resources'))}")
    if version == 3:
        (tmp_path / "a b").mkdir()  # decoding "a%20b" would find nothing there
        locations.append(f"0:{tmp_path / 'missing%2Fresources'}/")
    else:
        locations.append(f"0:file://{urllib.parse.quote(str(folder / 'resources'))}%00junk")
        locations.append(f"0:file://elsewhere{urllib.parse.quote(str(folder / 'resources'))}")
    run_check(host, sanitized, version, "uri", *locations)


JEMALLOC = next((p for p in ("/usr/lib/x86_64-linux-gnu/libjemalloc.so.2", "/usr/lib/aarch64-linux-gnu/libjemalloc.so.2",
                             "/usr/lib64/libjemalloc.so.2", "/usr/lib/libjemalloc.so.2") if Path(p).exists()), None)


@pytest.mark.skipif(JEMALLOC is None, reason="needs jemalloc (apt-get install libjemalloc2)")
@pytest.mark.parametrize("version", [2, 3])
def test_state_checks_hold_on_the_shipped_binary_under_jemalloc(built, version, tmp_path):
    """Issue 26 item 2 as reported: under jemalloc (freed memory junk-filled its own way), with
    the shipped -O2 binary, a state freed twice through a stale copy returned OK and the next two
    getFMUstate calls returned the same block.  The registry does not depend on either."""
    import os

    from flexbeam.fmu.build import fmi_headers

    exe = tmp_path / "regress_fmu"
    subprocess.run(["gcc", "-std=c99", "-O1", "-Wall", "-Wextra", "-Werror", f"-I{fmi_headers(2)}", f"-I{fmi_headers(3)}",
                    str(HERE / "regress_fmu.c"), "-o", str(exe), "-ldl", "-lm"], check=True)
    folder = built.unzipped("flying_wing", version)
    md = (folder / "modelDescription.xml").read_text()
    ident = re.search(r'<CoSimulation[^>]*modelIdentifier="([^"]+)"', md).group(1)
    token = re.search(r'(?:guid|instantiationToken)="([^"]+)"', md).group(1)
    vrs = [_vr(folder, n) for n in ("airspeed_m_s", "internal_step_s", "trim_airspeed_m_s", "trim_alpha_rad")]
    env = {**os.environ, "LD_PRELOAD": JEMALLOC, "MALLOC_CONF": "junk:true,abort_conf:true"}
    for check in ("double_free", "forged", "error_state"):
        out = subprocess.run([str(exe), str(version), str(folder), ident, token, *vrs, check], capture_output=True,
                             text=True, env=env, timeout=600)
        assert out.returncode == 0 and f"{check}: ok" in out.stdout, out.stderr[-3000:]
