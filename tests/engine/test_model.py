"""The compiled aircraft residual (fmu_src/engine/model.c) equals the numpy reference.

The reference :class:`flexbeam.system.system.ReferenceSystem` is the oracle: f(x, u), dR/dx,
E(u), dR/du and the support reaction of the engine must equal ReferenceSystem.f, .jacobian,
.rate_jacobian, .input_jacobian and .reaction to 1e-12 relative (to the largest magnitude of
each, row by row to the largest magnitude of the row, and for dR/du column by column to the
largest magnitude of the column), at random states, rates and inputs, for every example aircraft with its aerodynamics (strips with Peters inflow, fuselage,
rigid surfaces; also quasi-steady and with the three inertial axes carried so that winds act),
the same aircraft with the aerodynamics stripped, and small models built here to reach the
remaining branches (free structure with three carried axes, dead and follower loads and point
masses at the root, engines, clamped root with a point mass and a load on it).
"""
from __future__ import annotations

import dataclasses
import subprocess
import zlib
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from conftest import straight_beam

from flexbeam.aero.data import Aerodynamics, Engine
from flexbeam.engine import build, datafile
from flexbeam.engine.model_data import model_arrays, model_bytes, write_model
from flexbeam.model.aircraft import Boundary, NodalLoad, NodeRef, PointMass
from flexbeam.model.config import load_aircraft
from flexbeam.system.system import ReferenceSystem

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*.toml")) + sorted((ROOT / "examples" / "verification").glob("*.toml"))
TOL = 1e-12

try:
    build.compiler()
    HAVE_CC = True
except build.CompilerNotFound:
    HAVE_CC = False
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler")


def _stripped(ac):
    return dataclasses.replace(ac, aero=Aerodynamics())


def _point_mass(member, node, mass=2.0):
    return PointMass(NodeRef(member, node), mass, np.array([0.1, -0.05, 0.2]),
                     np.diag([0.3, 0.2, 0.4]) + 0.01, name=f"pm{node}")


def _built_cases():
    """Small models reaching the branches the example files do not."""
    free = straight_beam(8, kind="free", node=1, gravity=np.array([0.0, 0.0, -9.81]),
                         point_masses=(_point_mass("beam", 1), _point_mass("beam", 5)),
                         loads=(NodalLoad(NodeRef("beam", 1), np.array([1.0, 2.0, 3.0]), np.array([0.1, 0.2, 0.3])),
                                NodalLoad(NodeRef("beam", 9), np.array([0.0, 0.0, 5.0]), np.array([0.4, 0.0, 0.0]),
                                          follower=True)),
                         engines=(Engine("e1", NodeRef("beam", 5), np.array([1.0, 0.5, 0.0])),
                                  Engine("e2", NodeRef("beam", 1), np.array([0.0, 1.0, 0.0]))))
    clamped = straight_beam(6, kind="clamped", node=1, gravity=np.array([0.0, 0.0, -9.81]),
                            point_masses=(_point_mass("beam", 1), _point_mass("beam", 7)),
                            loads=(NodalLoad(NodeRef("beam", 1), np.array([1.0, 2.0, 3.0]), np.array([1.0, 0.0, 0.0])),
                                   NodalLoad(NodeRef("beam", 7), np.array([0.0, 3.0, 1.0]), np.zeros(3))),
                            engines=(Engine("e", NodeRef("beam", 1), np.array([1.0, 0.0, 0.0])),))
    follower_only = straight_beam(5, kind="free", node=3, gravity=np.array([0.0, 0.0, -9.81]),
                                  point_masses=(_point_mass("beam", 3),),
                                  loads=(NodalLoad(NodeRef("beam", 6), np.array([0.0, 1.0, 5.0]), np.zeros(3),
                                                   follower=True),))
    fw = _stripped(load_aircraft(ROOT / "examples" / "flying_wing.toml"))
    hale = _stripped(load_aircraft(ROOT / "examples" / "hale_wing.toml"))
    return {
        "free_dead_follower_engines": ReferenceSystem(free),
        "clamped_root_mass_and_loads": ReferenceSystem(clamped),
        "free_gravity_norm_row": ReferenceSystem(follower_only),
        "flying_wing_inertial_axes": ReferenceSystem(fw, inertial_axes=True),
        "hale_wing_free": ReferenceSystem(hale, boundary=Boundary("free", hale.boundary.at)),
        "flying_wing_modes": ReferenceSystem(load_aircraft(ROOT / "examples" / "flying_wing.toml")).stripped(),
    }


