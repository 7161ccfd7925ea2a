"""The compiled aerodynamics (fmu_src/engine/aero.c) equal flexbeam.system.aero_coupling.AeroCoupling.

The Python AeroCoupling is the oracle (its Jacobians are checked against complex step in
tests/unit/test_jacobians.py), so every C output is compared with the Python array of the same
name at random states, inputs and inflow states, to 1e-12 relative to the array's largest entry.
One finite-difference check of the C d(ext)/dz guards the harness itself.
"""
from __future__ import annotations

import ctypes
import zlib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import flexbeam as fb
from flexbeam.engine import build
from flexbeam.engine.aero_data import aero_arrays
from flexbeam.engine.datafile import to_bytes
from flexbeam.system.system import ReferenceSystem

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
RTOL = 1e-12
MSG_LEN = 512


class _Data(ctypes.Structure):
    _fields_ = [("count", ctypes.c_int), ("entries", ctypes.c_void_p), ("owned", ctypes.c_void_p)]


class _LoadsJac(ctypes.Structure):
    _fields_ = [(n, ctypes.c_void_p) for n in ("dz", "dlam", "drho", "dwind", "dctrl", "strip_dwind", "fus_dwind")]


class _NodeJac(ctypes.Structure):
    _fields_ = [(n, ctypes.c_void_p) for n in ("dY", "dD", "drho", "dwind", "dctrl")]


class AeroError(RuntimeError):
    """A nonzero return code of the C aero module (code and message)."""

    def __init__(self, code: int, msg: str):
        super().__init__(f"[{code}] {msg}")
        self.code = code


def _lib():
    try:
        path = build.library(extra=("-Werror",))
    except build.CompilerNotFound as exc:  # pragma: no cover
        pytest.skip(str(exc))
    lib = ctypes.CDLL(str(path))
    vp, i = ctypes.c_void_p, ctypes.c_int
    lib.fb_data_parse.argtypes = [ctypes.c_char_p, ctypes.c_size_t, vp, ctypes.c_char_p]
    lib.fb_data_free.argtypes = [vp]
    lib.fb_aero_size.restype = ctypes.c_size_t
    lib.fb_aero_init.argtypes = [vp, vp, i, i, ctypes.c_char_p]
    lib.fb_aero_free.argtypes = [vp]
    lib.fb_aero_element_loads.argtypes = [vp, vp, vp, vp, vp, vp, ctypes.c_char_p]
    lib.fb_aero_element_rate.argtypes = [vp, vp, vp]
    lib.fb_aero_inflow_rate_rows.argtypes = [vp, vp, vp]
    lib.fb_aero_inflow_f.argtypes = [vp, vp, vp, vp, vp, vp, vp, vp, ctypes.c_char_p]
    lib.fb_aero_node_loads.argtypes = [vp, vp, vp, vp, vp, vp, vp, ctypes.c_char_p]
    lib.fb_aero_element_loads_g.argtypes = [vp, vp, vp, vp, vp, vp, vp, vp, ctypes.c_char_p]
    lib.fb_aero_inflow_f_g.argtypes = [vp, vp, vp, vp, vp, vp, vp, vp, vp, vp, vp, ctypes.c_char_p]
    lib.fb_aero_gust_f.argtypes = [vp, vp, vp, vp, vp, vp, vp, vp, vp, ctypes.c_char_p]
    for name in ("fb_data_parse", "fb_aero_init", "fb_aero_element_loads", "fb_aero_inflow_f", "fb_aero_node_loads",
                 "fb_aero_element_loads_g", "fb_aero_inflow_f_g", "fb_aero_gust_f"):
        getattr(lib, name).restype = i
    return lib


def _p(a):
    return None if a is None else a.ctypes.data


def _c(a):
    return np.ascontiguousarray(a, dtype=float)


