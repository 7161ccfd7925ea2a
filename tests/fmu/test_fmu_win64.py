"""FMUs for Windows hosts: ``build_fmu(..., platforms="linux64,win64")`` cross-compiles the binary
with MinGW-w64 (flexbeam/fmu/platforms.py).

Default set: the platform names, and the clear failure without MinGW-w64 (before any work).
Slow set, where the tools are installed (Debian/Ubuntu: ``apt-get install mingw-w64 wine64``;
skipped with the reason otherwise): the win64 DLL imports only Windows' own DLLs and exports only
the FMI functions (``x86_64-w64-mingw32-objdump -p``), its sources cross-compile with -Werror,
and under Wine it gives the linux64
binary's outputs to 1e-9 of each output's scale, both run by one host (tests/fmu/text_host.c)
on the same time grid: trimmed in C at initialisation at another airspeed, then a flap step, an
updraft and a side gust, FMI 2.0 and 3.0.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from flexbeam.engine.build import CompilerNotFound
from flexbeam.fmu import platforms

HERE = Path(__file__).resolve().parent
EXAMPLES = HERE.parents[1] / "examples"
OBJDUMP = "x86_64-w64-mingw32-objdump"
# system DLLs a Windows binary may import: the kernel and the C runtime (msvcrt, or the UCRT's
# ucrtbase and its api-ms-win-crt-* forwarders in a UCRT toolchain)
SYSTEM_DLLS = re.compile(r"(?i)^(kernel32|msvcrt|ucrtbase|api-ms-win-crt-[a-z0-9-]+)\.dll$")


def _wine() -> str | None:
    return shutil.which("wine64") or shutil.which("wine")


def _need(*tools: str):
    missing = [t for t in tools if (t == "wine" and _wine() is None) or (t != "wine" and shutil.which(t) is None)]
    if missing:
        pytest.skip(f"needs {', '.join(missing)} (MinGW-w64 / Wine; Debian/Ubuntu: apt-get install mingw-w64 wine64)")
    if not sys.platform.startswith("linux") or platforms.native() is None or shutil.which("gcc") is None:
        pytest.skip("compares with the linux64 binary: needs Linux and gcc")


# ------------------------------------------------------------------ default set: no tools needed

def test_platform_names():
    here = platforms.native()
    assert platforms.targets() == [here]
    assert platforms.targets(f"{here.fmi2},win64") == [here, platforms.WIN64]
    # either FMI version's spelling, repeats dropped, order kept
    assert platforms.targets(["x86_64-windows", here.fmi3, "win64"]) == [platforms.WIN64, here]
    assert platforms.WIN64.folder(2) == "win64" and platforms.WIN64.folder(3) == "x86_64-windows"
    with pytest.raises(ValueError, match="'win32'.*win64 \\(x86_64-windows\\)"):
        platforms.targets("linux64,win32")
    with pytest.raises(ValueError, match="no platform given"):
        platforms.targets(" , ")


def _no_mingw(monkeypatch):
    real = shutil.which
    monkeypatch.setattr(platforms.shutil, "which", lambda name, *a, **k: None if "mingw" in name else real(name, *a, **k))


def test_win64_without_mingw_fails_clearly_before_the_trim(monkeypatch, tmp_path):
    import flexbeam.analysis.trim as trim_module
    from flexbeam.fmu import build_fmu

    _no_mingw(monkeypatch)

    def no_trim(*a, **k):  # the compiler is checked first: no trim is computed
        raise AssertionError("trimmed before checking the compilers")

    monkeypatch.setattr(trim_module, "trim", no_trim)
    with pytest.raises(CompilerNotFound, match="x86_64-w64-mingw32-gcc was not found.*apt-get install mingw-w64"):
        build_fmu(EXAMPLES / "flying_wing.toml", tmp_path, platforms="linux64,win64", validate=False)
    assert not list(tmp_path.iterdir())


def test_cli_platform_errors(monkeypatch, tmp_path, capsys):
    pytest.importorskip("fmpy")
    from flexbeam.cli import main
    from flexbeam.errors import EXIT_BAD_INPUT, EXIT_MISSING_DEPENDENCY

    src = str(EXAMPLES / "flying_wing.toml")
    assert main(["fmu", "build", src, "-o", str(tmp_path), "--platform", "win32"]) == EXIT_BAD_INPUT
    assert "--platform" in capsys.readouterr().err
    _no_mingw(monkeypatch)
    assert main(["fmu", "build", src, "-o", str(tmp_path), "--platform", "win64"]) == EXIT_MISSING_DEPENDENCY
    assert "apt-get install mingw-w64" in capsys.readouterr().err


# ------------------------------------------------------------------ slow set: MinGW-w64 and Wine

@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """The flying wing's FMU with linux64 and win64 binaries, per FMI version, unzipped."""
    pytest.importorskip("fmpy")
    from flexbeam.fmu import build_fmu

    root = tmp_path_factory.mktemp("win64") / "a folder with spaces"
    cache = {}

    def get(version: int) -> Path:
        _need(platforms.MINGW_CC)
        if version not in cache:
            fmu = build_fmu(EXAMPLES / "flying_wing.toml", root / f"fw{version}.fmu", fmi_version=version,
                            platforms="linux64,win64")
            with zipfile.ZipFile(fmu) as z:
                z.extractall(root / f"fw{version}")
            cache[version] = root / f"fw{version}"
        return cache[version]

    return get