AERO_EXAMPLES = ("hale_wing", "flying_wing", "flying_wing_case1", "conventional")


def _aero_case(name: str) -> ReferenceSystem:
    """"<example>[/axes][/qs][/nograv][/kuessner]": the example with its aerodynamics; "axes": the
    three inertial axes carried (winds act on a free aircraft); "qs": quasi-steady (no inflow
    states); "nograv": without gravity (a free aircraft then carries no direction vector);
    "kuessner": the Kuessner gust model (gust-lag states on models with inflow and the three
    axes), otherwise the uniform one."""
    stem, *flags = name.split("/")
    ac = load_aircraft(ROOT / "examples" / f"{stem}.toml")
    gm = "kuessner" if "kuessner" in flags else "uniform"
    ac = dataclasses.replace(ac, aero=dataclasses.replace(ac.aero, gust_model=gm))
    if "qs" in flags:
        ac = dataclasses.replace(ac, aero=dataclasses.replace(ac.aero, inflow_states=0))
    if "nograv" in flags:
        ac = dataclasses.replace(ac, gravity=np.zeros(3))
    return ReferenceSystem(ac, inertial_axes="axes" in flags)


_CACHE: dict[str, ReferenceSystem] = {}


def _system(name: str) -> ReferenceSystem:
    if name not in _CACHE:
        if not any(k in _CACHE for k in ("tip_moment", "free_gravity_norm_row")):
            _CACHE.update({f"{p.stem}/stripped" if p.stem in AERO_EXAMPLES else p.stem:
                           ReferenceSystem(_stripped(load_aircraft(p))) for p in EXAMPLES})
            _CACHE.update(_built_cases())
        if name not in _CACHE:
            _CACHE[name] = _aero_case(name)
    return _CACHE[name]


STRUCTURE_CASES = [f"{p.stem}/stripped" if p.stem in AERO_EXAMPLES else p.stem for p in EXAMPLES] + [
    "free_dead_follower_engines", "clamped_root_mass_and_loads", "free_gravity_norm_row",
    "flying_wing_inertial_axes", "hale_wing_free", "flying_wing_modes"]
AERO_CASES = [*AERO_EXAMPLES, "flying_wing/axes", "flying_wing_case1/axes", "conventional/axes", "hale_wing/qs",
              "flying_wing/axes/qs", "conventional/qs", "conventional/axes/qs",
              "conventional/nograv", "flying_wing/qs/nograv",
              # Kuessner gust-lag states (clamped hale_wing carries the axes; the free ones with /axes)
              "hale_wing/kuessner", "flying_wing/axes/kuessner", "flying_wing_case1/axes/kuessner",
              "conventional/axes/kuessner", "conventional/kuessner"]
CASES = STRUCTURE_CASES + AERO_CASES


def _random_point(system: ReferenceSystem, rng):
    """A state around the undeformed one and inputs around the defaults, all components
    perturbed (forces and velocities by O(1..10), directions by O(0.3), inflow lambda_0 by
    O(1) m/s); density, controls and winds (where three axes carry them) at random too."""
    L = system.layout
    x = system.initial_state() + rng.normal(scale=0.3, size=L.n_x)
    x[: 12 * L.n_elements] += rng.normal(scale=20.0, size=12 * L.n_elements)
    x[L.node_vars()[:, 0:6].ravel()] += rng.normal(scale=3.0, size=6 * L.n_nodes)
    if L.n_strips:
        b = system.aero.inflow.b
        x[L.inflow_vars().ravel()] = (rng.normal(size=(L.n_strips, L.n_inflow)) / (np.abs(b) * L.n_inflow)).ravel()
    if L.n_gust:  # gust-lag states of O(1) m/s
        x[L.gust_vars().ravel()] = rng.normal(size=L.n_strips * L.n_gust)
    u = system.default_inputs() + rng.normal(scale=0.5, size=L.n_u)
    u[0] = 1.0 + 0.2 * rng.standard_normal()
    u[1:1 + 6 * L.n_loads] += rng.normal(scale=10.0, size=6 * L.n_loads)
    u[L.u_thrust] = rng.uniform(0.0, 50.0, size=L.n_engines)
    u[L.u_density] = rng.uniform(0.08, 1.3)
    u[L.u_controls] = rng.uniform(-0.2, 0.2, size=L.n_controls)
    if L.n_dir != 3:  # a wind needs the three inertial axes (Python refuses it otherwise)
        u[L.u_wind] = 0.0
        u[L.u_station_wind] = 0.0
    xdot = rng.normal(size=L.n_x)
    return xdot, x, u