class CAero:
    """ctypes binding of fb_aero for one System: the AeroCoupling methods, C-evaluated."""

    def __init__(self, system: ReferenceSystem):
        self.lib = lib = _lib()
        L = system.layout
        self.ne, self.nz, self.nd = L.n_elements, L.elem_width, L.n_dir
        am = system.aero.am
        self.ns, self.nf, self.nr = am.strips.n, len(am.fus_elems), am.rigid.n
        self.N = 0 if system.aero.inflow is None else system.aero.inflow.n_states
        self.nc = L.n_controls
        self.msg = ctypes.create_string_buffer(MSG_LEN)
        blob = to_bytes(aero_arrays(system))
        self.data = _Data()
        self._check(lib.fb_data_parse(blob, len(blob), ctypes.byref(self.data), self.msg))
        self.a = ctypes.create_string_buffer(lib.fb_aero_size())
        rc = lib.fb_aero_init(self.a, ctypes.byref(self.data), self.ne, self.nz, self.msg)
        if rc:
            lib.fb_aero_free(self.a)
            self._check(rc)

    def close(self):
        self.lib.fb_aero_free(self.a)
        self.lib.fb_data_free(ctypes.byref(self.data))

    def _check(self, rc):
        if rc:
            raise AeroError(rc, self.msg.value.decode())

    def element_loads(self, z, u, lam, with_jacobian=False):
        z, u, lam = _c(z), _c(u), _c(lam)
        ext = np.empty((self.ne, 6))
        jac = None
        arrays = {}
        if with_jacobian:
            arrays = {"dz": np.empty((self.ne, 6, self.nz)), "dlam": np.empty((self.ns, 6, self.N)),
                      "drho": np.empty((self.ne, 6)), "dwind": np.empty((self.ne, 6, 3)),
                      "dctrl": np.empty((self.ne, 6, self.nc))}
            if self.nd == 3 and self.ns:
                arrays["strip_dwind"] = np.empty((self.ns, 6, 3))
            if self.nd == 3 and self.nf:
                arrays["fus_dwind"] = np.empty((self.nf, 6, 3))
            jac = _LoadsJac(**{k: _p(v) for k, v in arrays.items()})
        self._check(self.lib.fb_aero_element_loads(self.a, _p(z), _p(u), _p(lam), _p(ext),
                                                   None if jac is None else ctypes.byref(jac), self.msg))
        return (ext, arrays) if with_jacobian else ext

    # ---- with the Kuessner gust-lag states g (ns, ng)
    def element_loads_g(self, z, u, lam, g, with_jacobian=False):
        z, u, lam, g = _c(z), _c(u), _c(lam), _c(g)
        ext = np.empty((self.ne, 6))
        arrays, jac, dgust = {}, None, None
        if with_jacobian:
            arrays = {"dz": np.empty((self.ne, 6, self.nz)), "dlam": np.empty((self.ns, 6, self.N)),
                      "drho": np.empty((self.ne, 6)), "dwind": np.empty((self.ne, 6, 3)),
                      "dctrl": np.empty((self.ne, 6, self.nc)), "strip_dwind": np.empty((self.ns, 6, 3))}
            if self.nf:
                arrays["fus_dwind"] = np.empty((self.nf, 6, 3))
            jac = _LoadsJac(**{k: _p(v) for k, v in arrays.items()})
            dgust = arrays["dgust"] = np.empty((self.ns, 6, g.shape[1]))
        self._check(self.lib.fb_aero_element_loads_g(self.a, _p(z), _p(u), _p(lam), _p(g), _p(ext),
                                                     None if jac is None else ctypes.byref(jac), _p(dgust), self.msg))
        return (ext, arrays) if with_jacobian else ext

    def inflow_f_g(self, z, u, lam, g, with_jacobian=False):
        z, u, lam, g = _c(z), _c(u), _c(lam), _c(g)
        r = np.empty((self.ns, self.N))
        j = {}
        if with_jacobian:
            j = {"dz": np.empty((self.ns, self.N, self.nz)), "dlam": np.empty((self.ns, self.N, self.N)),
                 "dwind": np.empty((self.ns, self.N, 3)), "dstation": np.empty((self.ns, self.N, 3)),
                 "dgust": np.empty((self.ns, self.N, g.shape[1]))}
        self._check(self.lib.fb_aero_inflow_f_g(self.a, _p(z), _p(u), _p(lam), _p(g), _p(r), _p(j.get("dz")),
                                                _p(j.get("dlam")), _p(j.get("dwind")), _p(j.get("dstation")),
                                                _p(j.get("dgust")), self.msg))
        return (r, j) if with_jacobian else r

    def gust_f(self, z, u, g, with_jacobian=False):
        z, u, g = _c(z), _c(u), _c(g)
        ng = g.shape[1]
        r = np.empty((self.ns, ng))
        j = {}
        if with_jacobian:
            j = {"dz": np.empty((self.ns, ng, self.nz)), "dg": np.empty((self.ns, ng, ng)),
                 "dwind": np.empty((self.ns, ng, 3)), "dstation": np.empty((self.ns, ng, 3))}
        self._check(self.lib.fb_aero_gust_f(self.a, _p(z), _p(u), _p(g), _p(r), _p(j.get("dz")), _p(j.get("dg")),
                                            _p(j.get("dwind")), _p(j.get("dstation")), self.msg))
        return (r, j) if with_jacobian else r

    def element_rate(self, u):
        out = np.empty((self.ns, 6, 6 + 3 * self.nd))
        self.lib.fb_aero_element_rate(self.a, _p(_c(u)), _p(out))
        return out

    def inflow_rate_rows(self, u):
        out = np.empty((self.ns, self.N, 6 + 3 * self.nd))
        self.lib.fb_aero_inflow_rate_rows(self.a, _p(_c(u)), _p(out))
        return out

    def inflow_f(self, z, u, lam, with_jacobian=False):
        z, u, lam = _c(z), _c(u), _c(lam)
        r = np.empty((self.ns, self.N))
        j = {}
        if with_jacobian:
            j = {"dz": np.empty((self.ns, self.N, self.nz)), "dlam": np.empty((self.ns, self.N, self.N)),
                 "dwind": np.empty((self.ns, self.N, 3))}
        self._check(self.lib.fb_aero_inflow_f(self.a, _p(z), _p(u), _p(lam), _p(r), _p(j.get("dz")),
                                              _p(j.get("dlam")), _p(j.get("dwind")), self.msg))
        return (r, j) if with_jacobian else r

    def node_loads(self, V, W, D, u, with_jacobian=False):
        V, W, D, u = _c(V), _c(W), _c(D), _c(u)
        loads = np.empty((self.nr, 6))
        arrays = {}
        jac = None
        if with_jacobian:
            arrays = {"dY": np.empty((self.nr, 6, 6)), "dD": np.empty((self.nr, 6, self.nd, 3)),
                      "drho": np.empty((self.nr, 6)), "dwind": np.empty((self.nr, 6, 3)),
                      "dctrl": np.empty((self.nr, 6, self.nc))}
            jac = _NodeJac(**{k: _p(v) for k, v in arrays.items()})
        self._check(self.lib.fb_aero_node_loads(self.a, _p(V), _p(W), _p(D), _p(u), _p(loads),
                                                None if jac is None else ctypes.byref(jac), self.msg))
        return (loads, arrays) if with_jacobian else loads


