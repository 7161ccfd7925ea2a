"""The wheel carries the compiled engine: built by ``pip wheel .`` (setup.py's build step), installed
into a fresh virtual environment and run with no C compiler on PATH and ``CC`` unset, a short
simulation runs on the native engine, the wheel's library, and nothing is compiled (the engine
cache stays empty).  Slow set: the wheel's build compiles the engine (~10-25 s)."""
from __future__ import annotations

import json
import os
import re
import shutil
import site
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

import pytest

from flexbeam.engine import build

ROOT = Path(__file__).resolve().parents[1]
# what an sdist holds: the metadata, the build step and the packages
PROJECT = ("pyproject.toml", "setup.py", "README.md", "LICENSE", "flexbeam", "cosim", "fmu_src")

# run in the fresh environment, with the aircraft file as argv[1]: where flexbeam and its engine
# library come from, whether a compiler is visible, and a short march on the native engine
PROBE = r"""
import json, shutil, sys
import flexbeam
from flexbeam.engine import binding, build

ac = flexbeam.load_aircraft(sys.argv[1])
tr = flexbeam.trim(ac)
h = flexbeam.simulate(ac, tr, t_end=0.2, dt=0.01, inputs={"flap_rad": tr.controls_rad["flap"] + 0.02})
print(json.dumps({
    "flexbeam": flexbeam.__file__, "library": binding._LIB._name if binding._LIB is not None else None,
    "bundled": str(build.bundled()), "unavailable": binding.unavailable_reason(),
    "compilers": [c for c in ("cc", "gcc", "clang") if shutil.which(c)],
    "pitch_rad": [float(v) for v in h.outputs["pitch_rad"]],
}))
"""


def _site_packages() -> list[str]:
    """This environment's package folders (numpy, scipy, numba, ... for the fresh one)."""
    return [p for p in dict.fromkeys([*site.getsitepackages(), sysconfig.get_paths()["purelib"]]) if Path(p).is_dir()]


@pytest.mark.slow
def test_wheel_runs_the_native_engine_without_a_compiler(tmp_path):
    try:
        build.compiler()
    except build.CompilerNotFound as exc:
        pytest.skip(f"building the wheel compiles the engine: {exc}")
    src = tmp_path / "src"
    src.mkdir()
    for name in PROJECT:
        p = ROOT / name
        if p.is_dir():
            shutil.copytree(p, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.so", "*.dylib", "*.dll"))
        else:
            shutil.copy2(p, src / name)
    dist = tmp_path / "dist"
    run = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", str(dist), str(src)],
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]

    # the wheel: this platform's, for any Python 3, with the library of these sources
    (whl,) = dist.glob("*.whl")
    plat = sysconfig.get_platform().replace("-", "_").replace(".", "_")
    assert re.fullmatch(rf"flexbeam-[^-]+-py3-none-{plat}\.whl", whl.name), whl.name
    lib_name = f"flexbeam/engine/lib/{build.library_name(build.source_hash())}"
    with zipfile.ZipFile(whl) as z:
        assert lib_name in z.namelist()
        assert "Root-Is-Purelib: false" in z.read(next(n for n in z.namelist() if n.endswith(".dist-info/WHEEL"))).decode()

    # a fresh environment; the dependencies come from this one's folders, appended after its own
    # (a path line of a .pth file: the editable install's hooks in them are not run)
    env_dir = tmp_path / "fresh venv"
    venv.EnvBuilder(with_pip=True).create(env_dir)  # ensurepip: offline
    py = env_dir / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    run = subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(whl)],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    platlib = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['platlib'])"],
                                  capture_output=True, text=True, check=True).stdout.strip())
    (platlib / "dependencies.pth").write_text("\n".join(_site_packages()) + "\n")

    cache = tmp_path / "engine cache"
    env = {k: v for k, v in os.environ.items() if k not in ("CC", "PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env.update(PATH=str(py.parent), FLEXBEAM_CACHE=str(cache))  # no cc, gcc or clang on PATH
    run = subprocess.run([str(py), "-c", PROBE, str(ROOT / "examples" / "flying_wing.toml")], capture_output=True,
                         text=True, env=env, cwd=tmp_path, timeout=900)
    assert run.returncode == 0, run.stderr[-3000:]
    got = json.loads(run.stdout.strip().splitlines()[-1])
    assert got["compilers"] == []
    assert Path(got["flexbeam"]).is_relative_to(platlib)  # the wheel's package, not this checkout
    assert got["unavailable"] is None and got["library"] == got["bundled"]  # the native engine, the wheel's library
    assert Path(got["library"]).is_relative_to(platlib)
    assert not cache.exists()  # nothing was compiled
    # the same march as this checkout's engine (compiled from the same sources with the same flags)
    import flexbeam

    ac = flexbeam.load_aircraft(ROOT / "examples" / "flying_wing.toml")
    tr = flexbeam.trim(ac)
    h = flexbeam.simulate(ac, tr, t_end=0.2, dt=0.01, inputs={"flap_rad": tr.controls_rad["flap"] + 0.02})
    ref = [float(v) for v in h.outputs["pitch_rad"]]
    assert len(got["pitch_rad"]) == len(ref) > 10
    assert max(abs(a - b) for a, b in zip(got["pitch_rad"], ref)) <= 1e-12 * max(abs(b) for b in ref)