def _binary(d: Path, target, version: int) -> Path:
    (b,) = (d / "binaries" / target.folder(version)).iterdir()
    return b


def _exports(dll: Path) -> tuple[set, set]:
    """(imported DLL names, exported symbol names) of a PE binary."""
    text = subprocess.run([OBJDUMP, "-p", str(dll)], capture_output=True, text=True, check=True).stdout
    imports = set(re.findall(r"DLL Name: (\S+)", text))
    table = text.split("[Ordinal/Name Pointer] Table", 1)[1].split("\n\n", 1)[0]
    exports = set(re.findall(r"\[\s*\d+\]\s+(\S+)", table))
    return imports, exports


@pytest.mark.slow
@pytest.mark.parametrize("version", [2, 3])
def test_win64_binary_needs_only_system_dlls_and_exports_only_fmi(fmus, version):
    _need(OBJDUMP)
    d = fmus(version)
    imports, exports = _exports(_binary(d, platforms.WIN64, version))
    assert imports and all(SYSTEM_DLLS.match(n) for n in imports), imports  # no libgcc_s / libwinpthread
    assert exports and all(n.startswith(f"fmi{version}") for n in exports), sorted(exports)
    # the same functions as the linux64 binary exports (hidden visibility there)
    so = _binary(d, platforms.native(), version)
    nm = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True, check=True).stdout
    assert exports == {line.split()[-1] for line in nm.splitlines() if " T " in line}
    md = (d / "modelDescription.xml").read_text()
    ident = re.search(r'modelIdentifier="([^"]+)"', md).group(1)
    assert _binary(d, platforms.WIN64, version).name == f"{ident}.dll"


@pytest.mark.slow
@pytest.mark.parametrize("version", [2, 3])
def test_win64_sources_compile_without_warnings(fmus, version, tmp_path):
    """The FMU's own sources, cross-compiled with -Werror (the tests' warning policy)."""
    from flexbeam.fmu.build import compile_binary

    d = fmus(version)
    out = compile_binary(d / "sources", version, tmp_path / "w.dll", extra=("-Werror",), target=platforms.WIN64)
    assert out.stat().st_size > 0


def _vr(md: str, name: str) -> str:
    return re.search(rf'name="{name}" valueReference="(\d+)"', md).group(1)


def _windows_path(p: Path) -> str:
    """Wine's name of a local path (drive Z: is / in a new prefix)."""
    return "Z:" + str(p).replace("/", "\\")