# ---------------------------------------------------------------------------- cases

def _aircraft(name, quasi_steady=False, gust_model="uniform"):
    """An example aircraft; "NAME:no_gravity" drops gravity (a free model carrying no axes)."""
    name, _, variant = name.partition(":")
    ac = fb.load_aircraft(EXAMPLES / f"{name}.toml")
    if variant == "no_gravity":
        ac = replace(ac, gravity=np.zeros(3))
    elif variant == "all_terms":
        ac = _all_terms(ac)
    # (these cases: the uniform gust model; the Kuessner gust-lag terms: test_gust_lag_terms_equal_python)
    ac = replace(ac, aero=replace(ac.aero, gust_model=gust_model))
    if quasi_steady:
        ac = replace(ac, aero=replace(ac.aero, inflow_states=0))
    return ac


def _all_terms(ac):
    """``ac`` with every coefficient the examples leave at zero made nonzero: Cl0, Cm0, Cm_alpha,
    Cd_delta2, gains other than 1, a control on the rigid surfaces, a tapered fuselage (radius
    slope: the slender-body lift term), elastic axis off the aerodynamic centre."""
    from flexbeam.aero.data import Airfoil, ControlEffect

    af = Airfoil("all", Cl_alpha=5.7, Cl0=0.31, Cd0=0.021, Cm0=-0.047, Cm_alpha=0.13)
    ctl = ControlEffect(ac.controls[0].name, Cl_delta=1.9, Cm_delta=-0.41, Cd_delta2=0.37, gain=-0.7)
    aero = ac.aero
    surfaces = tuple(replace(sf, airfoil=af, control=ctl, elastic_axis=0.37, aerodynamic_center=0.23)
                     for sf in aero.surfaces)
    rigid = tuple(replace(r, airfoil=af, control=replace(ctl, gain=0.55), incidence=0.05) for r in aero.rigid_surfaces)
    fus = tuple(replace(f, radius=np.linspace(0.2, 0.6, len(f.radius))) for f in aero.fuselages)
    return replace(ac, aero=replace(aero, surfaces=surfaces, rigid_surfaces=rigid, fuselages=fus))


