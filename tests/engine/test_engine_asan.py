"""The engine (fb_engine.h) under -Wall -Wextra -Werror and AddressSanitizer + UBSan.

tests/engine/engine_check.c is compiled with every engine source and run on the image of the
flying wing at its trim (three inertial axes, a 1-cos gust; with the Kuessner gust-lag states
and with the uniform gust model): create/destroy in a loop, a short
march equal to the optimised library's (1e-9 relative), bit-identical save/restore, bad states
(FB_ERR_STATE), non-finite inputs (FB_ERR_INPUT, no NaN state), a step that cannot converge
(halved, then FB_ERR_NEWTON), a truncated image.  Memory errors, leaks and undefined behaviour
fail the run.
"""
from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

import flexbeam as fb
from flexbeam.engine import build, datafile
from flexbeam.engine.data import write_engine

HERE = Path(__file__).resolve().parent
EX = HERE.parents[1] / "examples"
FLAGS = ("-std=c99", "-O1", "-g", "-fno-omit-frame-pointer", "-Wall", "-Wextra", "-Werror",
         "-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all")


# both runs are in the slow set (CI's second command; 16 s each): the default run keeps its ~6 min
# budget, and its sanitizer coverage is tests/c's regression host over the sanitized FMU binaries
@pytest.mark.slow
@pytest.mark.parametrize("gust_model", ["kuessner", "uniform"])
def test_engine_under_sanitizers(tmp_path, gust_model):
    try:
        cc = build.compiler()
    except build.CompilerNotFound as exc:
        pytest.skip(str(exc))
    from flexbeam.engine.native import NativeEngine

    exe = tmp_path / "engine_check"
    cmd = [*cc.split(), *FLAGS, f"-I{build.ENGINE_DIR}", f"-I{build.INCLUDE_DIR}", str(HERE / "engine_check.c"),
           *map(str, build.sources()), "-o", str(exe), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0 and "san" in proc.stderr and ("cannot find" in proc.stderr or "unrecognized" in proc.stderr):
        pytest.skip(f"no sanitizer runtime for this compiler: {proc.stderr[-300:]}")
    assert proc.returncode == 0, proc.stderr
    from dataclasses import replace

    ac = fb.load_aircraft(EX / "flying_wing.toml")
    s = fb.System(replace(ac, aero=replace(ac.aero, gust_model=gust_model)), inertial_axes=True)
    assert (s.layout.n_gust == 3) == (gust_model == "kuessner")
    tr = fb.trim(s)
    write_engine(s, tmp_path / "model.fbm", tr.x, tr.u, attitude=tr.attitude())
    gust = fb.DiscreteGust(3.0, 10.0, front=1.0)
    eng = NativeEngine(s, tr.x, tr.u, attitude=tr.attitude())
    eng.set_gust_field(gust)
    y = []
    for _ in range(20):
        eng.step(0.01)
        y.append(eng.outputs())
    assert np.ptp(np.array(y)[:, eng.output_names.index("alpha_rad")]) > 1e-3  # the gust was met
    datafile.write(tmp_path / "expected.fbm", {"y": np.array(y), "dt": np.float64(0.01), "tol": np.float64(1e-9),
                                               "gust": np.r_[gust.amplitude, gust.length, gust.front, gust.direction]})
    run = subprocess.run([str(exe), str(tmp_path / "model.fbm"), str(tmp_path / "expected.fbm"), "3"],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "engine_check: 0 failures" in run.stdout
