"""The FMU's C tree as an importer sees it (issue 22 item 4, issue 26 Build item 4):

* every external name but the FMI functions is listed in fmu_src/include/fb_namespace.h, so a
  source FMU prefixes all of them (tools/fb_namespace.py --check);
* the sources of two FMUs (flying wing, conventional aircraft), compiled as they are shipped
  (prefixed by their model identifiers), link into ONE program that runs both side by side and
  equals the shipped binaries (tests/c/two_fmus.c);
* the shipped linux64 binary references no glibc symbol newer than GLIBC_2.17 (it loads on
  RHEL/Rocky 8, Debian 10, Ubuntu 18.04), and needs only libc and libm;
* the sources build with gcc and clang at -O0 and -O3 (-Wall -Wextra -Werror) into binaries whose
  outputs agree to 1e-12 (slow set).
"""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
GLOBAL_OUTPUTS = ("airspeed_m_s", "pitch_rad", "alpha_rad", "q_rad_s", "altitude_m", "load_factor")
OUTPUTS = (*GLOBAL_OUTPUTS, "tip_dz_wing_m", "root_M2_wing_Nm")

linux = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="ELF binaries, dlopen")


def _need(tool: str):
    if shutil.which(tool) is None:
        pytest.skip(f"{tool} is not installed")


def _md(folder: Path) -> str:
    return (folder / "modelDescription.xml").read_text()


def _vr(folder: Path, name: str) -> str:
    return re.search(rf'name="{name}" valueReference="(\d+)"', _md(folder)).group(1)


def _ident_token(folder: Path):
    md = _md(folder)
    return (re.search(r'<CoSimulation[^>]*modelIdentifier="([^"]+)"', md).group(1),
            re.search(r'(?:guid|instantiationToken)="([^"]+)"', md).group(1))


def _sources(folder: Path, version: int) -> list[Path]:
    if version == 2:
        files = re.findall(r'<File name="([^"]+)"', _md(folder))
    else:
        files = re.findall(r'<SourceFile name="([^"]+)"', (folder / "sources" / "buildDescription.xml").read_text())
    return [folder / "sources" / f for f in files]


def test_namespace_header_lists_every_external_name():
    _need("nm")
    try:
        from flexbeam.engine.build import compiler

        cc = compiler()
    except RuntimeError as exc:
        pytest.skip(str(exc))
    proc = subprocess.run([sys.executable, str(ROOT / "tools" / "fb_namespace.py"), "--check"], capture_output=True,
                          text=True, env={"CC": cc, "PATH": __import__("os").environ["PATH"]})
    assert proc.returncode == 0, proc.stderr