CASES = [("hale_wing", False, False), ("flying_wing", False, False), ("flying_wing", True, False),
         ("flying_wing_case1", False, False), ("flying_wing_case1", True, False),
         ("conventional", False, False), ("conventional", True, False),
         # quasi-steady variants (inflow_states = 0: no inflow, no apparent mass)
         ("hale_wing", False, True), ("flying_wing", True, True), ("conventional", True, True),
         ("conventional", False, True),
         # free, without gravity: no inertial axes carried (n_dir = 0)
         ("conventional:no_gravity", False, False), ("flying_wing:no_gravity", False, True),
         # every coefficient and term nonzero (the examples leave Cl0, Cm_alpha, Cd_delta2, ... at 0)
         ("conventional:all_terms", True, False), ("conventional:all_terms", False, False),
         ("conventional:all_terms", True, True)]


def _system(name, axes, qs):
    ac = _aircraft(name, qs)
    if axes and ac.boundary.kind == "clamped":
        pytest.skip("clamped: the three axes are always carried")
    s = ReferenceSystem(ac, inertial_axes=axes)
    assert s.layout.n_dir == 0 or not name.endswith(":no_gravity")
    return s


def _random_state(s: ReferenceSystem, rng, wind=True):
    """Random element averages z, inputs u (density, winds, controls, station winds) and inflow."""
    L = s.layout
    ne, nd = L.n_elements, L.n_dir
    z = rng.normal(size=(ne, L.elem_width))
    z[:, 6:9] = rng.normal(scale=3.0, size=(ne, 3)) + np.array([0.0, -20.0, 1.0])  # ~20 m/s along -b2
    z[:, 9:12] = rng.normal(scale=0.3, size=(ne, 3))
    if nd:
        z[:, 12:] = rng.normal(size=(ne, 3 * nd)) / np.sqrt(3)
    u = s.default_inputs()
    u[L.u_density] = rng.uniform(0.08, 1.3)
    u[L.u_controls] = rng.uniform(-0.2, 0.2, size=L.n_controls)
    if wind and nd == 3:
        u[L.u_wind] = rng.normal(scale=5.0, size=3)
        u[L.u_station_wind] = rng.normal(scale=2.0, size=3 * L.n_stations)
    N = 0 if s.aero.inflow is None else s.aero.inflow.n_states
    # lambda_0 = b . lam / 2 of order 1 m/s (the weights b reach hundreds for N = 6)
    lam = rng.normal(size=(s.aero.am.strips.n if N else 0, N)) / (np.abs(s.aero.inflow.b) * N if N else 1.0)
    return z, u, lam


def assert_equal(c, p, what):
    c, p = np.asarray(c), np.asarray(p)
    assert c.shape == p.shape, f"{what}: shape {c.shape} != Python's {p.shape}"
    scale = max(float(np.max(np.abs(p), initial=0.0)), 1e-300)
    err = float(np.max(np.abs(c - p), initial=0.0))
    assert err <= RTOL * scale, f"{what}: max |C - Python| = {err:.3e}, {err / scale:.2e} relative"


@pytest.fixture(scope="module")
def lib():
    return _lib()