def _rel(a, b) -> float:
    """max |a - b| relative to the largest magnitude."""
    a = a.toarray() if sp.issparse(a) else np.asarray(a)
    b = b.toarray() if sp.issparse(b) else np.asarray(b)
    scale = max(np.abs(a).max(), np.abs(b).max(), 1e-300)
    return float(np.abs(a - b).max() / scale)


def _rel_rows(a, b) -> float:
    """max over rows of max |a - b| relative to the row's largest magnitude."""
    a = a.toarray() if sp.issparse(a) else np.asarray(a)[:, None]
    b = b.toarray() if sp.issparse(b) else np.asarray(b)[:, None]
    scale = np.maximum(np.abs(a).max(axis=1), np.abs(b).max(axis=1))
    diff = np.abs(a - b).max(axis=1)
    return float(np.max(diff / np.where(scale > 0, scale, 1.0)))


@pytest.fixture(scope="module")
def native():
    from flexbeam.engine.model import NativeModel

    made = {}

    def get(name):
        if name not in made:
            made[name] = NativeModel(_system(name))
        return made[name]

    return get


@needs_cc
@pytest.mark.parametrize("name", CASES)
def test_f_jacobian_rate_equal_python(name, native):
    s = _system(name)
    nm = native(name)
    rng = np.random.default_rng(zlib.crc32(name.encode()))  # per case, the same in every run (str hash is salted)
    L = s.layout
    assert (nm.n, nm.nu) == (L.n_x, L.n_u)
    for _ in range(3):
        xdot, x, u = _random_point(s, rng)
        f_py, f_c = s.f(x, u), nm.f(x, u)
        assert np.abs(f_py).max() > 1.0  # the state is not trivial
        assert _rel(f_c, f_py) < TOL
        assert _rel_rows(f_c, f_py) < TOL
        J_py, J_c = s.jacobian(xdot, x, u), nm.jacobian(x, u)
        assert _rel(J_c, J_py) < TOL
        assert _rel_rows(J_c, J_py) < TOL
        E_py, E_c = s.rate_jacobian(u), nm.rate(u)
        assert _rel(E_c, E_py) < TOL
        assert _rel_rows(E_c, E_py) < TOL
        # the residual with a nonzero rate
        assert _rel(nm.residual(xdot, x, u), s.residual(xdot, x, u)) < TOL
    # the engine's pattern holds every entry Python's pattern can produce (also structural zeros)
    pat = s._pattern.assemble(np.ones(len(s._pattern.order)))
    pat.sum_duplicates()
    assert np.array_equal(pat.indptr, nm.indptr) and np.array_equal(pat.indices, nm.indices)


def _rel_cols(a, b) -> float:
    """max over columns of max |a - b| relative to the column's largest magnitude."""
    a, b = (m.toarray() if sp.issparse(m) else np.asarray(m) for m in (a, b))
    scale = np.maximum(np.abs(a).max(axis=0), np.abs(b).max(axis=0))
    return float(np.max(np.abs(a - b).max(axis=0) / np.where(scale > 0, scale, 1.0)))


@needs_cc
@pytest.mark.parametrize("name", CASES)
def test_input_jacobian_and_reaction_equal_python(name, native):
    """dR/du (fb_model_input_jac, analytic; the rate terms E(u) xdot bilinear in the density and
    the wind) at random states with a random rate and at rest, and the support reaction."""
    s = _system(name)
    nm = native(name)
    rng = np.random.default_rng(zlib.crc32(b"dRdu " + name.encode()))
    for _ in range(2):
        xdot, x, u = _random_point(s, rng)
        for xd in (xdot, np.zeros_like(xdot)):
            B_py, B_c = s.input_jacobian(xd, x, u), nm.input_jacobian(xd, x, u)
            L = s.layout
            if s.aircraft.has_gravity or L.n_loads or L.n_engines or s.aero is not None:
                assert abs(B_py).max() > 0.5  # the gravity, load, thrust, aerodynamic columns are there
            assert _rel(B_c, B_py) < TOL
            assert _rel_cols(B_c, B_py) < TOL
            assert _rel_rows(B_c, B_py) < TOL
        r_py, r_c = s.reaction(x, u), nm.reaction(x, u)
        assert np.abs(r_py).max() > 1.0
        assert np.abs(r_c - r_py).max() <= TOL * np.abs(r_py).max()


