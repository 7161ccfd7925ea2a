"""The aero module under AddressSanitizer and UndefinedBehaviorSanitizer.

tests/engine/test_aero_loop.c (compiled here with -std=c99 -Wall -Wextra -Werror
-fsanitize=address,undefined) reads a model file written by flexbeam.engine.aero_data plus a
random state, inits / evaluates / frees the module in a loop and writes its outputs, which must
equal AeroCoupling's (1e-12 relative): memory errors, leaks and undefined behaviour fail the run.
"""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from test_aero import _aircraft, _random_state, assert_equal

from flexbeam.engine import build
from flexbeam.engine.aero_data import aero_arrays
from flexbeam.engine.datafile import write
from flexbeam.system.system import ReferenceSystem

HERE = Path(__file__).resolve().parent
FLAGS = ("-std=c99", "-O1", "-g", "-fno-omit-frame-pointer", "-Wall", "-Wextra", "-Werror",
         "-fsanitize=address,undefined", "-fno-sanitize-recover=all")


@pytest.fixture(scope="module")
def program(tmp_path_factory):
    try:
        cc = build.compiler()
    except build.CompilerNotFound as exc:
        pytest.skip(str(exc))
    exe = tmp_path_factory.mktemp("aero_asan") / "test_aero_loop"
    srcs = [HERE / "test_aero_loop.c", build.ENGINE_DIR / "aero.c", build.ENGINE_DIR / "data.c"]
    cmd = [*cc.split(), *FLAGS, f"-I{build.ENGINE_DIR}", *map(str, srcs), "-o", str(exe), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0 and "cannot find" in proc.stderr and "san" in proc.stderr:
        pytest.skip(f"no sanitizer runtime for this compiler: {proc.stderr[-300:]}")
    assert proc.returncode == 0, proc.stderr
    return exe


def _python_outputs(s, z, u, lam, V, W, D, g=None):
    """AeroCoupling's arrays in the order test_aero_loop.c writes them (``g``: the gust-lag
    states of a model with them)."""
    ac, L = s.aero, s.layout
    N = 0 if ac.inflow is None else ac.inflow.n_states
    ns, nr, nd = ac.am.strips.n, ac.am.rigid.n, L.n_dir
    ext, j = ac.element_loads(z, u, lam, True, g=g)
    out = [ext, j["dz"], j["dlam"], j["drho"], j["dwind"], j["dctrl"], ac.element_rate(u)]
    if N:
        r, ij = ac.inflow_f(z, u, lam, True, g=g)
        out += [ac.inflow_rate_rows(u), r, ij["dz"], ij["dlam"], ij["dwind"]]
    else:
        out += [np.zeros((ns, 0, 6 + 3 * nd)), np.zeros((ns, 0)), np.zeros((ns, 0, L.elem_width)),
                np.zeros((ns, 0, 0)), np.zeros((ns, 0, 3))]
    if nr:
        nl, nj = ac.node_loads(V, W, D, u, True)
        out += [nl, nj["dY"], nj["dD"], nj["drho"], nj["dwind"], nj["dctrl"]]
    if L.n_gust:
        gr, gj = ac.gust_f(z, u, g, True)
        out += [j["dgust"], ij["dstation"], ij["dgust"], gr, gj["dz"], gj["dg"], gj["dwind"], gj["dstation"]]
    return out


@pytest.mark.parametrize("name,axes,qs,gm", [("flying_wing", True, False, "uniform"),
                                             ("conventional", True, False, "uniform"),
                                             ("conventional", False, False, "uniform"),
                                             ("hale_wing", False, True, "uniform"),
                                             ("conventional:all_terms", True, False, "uniform"),
                                             # Kuessner gust-lag states (the _g functions and gust_f)
                                             ("hale_wing", False, False, "kuessner"),
                                             ("conventional:all_terms", True, False, "kuessner")])
def test_aero_under_sanitizers(program, tmp_path, name, axes, qs, gm):
    s = ReferenceSystem(_aircraft(name, qs, gust_model=gm), inertial_axes=axes)
    L = s.layout
    assert (L.n_gust == 3) == (gm == "kuessner")
    rng = np.random.default_rng(21)
    z, u, lam = _random_state(s, rng)
    g = rng.normal(scale=2.0, size=(L.n_strips, L.n_gust)) if L.n_gust else None
    V = rng.normal(scale=3.0, size=(L.n_nodes, 3)) + np.array([-20.0, 0.0, 1.0])
    W = rng.normal(scale=0.3, size=(L.n_nodes, 3))
    D = rng.normal(size=(L.n_nodes, L.n_dir, 3))
    arrays = aero_arrays(s)
    arrays.update({"test.z": z, "test.u": u, "test.lam": lam, "test.V": V, "test.W": W, "test.D": D,
                   "test.wind_error": np.int32(L.n_dir != 3)})
    if g is not None:
        arrays["test.g"] = g
    model, out = tmp_path / "model.fbm", tmp_path / "out.bin"
    write(model, arrays)
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
    proc = subprocess.run([str(program), str(model), str(out), "3"], capture_output=True, text=True, env=env,
                          timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stdout + proc.stderr
    got = np.fromfile(out, dtype="<f8")
    want = _python_outputs(s, z, u, lam, V, W, D, g)
    assert got.size == sum(a.size for a in want), (got.size, [a.shape for a in want])
    pos = 0
    for k, a in enumerate(want):
        assert_equal(got[pos:pos + a.size].reshape(a.shape), a, f"{name} output {k}")
        pos += a.size