@pytest.mark.parametrize("name,axes,qs", CASES)
def test_element_terms_equal_python(name, axes, qs, lib):
    s = _system(name, axes, qs)
    c = CAero(s)
    rng = np.random.default_rng(zlib.crc32(f"{name}{axes}{qs}".encode()))
    try:
        for trial in range(3):
            z, u, lam = _random_state(s, rng, wind=trial > 0)
            assert_equal(c.element_loads(z, u, lam), s.aero.element_loads(z, u, lam), f"{name} ext")
            ext, jc = c.element_loads(z, u, lam, True)
            pext, jp = s.aero.element_loads(z, u, lam, True)
            assert_equal(ext, pext, f"{name} ext (with Jacobian)")
            assert set(jc) == set(jp), (set(jc), set(jp))
            for k in jp:
                assert_equal(jc[k], jp[k], f"{name} element_loads {k}")
            assert_equal(c.element_rate(u), s.aero.element_rate(u), f"{name} element_rate")
            if c.N:
                assert_equal(c.inflow_rate_rows(u), s.aero.inflow_rate_rows(u), f"{name} inflow_rate_rows")
                assert_equal(c.inflow_f(z, u, lam), s.aero.inflow_f(z, u, lam), f"{name} inflow_f")
                r, ijc = c.inflow_f(z, u, lam, True)
                pr, ijp = s.aero.inflow_f(z, u, lam, True)
                assert_equal(r, pr, f"{name} inflow_f (with Jacobian)")
                for k in ijp:
                    assert_equal(ijc[k], ijp[k], f"{name} inflow_f {k}")
    finally:
        c.close()


KUESSNER_CASES = ["hale_wing", "flying_wing", "flying_wing_case1", "conventional", "conventional:all_terms"]


@pytest.mark.parametrize("name", KUESSNER_CASES)
def test_gust_lag_terms_equal_python(name, lib):
    """With the Kuessner gust-lag states (flexbeam.aero.gust): element loads, the inflow and
    gust-lag equations and their Jacobians (also d/d station wind and d/d g), the rate rows
    (uniform wind only), all equal to AeroCoupling's; the plain functions refuse without g."""
    s = ReferenceSystem(_aircraft(name, gust_model="kuessner"), inertial_axes=True)
    L = s.layout
    assert L.n_gust == 3
    c = CAero(s)
    rng = np.random.default_rng(zlib.crc32(f"kuessner{name}".encode()))
    try:
        for trial in range(3):
            z, u, lam = _random_state(s, rng, wind=trial > 0)
            g = rng.normal(scale=2.0, size=(L.n_strips, L.n_gust))
            assert_equal(c.element_loads_g(z, u, lam, g), s.aero.element_loads(z, u, lam, g=g), f"{name} ext")
            ext, jc = c.element_loads_g(z, u, lam, g, True)
            pext, jp = s.aero.element_loads(z, u, lam, True, g=g)
            assert_equal(ext, pext, f"{name} ext (with Jacobian)")
            assert set(jc) == set(jp), (set(jc), set(jp))
            for k in jp:
                assert_equal(jc[k], jp[k], f"{name} element_loads {k}")
            assert_equal(c.element_rate(u), s.aero.element_rate(u), f"{name} element_rate")
            assert_equal(c.inflow_rate_rows(u), s.aero.inflow_rate_rows(u), f"{name} inflow_rate_rows")
            assert_equal(c.inflow_f_g(z, u, lam, g), s.aero.inflow_f(z, u, lam, g=g), f"{name} inflow_f")
            r, ijc = c.inflow_f_g(z, u, lam, g, True)
            pr, ijp = s.aero.inflow_f(z, u, lam, True, g=g)
            assert_equal(r, pr, f"{name} inflow_f (with Jacobian)")
            assert set(ijc) == set(ijp)
            for k in ijp:
                assert_equal(ijc[k], ijp[k], f"{name} inflow_f {k}")
            assert_equal(c.gust_f(z, u, g), s.aero.gust_f(z, u, g), f"{name} gust_f")
            r, gjc = c.gust_f(z, u, g, True)
            pr, gjp = s.aero.gust_f(z, u, g, True)
            assert_equal(r, pr, f"{name} gust_f (with Jacobian)")
            assert set(gjc) == set(gjp)
            for k in gjp:
                assert_equal(gjc[k], gjp[k], f"{name} gust_f {k}")
        with pytest.raises(AeroError, match="gust-lag states"):
            c.element_loads(z, u, lam)
    finally:
        c.close()


