"""The compiled aerodynamics carry airfoil tables: fmu_src/engine/aero.c equals the Python
strips (flexbeam.aero.strip, the oracle checked by complex step in
tests/unit/test_airfoil_tables.py) to 1e-12, for the NACA 0015 table (periodic), the flat
plate and a partial table (linear beyond its ends), on strips and rigid surfaces, at random
states that reach every angle of attack."""
from __future__ import annotations

import zlib
from dataclasses import replace

import numpy as np
import pytest
from test_aero import CAero, _aircraft, _random_state, assert_equal

from flexbeam.aero.airfoils import AirfoilTable, flat_plate, naca0015_sk1981
from flexbeam.aero.data import Airfoil
from flexbeam.system.system import ReferenceSystem


def tabled(name: str):
    """An example with tables: the surfaces alternate NACA 0015 / a partial table, the rigid
    surfaces the flat plate; one surface keeps the linear model."""
    ac = _aircraft(name)
    t1 = naca0015_sk1981()
    a = np.radians(np.array([-20.0, -5.0, 0.0, 5.0, 20.0]))
    t2 = AirfoilTable(a, [-0.9, -0.5, 0.05, 0.6, 1.0], [0.2, 0.02, 0.01, 0.02, 0.2], [0.05, 0.02, 0.0, -0.02, -0.05])
    afs = [Airfoil("n", Cl_alpha=t1.lift_slope(), table=t1), Airfoil("p", Cl_alpha=t2.lift_slope(), table=t2)]
    surfaces = [replace(s, airfoil=afs[i % 2]) for i, s in enumerate(ac.aero.surfaces)]
    if len(surfaces) > 2:
        surfaces[-1] = ac.aero.surfaces[-1]
    fp = flat_plate()
    rigid = tuple(replace(r, airfoil=Airfoil("f", Cl_alpha=fp.lift_slope(), table=fp)) for r in ac.aero.rigid_surfaces)
    return replace(ac, aero=replace(ac.aero, surfaces=tuple(surfaces), rigid_surfaces=rigid))


@pytest.mark.parametrize("name,axes", [("conventional", True), ("conventional", False), ("hale_wing", False),
                                       ("flying_wing", True)])
def test_table_loads_equal_python(name, axes):
    ac = tabled(name)
    if axes and ac.boundary.kind == "clamped":
        pytest.skip("clamped: the three axes are always carried")
    s = ReferenceSystem(ac, inertial_axes=axes)
    assert s.aero.am.strips.has_tables
    c = CAero(s)
    rng = np.random.default_rng(zlib.crc32(f"{name}{axes}".encode()))
    L = s.layout
    try:
        for trial in range(3):
            z, u, lam = _random_state(s, rng, wind=trial > 0)
            z[:, 6:9] *= rng.uniform(0.0, 1.0, size=(L.n_elements, 1))  # slower: large angles
            z[:, 6:9] += rng.normal(scale=8.0, size=(L.n_elements, 3))
            assert_equal(c.element_loads(z, u, lam), s.aero.element_loads(z, u, lam), f"{name} ext")
            ext, jc = c.element_loads(z, u, lam, True)
            pext, jp = s.aero.element_loads(z, u, lam, True)
            assert set(jc) == set(jp), (set(jc), set(jp))
            for k in jp:
                assert_equal(jc[k], jp[k], f"{name} element_loads {k}")
            if s.aero.am.rigid.n:
                nn = L.n_nodes
                V = rng.normal(scale=10.0, size=(nn, 3))
                W = rng.normal(scale=0.3, size=(nn, 3))
                D = rng.normal(size=(nn, L.n_dir, 3))
                loads, jr = c.node_loads(V, W, D, u, True)
                pl, jpr = s.aero.node_loads(V, W, D, u, True)
                assert_equal(loads, pl, "node loads")
                for k in jpr:
                    assert_equal(jr[k], jpr[k], f"node_loads {k}")
    finally:
        c.close()


def test_tables_under_sanitizers(tmp_path_factory):
    """The table path of aero.c under AddressSanitizer / UBSan (test_aero_asan's program): no
    memory error, leak or undefined behaviour, outputs equal to Python's."""
    import os
    import subprocess

    import test_aero_asan as A

    from flexbeam.engine import build
    from flexbeam.engine.aero_data import aero_arrays
    from flexbeam.engine.datafile import write

    # the sanitizer program, built as test_aero_asan's fixture does
    try:
        cc = build.compiler()
    except build.CompilerNotFound as exc:
        pytest.skip(str(exc))
    exe = tmp_path_factory.mktemp("aero_asan_tables") / "test_aero_loop"
    srcs = [A.HERE / "test_aero_loop.c", build.ENGINE_DIR / "aero.c", build.ENGINE_DIR / "data.c"]
    proc = subprocess.run([*cc.split(), *A.FLAGS, f"-I{build.ENGINE_DIR}", *map(str, srcs), "-o", str(exe), "-lm"],
                          capture_output=True, text=True)
    if proc.returncode != 0 and "cannot find" in proc.stderr and "san" in proc.stderr:
        pytest.skip("no sanitizer runtime for this compiler")
    assert proc.returncode == 0, proc.stderr
    s = ReferenceSystem(tabled("conventional"), inertial_axes=True)
    L = s.layout
    rng = np.random.default_rng(5)
    z, u, lam = _random_state(s, rng)
    z[:, 6:9] += rng.normal(scale=15.0, size=(L.n_elements, 3))
    V = rng.normal(scale=10.0, size=(L.n_nodes, 3))
    W = rng.normal(scale=0.3, size=(L.n_nodes, 3))
    D = rng.normal(size=(L.n_nodes, L.n_dir, 3))
    arrays = aero_arrays(s)
    arrays.update({"test.z": z, "test.u": u, "test.lam": lam, "test.V": V, "test.W": W, "test.D": D,
                   "test.wind_error": np.int32(0)})
    tmp = tmp_path_factory.mktemp("tables_run")
    model, out = tmp / "model.fbm", tmp / "out.bin"
    write(model, arrays)
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
    proc = subprocess.run([str(exe), str(model), str(out), "3"], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stdout + proc.stderr
    got = np.fromfile(out, dtype="<f8")
    want = A._python_outputs(s, z, u, lam, V, W, D)
    assert got.size == sum(a.size for a in want)
    pos = 0
    for k, a in enumerate(want):
        assert_equal(got[pos:pos + a.size].reshape(a.shape), a, f"tables output {k}")
        pos += a.size