def _fmi_includes() -> list[str]:
    """-I flags of the standard FMI 2.0 and 3.0 headers text_host.c includes: FMPy's folder
    (``fmi_headers()``), or the vendored ones, a folder per version (``fmi_headers(version)``)."""
    from flexbeam.fmu.build import fmi_headers

    try:
        return [f"-I{fmi_headers()}"]
    except TypeError:
        return [f"-I{fmi_headers(v)}" for v in (2, 3)]


def _host(tmp: Path, cc: str, suffix: str, flags=(), libs=()) -> Path:
    out = tmp / f"text_host{suffix}"
    subprocess.run([cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", *flags, *_fmi_includes(),
                    str(HERE / "text_host.c"), "-o", str(out), *libs], check=True, capture_output=True, text=True)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("version", [2, 3])
def test_win64_fmu_under_wine_equals_linux64(fmus, version, tmp_path):
    _need(platforms.MINGW_CC, "wine")
    d = fmus(version)
    md = (d / "modelDescription.xml").read_text()
    token = re.search(r'(?:guid|instantiationToken)="([^"]+)"', md).group(1)
    outputs = re.findall(r'name="([^"]+)" valueReference="(\d+)" causality="output" variability="continuous"', md)
    names = [n for n, _ in outputs]
    # trimmed in C at initialisation at 22 m/s (the build's trim: 20 m/s), then a flap step, an
    # updraft and a side gust: every output moves
    changes = [(_vr(md, "trim_airspeed_m_s"), 22.0, -1.0), (_vr(md, "flap_rad"), -0.02, 0.3),
               (_vr(md, "wind_down_m_s"), -1.0, 0.8), (_vr(md, "wind_east_m_s"), 1.0, 1.2)]
    args = ["0.01", "300", str(len(changes)), *[str(x) for c in changes for x in c], *[vr for _, vr in outputs]]

    res = d / "resources"
    linux = _host(tmp_path, "gcc", "", libs=("-ldl",))
    lib = _binary(d, platforms.native(), version)
    loc = res.as_uri() if version == 2 else str(res) + "/"
    run = subprocess.run([str(linux), str(version), str(lib), loc, token, *args], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr
    ref = np.loadtxt(run.stdout.splitlines())

    exe = _host(tmp_path, platforms.MINGW_CC, ".exe", flags=("-static-libgcc",))
    dll = _binary(d, platforms.WIN64, version)
    loc = ("file:///" + _windows_path(res).replace("\\", "/").replace(" ", "%20") if version == 2
           else _windows_path(res) + "\\")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    # a new prefix per run; no Mono/Gecko installers, no Wine debug channels
    env.update(WINEPREFIX=str(tmp_path / "wineprefix"), WINEDEBUG="-all", WINEDLLOVERRIDES="mscoree,mshtml=")
    run = subprocess.run([_wine(), str(exe), str(version), _windows_path(dll), loc, token, *args], capture_output=True,
                         text=True, env=env, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    rows = [line for line in run.stdout.splitlines() if re.match(r"^[-0-9]", line)]
    win = np.loadtxt(rows)

    assert win.shape == ref.shape == (301, 1 + len(names))
    assert np.array_equal(win[:, 0], ref[:, 0])
    scale = np.abs(ref[:, 1:]).max(axis=0)
    diff = np.abs(win[:, 1:] - ref[:, 1:]).max(axis=0)
    worst = {n: f"{dv:.3g} of {s:.3g}" for n, dv, s in zip(names, diff, scale) if dv > 1e-9 * s}
    assert not worst, worst
    # the run is not trivial: trimmed at 22 m/s, the gusts move the lateral outputs
    assert abs(ref[0, 1 + names.index("airspeed_m_s")] - 22.0) < 1e-6
    assert scale[names.index("beta_rad")] > 1e-3 and scale[names.index("roll_rad")] > 1e-4
    rel = diff / np.where(scale > 0, scale, 1)
    k = int(np.argmax(rel))
    print(f"FMI {version}: largest win64 - linux64 difference {rel[k]:.2e} of the output's scale ({names[k]}: "
          f"{diff[k]:.3g} of {scale[k]:.4g}) over {len(names)} outputs x {len(ref)} points; "
          f"{int(np.sum(diff == 0))} outputs equal bit for bit")