@pytest.mark.parametrize("name,axes,qs", [cs for cs in CASES if cs[0].startswith("conventional")])
def test_rigid_surface_loads_equal_python(name, axes, qs, lib):
    s = _system(name, axes, qs)
    assert s.aero.am.rigid.n, "the conventional aircraft has a rigid vertical tail"
    c = CAero(s)
    rng = np.random.default_rng(7)
    L = s.layout
    try:
        for trial in range(3):
            _, u, _ = _random_state(s, rng, wind=trial > 0)
            nn = L.n_nodes
            V = rng.normal(scale=3.0, size=(nn, 3)) + np.array([-20.0, 0.0, 1.0])
            W = rng.normal(scale=0.3, size=(nn, 3))
            D = rng.normal(size=(nn, L.n_dir, 3))
            assert_equal(c.node_loads(V, W, D, u), s.aero.node_loads(V, W, D, u), "node loads")
            loads, jc = c.node_loads(V, W, D, u, True)
            pl, jp = s.aero.node_loads(V, W, D, u, True)
            assert_equal(loads, pl, "node loads (with Jacobian)")
            assert set(jc) == set(jp)
            for k in jp:
                assert_equal(jc[k], jp[k], f"node_loads {k}")
    finally:
        c.close()


def test_wind_without_three_axes_is_an_input_error(lib):
    """Python raises ValueError for a wind on a model carrying one axis; C returns FB_ERR_INPUT."""
    s = ReferenceSystem(_aircraft("flying_wing"))
    assert s.layout.n_dir == 1
    c = CAero(s)
    rng = np.random.default_rng(3)
    try:
        z, u, lam = _random_state(s, rng, wind=False)
        u[s.layout.u_wind.start + 2] = 1.0
        with pytest.raises(ValueError, match="three inertial axes"):
            s.aero.element_loads(z, u, lam)
        for call in (lambda: c.element_loads(z, u, lam), lambda: c.element_loads(z, u, lam, True),
                     lambda: c.inflow_f(z, u, lam, True)):
            with pytest.raises(AeroError, match="three inertial axes") as err:
                call()
            assert err.value.code == 1  # FB_ERR_INPUT
        u[s.layout.u_wind] = 0.0
        u[s.layout.u_station_wind.start + 4] = 0.5  # a station wind alone is refused too
        with pytest.raises(AeroError, match="three inertial axes"):
            c.element_loads(z, u, lam)
    finally:
        c.close()


def test_still_air_jacobian_is_finite(lib):
    """V_T = 0 (still air at a strip) must give the Python's finite Jacobian, not NaN."""
    s = ReferenceSystem(_aircraft("hale_wing"))
    c = CAero(s)
    try:
        z, u, lam = _random_state(s, np.random.default_rng(5), wind=False)
        u[s.layout.u_wind] = 0.0
        z[:, 6:12] = 0.0
        ext, jc = c.element_loads(z, u, lam, True)
        pext, jp = s.aero.element_loads(z, u, lam, True)
        assert np.all(np.isfinite(jc["dz"]))
        for k in jp:
            assert_equal(jc[k], jp[k], f"still air {k}")
        r, ijc = c.inflow_f(z, u, lam, True)
        assert_equal(ijc["dz"], s.aero.inflow_f(z, u, lam, True)[1]["dz"], "still air inflow dz")
    finally:
        c.close()