@linux
@pytest.mark.slow  # 10 s per version; the default run keeps its ~6 min budget (CI's second command runs both)
@pytest.mark.parametrize("version", [2, 3])
def test_two_source_fmus_link_into_one_program(built, version, tmp_path):
    _need("gcc")
    from flexbeam.fmu.build import fmi_headers

    dirs = [built.unzipped(n, version) for n in ("flying_wing", "conventional")]
    (ia, ta), (ib, tb) = (_ident_token(d) for d in dirs)
    assert ia != ib
    objects = []
    for k, d in enumerate(dirs):  # each FMU's sources as shipped: no override, their own prefix
        inc = d / "sources" / "include" / f"fmi{version}"
        for src in _sources(d, version):
            obj = tmp_path / f"{k}_{src.stem}.o"
            subprocess.run(["gcc", "-c", "-std=c99", "-O0", "-Wall", "-Wextra", "-Werror", f"-I{inc}", str(src), "-o",
                            str(obj)], check=True)
            objects.append(obj)
    exe = tmp_path / "two_fmus"
    subprocess.run(["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-DFMI_VERSION={version}",
                    f"-DA_PREFIX={ia}_", f"-DB_PREFIX={ib}_", f"-DA_ID={ia}", f"-DB_ID={ib}", f"-I{fmi_headers(2)}",
                    f"-I{fmi_headers(3)}", str(HERE / "two_fmus.c"), *map(str, objects), "-o", str(exe), "-ldl",
                    "-lm"], check=True)
    syms = subprocess.run(["nm", "--defined-only", str(exe)], capture_output=True, text=True, check=True).stdout
    assert re.search(rf"\b{ia}_fmi{version}DoStep\b", syms) and re.search(rf"\b{ib}_fmi{version}DoStep\b", syms)
    assert re.search(rf"\b{ia}_fb_engine_step\b", syms) and re.search(rf"\b{ib}_fb_engine_step\b", syms)
    assert not re.search(r"\s(fmi[23]DoStep|fb_engine_step)$", syms, re.M)  # no unprefixed name left
    vrs = []
    for d in dirs:  # the first control, then the outputs both aircraft have
        control = re.search(r'name="(\w+_rad)" valueReference="\d+" causality="input"', _md(d)).group(1)
        vrs.append(",".join(_vr(d, n) for n in (control, *GLOBAL_OUTPUTS)))
    out = subprocess.run([str(exe), str(dirs[0]), ta, vrs[0], str(dirs[1]), tb, vrs[1]], capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    v = dict(kv.split("=") for kv in out.stdout.split())
    assert float(v["max_rel_diff"]) <= 1e-12  # each linked FMU equals its shipped binary
    assert float(v["moved"]) > 1e-4 and float(v["apart"]) > 1e-3  # both ran, and they are two models


@linux
@pytest.mark.parametrize("version", [2, 3])
def test_binary_loads_on_glibc_2_17(built, version):
    """No symbol version newer than GLIBC_2.17 (pow, exp, log are pinned to GLIBC_2.2.5 on
    x86-64; glibc 2.29 gave them new versions); only libc and libm needed."""
    _need("objdump")
    binary = next(p for p in (built.unzipped("flying_wing", version) / "binaries").rglob("*.so"))
    table = subprocess.run(["objdump", "-T", str(binary)], capture_output=True, text=True, check=True).stdout
    versions = set(re.findall(r"\(?GLIBC_(\d+)\.(\d+)(?:\.\d+)?\)?", table))
    assert versions, table[:2000]
    newer = sorted(f"GLIBC_{a}.{b}" for a, b in versions if (int(a), int(b)) > (2, 17))
    assert not newer, [ln for ln in table.splitlines() if any(n in ln for n in newer)]
    dyn = subprocess.run(["objdump", "-p", str(binary)], capture_output=True, text=True, check=True).stdout
    assert set(re.findall(r"NEEDED\s+(\S+)", dyn)) <= {"libc.so.6", "libm.so.6"}


def _scenario(folder: Path, version: int) -> np.ndarray:
    """1 s of the flying wing with a flap step, every output after every 0.01 s step."""
    sys.path.insert(0, str(ROOT / "tests" / "fmu"))
    from fmi3_slave import FMU3Instance

    from flexbeam.fmu.fmu_slave import FMUSlave

    s = FMUSlave(folder, "cc") if version == 2 else FMU3Instance(folder, "cc")
    try:
        s.initialize()
        s.set(flap_rad=s.value("flap_rad") + 0.01)
        rows = []
        for _ in range(100):
            s.step(0.01)
            rows.append(s.get(list(OUTPUTS)))
        return np.array(rows)
    finally:
        s.close()


@linux
@pytest.mark.slow
@pytest.mark.parametrize("version", [2, 3])
def test_sources_build_with_gcc_and_clang_at_O0_and_O3_and_agree(built, version, tmp_path):
    """Issue 26 Build 4: gcc and clang, -O0 and -O3, -Wall -Wextra -Werror: the same outputs to
    1e-12 of their scale (bit for bit on x86-64, where neither contracts to FMA at -std=c99)."""
    compilers = [c for c in ("gcc", "clang") if shutil.which(c)]
    if len(compilers) < 2:
        pytest.skip(f"needs gcc and clang (found {compilers}; apt-get install clang)")
    src = built.unzipped("flying_wing", version)
    ref = _scenario(src, version)
    binary_name = next(p for p in (src / "binaries").rglob("*.so")).relative_to(src)
    for cc in compilers:
        for opt in ("-O0", "-O3"):
            d = tmp_path / f"{cc}{opt}"
            shutil.copytree(src, d)
            binary = d / binary_name
            binary.unlink()
            subprocess.run([cc, "-shared", "-fPIC", "-std=c99", opt, "-fvisibility=hidden", "-Wall", "-Wextra",
                            "-Werror", f"-DFMI{version}_OVERRIDE_FUNCTION_PREFIX",
                            f"-I{d / 'sources' / 'include' / f'fmi{version}'}", *map(str, _sources(d, version)),
                            "-o", str(binary), "-lm"], check=True)
            got = _scenario(d, version)
            scale = np.maximum(np.abs(ref).max(axis=0), 1e-300)
            np.testing.assert_array_less(np.abs(got - ref).max(axis=0) / scale, 1e-12 + 0 * scale,
                                         err_msg=f"{cc} {opt}")