@needs_cc
def test_pattern_rows_unique_sorted(native):
    nm = native("flying_wing/axes")
    for j in range(nm.n):
        rows = nm.indices[nm.indptr[j]:nm.indptr[j + 1]]
        assert np.all(np.diff(rows) > 0)


@pytest.mark.parametrize("name", ["free_dead_follower_engines", "conventional/axes"])
def test_slot_map_reproduces_python_assembly(name, rng):
    """Scattering Python's block-order values through "pattern.slot" gives Python's matrix."""
    s = _system(name)
    a = model_arrays(s)
    vals = rng.standard_normal(len(s._pattern.order))
    mine = np.zeros(len(a["pattern.rowidx"]))
    np.add.at(mine, a["pattern.slot"], vals)
    M = sp.csc_matrix((mine, a["pattern.rowidx"], a["pattern.colptr"]), shape=s._pattern.shape)
    assert _rel(M, s._pattern.assemble(vals)) < 1e-15
    # E0 stored in the pattern equals the System's constant rate matrix
    E0 = sp.csc_matrix((a["sys.E0"], a["pattern.rowidx"], a["pattern.colptr"]), shape=s._pattern.shape)
    assert _rel(E0, s._E0) == 0.0


def test_data_round_trip(tmp_path):
    s = _system("clamped_root_mass_and_loads")
    arrays = model_arrays(s)
    path = write_model(s, tmp_path / "model.fbm")
    back = datafile.read(path)
    assert list(back) == list(arrays)
    for k, v in arrays.items():
        assert back[k].shape == np.shape(v), k
        assert back[k].dtype.kind == ("i" if np.asarray(v).dtype.kind in "biu" else "f"), k
        assert np.array_equal(back[k], v), k
    assert int(back["sys.format"]) == 1


@needs_cc
def test_model_from_file_image_equals(tmp_path, rng):
    from flexbeam.engine.model import NativeModel

    s = _system("l_frame")
    path = write_model(s, tmp_path / "l_frame.fbm")
    nm = NativeModel(data=path.read_bytes())
    _, x, u = _random_point(s, rng)
    assert _rel(nm.f(x, u), s.f(x, u)) < TOL
    assert _rel(nm.jacobian(x, u), s.jacobian(0 * x, x, u)) < TOL