def test_dz_matches_finite_differences(lib):
    """Sanity check of the harness: the C d(ext)/dz and d(inflow_f)/dz against central differences
    of the C values (conventional aircraft with every term nonzero and three axes: strips, tapered
    fuselage, winds, controls, inflow)."""
    s = ReferenceSystem(_aircraft("conventional:all_terms"), inertial_axes=True)
    c = CAero(s)
    try:
        z, u, lam = _random_state(s, np.random.default_rng(11))
        _, jc = c.element_loads(z, u, lam, True)
        _, ijc = c.inflow_f(z, u, lam, True)
        e = s.aero.am.strip_elems
        h = 1e-6
        fd = np.zeros_like(jc["dz"])
        fdi = np.zeros_like(ijc["dz"])
        for j in range(z.shape[1]):
            zp, zm = z.copy(), z.copy()
            zp[:, j] += h
            zm[:, j] -= h
            fd[:, :, j] = (c.element_loads(zp, u, lam) - c.element_loads(zm, u, lam)) / (2 * h)
            fdi[:, :, j] = (c.inflow_f(zp, u, lam) - c.inflow_f(zm, u, lam)) / (2 * h)
        # central differences: error ~ h^2 f''' + eps f / h, ~1e-7 of the loads here
        assert np.max(np.abs(fd - jc["dz"])) <= 1e-6 * np.max(np.abs(jc["dz"]))
        assert np.max(np.abs(fdi - ijc["dz"])) <= 1e-6 * np.max(np.abs(ijc["dz"]))
        assert np.any(jc["dz"][e, :, 12:] != 0)  # the wind-through-axes part is exercised
    finally:
        c.close()


def test_no_aero_system_gives_empty_module(lib):
    from conftest import straight_beam

    s = ReferenceSystem(straight_beam(4))
    arrays = aero_arrays(s)
    assert arrays == {"aero.present": 0}
    blob = to_bytes(arrays)
    msg = ctypes.create_string_buffer(MSG_LEN)
    data = _Data()
    assert lib.fb_data_parse(blob, len(blob), ctypes.byref(data), msg) == 0
    a = ctypes.create_string_buffer(lib.fb_aero_size())
    assert lib.fb_aero_init(a, ctypes.byref(data), s.layout.n_elements, s.layout.elem_width, msg) == 0
    ext = np.full((s.layout.n_elements, 6), np.nan)
    u = s.default_inputs()
    z = np.zeros((s.layout.n_elements, s.layout.elem_width))
    assert lib.fb_aero_element_loads(a, _p(z), _p(u), None, _p(ext), None, msg) == 0
    assert np.all(ext == 0)
    lib.fb_aero_free(a)
    lib.fb_data_free(ctypes.byref(data))


def test_init_rejects_mismatched_model(lib):
    s = ReferenceSystem(_aircraft("hale_wing"))
    blob = to_bytes(aero_arrays(s))
    msg = ctypes.create_string_buffer(MSG_LEN)
    data = _Data()
    assert lib.fb_data_parse(blob, len(blob), ctypes.byref(data), msg) == 0
    a = ctypes.create_string_buffer(lib.fb_aero_size())
    rc = lib.fb_aero_init(a, ctypes.byref(data), s.layout.n_elements + 1, s.layout.elem_width, msg)
    assert rc == 2 and b"do not fit the model" in msg.value  # FB_ERR_DATA
    lib.fb_aero_free(a)
    lib.fb_data_free(ctypes.byref(data))


@pytest.mark.parametrize("edit,text", [
    (lambda a: a.pop("aero.strip.Cla"), b"aero.strip.Cla"),
    (lambda a: a.__setitem__("aero.strip_elems", a["aero.strip_elems"] + 1000), b"aero.strip_elems"),
    (lambda a: a.__setitem__("aero.fus_radius", a["aero.fus_radius"][:-1]), b"aero.fus_radius"),
    (lambda a: a.__setitem__("aero.u_wind", np.int32(10 ** 6)), b"input layout")])
def test_init_names_the_bad_array(lib, edit, text):
    """Missing, short or out-of-range aero arrays are FB_ERR_DATA with the array named."""
    s = ReferenceSystem(_aircraft("conventional"))
    arrays = aero_arrays(s)
    edit(arrays)
    blob = to_bytes(arrays)
    msg = ctypes.create_string_buffer(MSG_LEN)
    data = _Data()
    assert lib.fb_data_parse(blob, len(blob), ctypes.byref(data), msg) == 0
    a = ctypes.create_string_buffer(lib.fb_aero_size())
    rc = lib.fb_aero_init(a, ctypes.byref(data), s.layout.n_elements, s.layout.elem_width, msg)
    assert rc == 2 and text in msg.value, msg.value
    lib.fb_aero_free(a)
    lib.fb_data_free(ctypes.byref(data))