@needs_cc
def test_bad_data_refused():
    from flexbeam.engine.model import EngineError, NativeModel

    s = _system("tip_moment")
    image = model_bytes(s)
    with pytest.raises(EngineError, match="malformed|checksum|too short") as err:
        NativeModel(data=image[: len(image) // 2])
    assert err.value.code == 2
    wrong = bytearray(image)
    wrong[8] = 9  # file format version
    with pytest.raises(EngineError, match="version 9") as err:
        NativeModel(data=bytes(wrong))
    assert err.value.code == 2
    arrays = model_arrays(s)
    with pytest.raises(EngineError, match="sys.format' = 9"):
        NativeModel(data=datafile.to_bytes({**arrays, "sys.format": np.int32(9)}))
    with pytest.raises(EngineError, match="no array 'mesh.T'"):
        NativeModel(data=datafile.to_bytes({k: v for k, v in arrays.items() if k != "mesh.T"}))
    with pytest.raises(EngineError, match="mesh.elem_nodes"):
        bad = arrays["mesh.elem_nodes"].copy()
        bad[3, 1] = 10_000
        NativeModel(data=datafile.to_bytes({**arrays, "mesh.elem_nodes": bad}))
    with pytest.raises(EngineError, match="mesh.compliance' has"):
        NativeModel(data=datafile.to_bytes({**arrays, "mesh.compliance": arrays["mesh.compliance"][:-1]}))
    with pytest.raises(EngineError, match="pattern.slot"):
        NativeModel(data=datafile.to_bytes({**arrays, "pattern.slot": arrays["pattern.slot"][:-5]}))


@needs_cc
def test_non_finite_inputs_and_states(native):
    from flexbeam.engine.model import EngineError

    s = _system("self_weight")
    nm = native("self_weight")
    x, u = s.initial_state(), s.default_inputs()
    u[0] = np.nan
    with pytest.raises(EngineError, match=r"u\[0\]") as err:
        nm.f(x, u)
    assert err.value.code == 1
    u = s.default_inputs()
    x[5] = np.inf
    with pytest.raises(EngineError, match="not finite") as err:
        nm.jacobian(x, u)
    assert err.value.code == 6
    with pytest.raises(ValueError, match="shape"):
        nm.f(x[:-1], u)


@needs_cc
def test_aero_terms_are_exercised(native):
    """The aerodynamic cases are not trivially equal: the density-proportional parts of f, dR/dx
    and E (aerodynamic loads, apparent mass) of the engine are nonzero and equal Python's."""
    s = _system("conventional/axes")
    assert s.aero.am.rigid.n and len(s.aero.am.fus_elems) and s.layout.n_strips and s.layout.n_dir == 3
    nm = native("conventional/axes")
    _, x, u = _random_point(s, np.random.default_rng(3))
    u0 = u.copy()
    u0[s.layout.u_density] = 0.0
    df_c, df_py = nm.f(x, u) - nm.f(x, u0), s.f(x, u) - s.f(x, u0)
    assert np.abs(df_py).max() > 1.0
    assert _rel(df_c, df_py) < 1e-11
    dJ_c = nm.jacobian(x, u) - nm.jacobian(x, u0)
    dJ_py = s.jacobian(0 * x, x, u) - s.jacobian(0 * x, x, u0)
    assert abs(dJ_py).max() > 1.0
    assert _rel(dJ_c, dJ_py) < 1e-11
    dE_c, dE_py = nm.rate(u) - nm.rate(u0), s.rate_jacobian(u) - s.rate_jacobian(u0)
    assert abs(dE_py).max() > 0.01
    assert _rel(dE_c, dE_py) < 1e-11


@needs_cc
def test_wind_without_three_axes_refused(native):
    from flexbeam.engine.model import EngineError

    s = _system("flying_wing")
    nm = native("flying_wing")
    _, x, u = _random_point(s, np.random.default_rng(4))
    u[s.layout.u_wind] = [1.0, 0.0, 0.0]
    with pytest.raises(EngineError, match="three inertial axes") as err:
        nm.f(x, u)
    assert err.value.code == 1


@needs_cc
@pytest.mark.slow  # 15 s; CI's second command runs it (the default run keeps its ~6 min budget)
def test_c_program_under_sanitizers(tmp_path, rng):
    """model.c created, evaluated and destroyed in a loop by a C program built with
    -std=c99 -Wall -Wextra -Werror -fsanitize=address,undefined; its results equal Python's."""
    cc = build.compiler()
    exe = tmp_path / "model_host"
    src = Path(__file__).with_name("model_host.c")
    cmd = [*cc.split(), "-std=c99", "-g", "-O1", "-Wall", "-Wextra", "-Werror", "-fsanitize=address,undefined",
           "-fno-sanitize-recover=all", f"-I{build.ENGINE_DIR}", *map(str, build.sources()), str(src), "-o", str(exe),
           "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0 and "sanitiz" in proc.stderr and "-Werror" not in proc.stderr:
        pytest.skip(f"the compiler cannot build with sanitizers: {proc.stderr[:300]}")
    assert proc.returncode == 0, proc.stderr
    for name in ("free_dead_follower_engines", "conventional/axes", "hale_wing"):
        s = _system(name)
        tag = name.replace("/", "_")
        model = write_model(s, tmp_path / f"{tag}.fbm")
        _, x, u = _random_point(s, rng)
        case = datafile.write(tmp_path / f"{tag}.case", {"test.x": x, "test.u": u})
        out = tmp_path / f"{tag}.out"
        run = subprocess.run([str(exe), str(model), str(case), str(out), "20"], capture_output=True, text=True,
                             env={"ASAN_OPTIONS": "detect_leaks=1", "PATH": "/usr/bin:/bin"}, timeout=120)
        if run.returncode != 0 and "LeakSanitizer does not work under ptrace" in run.stderr:
            run = subprocess.run([str(exe), str(model), str(case), str(out), "20"], capture_output=True, text=True,
                                 env={"ASAN_OPTIONS": "detect_leaks=0", "PATH": "/usr/bin:/bin"}, timeout=120)
        assert run.returncode == 0, run.stdout + run.stderr
        vals = np.fromfile(out, dtype="<f8")
        n = s.layout.n_x
        nnz = len(vals[n:]) // 2
        a = model_arrays(s)
        shape = (n, n)
        J = sp.csc_matrix((vals[n:n + nnz], a["pattern.rowidx"], a["pattern.colptr"]), shape=shape)
        E = sp.csc_matrix((vals[n + nnz:], a["pattern.rowidx"], a["pattern.colptr"]), shape=shape)
        assert _rel(vals[:n], s.f(x, u)) < TOL
        assert _rel(J, s.jacobian(0 * x, x, u)) < TOL
        assert _rel(E, s.rate_jacobian(u)) < TOL



@needs_cc
@pytest.mark.parametrize("name", ["free_dead_follower_engines", "conventional/axes", "hale_wing"])
def test_jacobian_matches_finite_differences(name, native):
    """The compiled dR/dx against central differences of the compiled f (independently of the
    Python Jacobian): step 1e-6 relative per unknown, errors seen ~1e-8 of the column scale, bound 1e-7."""
    s = _system(name)
    nm = native(name)
    _, x, u = _random_point(s, np.random.default_rng(11))
    J = nm.jacobian(x, u).toarray()
    cols = np.random.default_rng(12).choice(s.layout.n_x, size=60, replace=False)
    for j in cols:
        h = 1e-6 * max(1.0, abs(x[j]))
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        fd = (nm.f(xp, u) - nm.f(xm, u)) / (2 * h)
        scale = max(np.abs(fd).max(), np.abs(J[:, j]).max(), 1.0)
        assert np.abs(fd - J[:, j]).max() < 1e-7 * scale, f"column {j}"


@needs_cc
def test_dae_pointer_contract(native):
    """The fb_dae of fb_model_dae: sizes, the CSC pattern and the three callbacks, called
    through their function pointers as the stepper does."""
    import ctypes

    from flexbeam.engine.model import EngineError

    s = _system("flying_wing")
    nm = native("flying_wing")
    dp = ctypes.POINTER(ctypes.c_double)
    F = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, dp, dp, dp)
    R = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, dp, dp)

    class Dae(ctypes.Structure):
        _fields_ = [("n", ctypes.c_int), ("nu", ctypes.c_int), ("nnz", ctypes.c_int),
                    ("colptr", ctypes.POINTER(ctypes.c_int)), ("rowidx", ctypes.POINTER(ctypes.c_int)),
                    ("ctx", ctypes.c_void_p), ("f", F), ("jac", F), ("rate", R)]

    dae = Dae.from_address(nm.dae_pointer())
    L = s.layout
    assert (dae.n, dae.nu, dae.nnz) == (L.n_x, L.n_u, nm.nnz)
    assert np.array_equal(np.ctypeslib.as_array(dae.colptr, (dae.n + 1,)), nm.indptr)
    assert np.array_equal(np.ctypeslib.as_array(dae.rowidx, (dae.nnz,)), nm.indices)
    _, x, u = _random_point(s, np.random.default_rng(13))
    p = lambda a: a.ctypes.data_as(dp)  # noqa: E731
    out, vals = np.empty(dae.n), np.empty(dae.nnz)
    assert dae.f(dae.ctx, p(x), p(u), p(out)) == 0
    assert _rel(out, s.f(x, u)) < TOL
    assert dae.jac(dae.ctx, p(x), p(u), p(vals)) == 0
    assert _rel(sp.csc_matrix((vals, nm.indices, nm.indptr), shape=(dae.n, dae.n)), s.jacobian(0 * x, x, u)) < TOL
    assert dae.rate(dae.ctx, p(u), p(vals)) == 0
    assert _rel(sp.csc_matrix((vals, nm.indices, nm.indptr), shape=(dae.n, dae.n)), s.rate_jacobian(u)) < TOL
    u[0] = np.inf
    assert dae.f(dae.ctx, p(x), p(u), p(out)) == 1  # FB_ERR_INPUT
    with pytest.raises(EngineError):
        nm.f(x, u)
