"""Airfoil tables over the full range of angle of attack: data, interpolation, loads, Newton.

Sources: Sheldahl & Klimas (1981), SAND80-2114 (NACA 0015 at Re = 1e6, NACA 0012 at Re = 2e6,
docs/references.md [SK81]); the flat plate's C_N = 2 sin(alpha) (Hoerner 1965, [Hoe65]); Fritsch & Carlson (1980)
for the monotone C1 interpolant ([FC80]).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import hale_section, straight_beam
from test_jacobians import aero_model, assert_jacobians, random_rates_and_inputs

from flexbeam.aero.airfoils import AirfoilTable, builtin, flat_plate, naca0012_sk1981, naca0015_sk1981
from flexbeam.aero.data import Aerodynamics, Airfoil, ControlEffect, Flight, LiftingSurface
from flexbeam.errors import ConfigError
from flexbeam.model.aircraft import Control
from flexbeam.system.system import ReferenceSystem

# a few rows of SAND80-2114's NACA 0015, Re = 1e6 table: alpha (deg), Cl, Cd
SK81_ROWS = [(0, 0.0, 0.0074), (5, 0.55, 0.0091), (12, 1.0971, 0.0186), (13, 1.0957, 0.0205),
             (18, 0.8566, 0.1450), (45, 1.05, 1.075), (90, 0.09, 1.80), (135, -0.93, 1.085),
             (170, -0.85, 0.14), (180, 0.0, 0.025)]


def test_naca0015_reproduces_the_published_table():
    """At the report's angles the interpolant returns its numbers (to rounding), mirrored for
    negative angles (symmetric section: Cl odd, Cd even)."""
    tab = naca0015_sk1981()
    for deg, cl, cd in SK81_ROWS:
        for sign in (1, -1):
            (v_cl, v_cd, v_cm), _ = tab.evaluate(np.array(np.radians(sign * deg)))
            assert abs(v_cl - sign * cl) < 1e-12 and abs(v_cd - cd) < 1e-12 and v_cm == 0.0
    # attached range: 0.11 per deg from the table (0.1100 per deg up to 7 deg)
    assert abs(tab.lift_slope() - 0.11 * 180 / np.pi) < 1e-9
    assert abs(tab.zero_lift_alpha()) < 1e-12
    assert abs(np.degrees(tab.stall_alpha()) - 12.5) < 0.5  # Cl max between 12 and 13 deg


# a few rows of SAND80-2114's NACA 0012 table (Table 2; Re = 2e6 to 25 deg, all Reynolds
# numbers beyond): alpha (deg), Cl, Cd; and its moment measured at Re = 1.76e6 (deg, Cm)
SK81_0012_ROWS = [(0, 0.0, 0.0064), (8, 0.88, 0.0105), (13, 1.2169, 0.0172), (16, 0.9221, 0.0237),
                  (17, 0.7826, 0.138), (25, 0.9352, 0.42), (45, 1.085, 1.075), (90, 0.07, 1.80),
                  (135, -0.945, 1.085), (170, -0.85, 0.14), (180, 0.0, 0.025)]
SK81_0012_CM = [(4, 0.003), (10, 0.009), (14, 0.021), (15, -0.050), (20, -0.099)]


def test_naca0012_reproduces_the_published_table():
    """NACA 0012 at the report's angles: Cl, Cd (to rounding) mirrored for negative angles;
    the measured Cm to 20 deg; beyond it the derived moment -C_N (x_cp - 1/4) (centre of
    pressure at the mid-chord at 90 deg: -0.45 = -1.8 / 4, and at the three-quarter chord at
    180 deg); attached slope 0.11 per deg and stall at 13 deg as in the table."""
    tab = naca0012_sk1981()
    for deg, cl, cd in SK81_0012_ROWS:
        for sign in (1, -1):
            (v_cl, v_cd, _), _ = tab.evaluate(np.array(np.radians(sign * deg)))
            assert abs(v_cl - sign * cl) < 1e-12 and abs(v_cd - cd) < 1e-12
    for deg, cm in SK81_0012_CM:
        (_, _, v_cm), _ = tab.evaluate(np.radians(np.array([deg, -deg])))
        np.testing.assert_allclose(v_cm, [cm, -cm], atol=1e-12)
    a = np.radians(np.array([20.0, 45.0, 90.0, 135.0, 170.0]))
    (cl, cd, cm), _ = tab.evaluate(a)
    cn = cl * np.cos(a) + cd * np.sin(a)
    xcp = 0.25 + np.where(a <= np.pi / 2, 0.126 + (0.25 - 0.126) * (np.degrees(a) - 20) / 70,
                          0.25 + 0.25 * (np.degrees(a) - 90) / 90)
    np.testing.assert_allclose(cm, -cn * (xcp - 0.25), atol=2e-3)  # 0.126: rounded at 20 deg
    assert abs(cm[2] + 0.45) < 1e-12
    assert abs(tab.lift_slope() - 0.11 * 180 / np.pi) < 1e-9 and abs(tab.zero_lift_alpha()) < 1e-12
    assert abs(np.degrees(tab.stall_alpha()) - 13.0) < 0.5


def test_flat_plate_normal_force():
    """Cl = 2 sin a cos a, Cd = 2 sin^2 a at the nodes; between them the cubic stays within
    2e-3 of the formula (5 deg spacing)."""
    tab = flat_plate()
    a = np.radians(np.arange(-180.0, 180.1, 5.0))
    (cl, cd, _), _ = tab.evaluate(a)
    np.testing.assert_allclose(cl, np.sin(2 * a), atol=1e-12)
    np.testing.assert_allclose(cd, 2 * np.sin(a) ** 2, atol=1e-12)
    mid = a[:-1] + np.radians(2.5)
    (cl, cd, _), _ = tab.evaluate(mid)
    assert np.abs(cl - np.sin(2 * mid)).max() < 2e-3
    assert np.abs(cd - 2 * np.sin(mid) ** 2).max() < 2e-3
    (_, _, cm), _ = tab.evaluate(np.radians(np.array([90.0, -90.0])))
    np.testing.assert_allclose(cm, [-0.5, 0.5], atol=1e-12)  # C_N = 2 at the mid-chord


@pytest.mark.parametrize("name", ["naca0015_sk1981_re1e6", "naca0012_sk1981_re2e6", "flat_plate"])
def test_interpolant_is_c1_and_its_slope_is_exact(name):
    """Values and slopes agree from both sides of every node (C1), across +-180 deg too, and
    the analytic slope equals the complex-step derivative."""
    tab = builtin(name)
    eps = 1e-9
    for xk in tab.alpha[1:-1]:
        (vl, dl), (vr, dr) = tab.evaluate(np.array(xk - eps)), tab.evaluate(np.array(xk + eps))
        assert np.abs(vl - vr).max() < 1e-6 and np.abs(dl - dr).max() < 1e-5
    (vl, dl), (vr, dr) = tab.evaluate(np.array(np.pi - eps)), tab.evaluate(np.array(-np.pi + eps))
    assert np.abs(vl - vr).max() < 1e-6 and np.abs(dl - dr).max() < 1e-5
    a = np.random.default_rng(3).uniform(-np.pi, np.pi, 200)
    v, d = tab.evaluate(a + 1e-30j)
    np.testing.assert_allclose(v.imag / 1e-30, d.real, rtol=1e-12, atol=1e-12)


def test_monotone_between_monotone_data():
    """Fritsch-Carlson: no overshoot, the interpolant stays within each interval's data."""
    tab = naca0015_sk1981()
    x = tab.alpha
    for k in range(len(x) - 1):
        (v, _), = [tab.evaluate(np.linspace(x[k], x[k + 1], 21))]
        for row, y in zip(v, (tab.Cl, tab.Cd, tab.Cm)):
            assert row.min() >= min(y[k], y[k + 1]) - 1e-12 and row.max() <= max(y[k], y[k + 1]) + 1e-12


def test_partial_table_extends_linearly():
    tab = AirfoilTable(np.radians([-10.0, 0.0, 10.0]), [-1.0, 0.0, 1.0], [0.02, 0.01, 0.02], [0.0, 0.0, 0.0])
    assert not tab.periodic and tab.alpha_range == (np.radians(-10.0), np.radians(10.0))
    (cl, _, _), (d, _, _) = tab.evaluate(np.radians(np.array([20.0])))
    slope = 1.0 / np.radians(10.0)
    assert abs(cl[0] - 2.0) < 1e-12 and abs(d[0] - slope) < 1e-12


def tabled(af_table):
    """aero_model with its airfoil's table set (the linear coefficients of the table)."""
    ac = aero_model("free", 4)
    af = Airfoil("t", Cl_alpha=af_table.lift_slope(), table=af_table)
    surfaces = tuple(replace(s, airfoil=af) for s in ac.aero.surfaces)
    rigid = tuple(replace(r, airfoil=af) for r in ac.aero.rigid_surfaces)
    return replace(ac, aero=replace(ac.aero, surfaces=surfaces, rigid_surfaces=rigid))


@pytest.mark.parametrize("kind,inflow,axes", [("free", 4, False), ("free", 0, False), ("clamped", 4, True)])
def test_table_jacobians_match_complex_step(kind, inflow, axes, rng):
    """Loads from the table (large random angles: post-stall and reversed flow) with flap
    increments: analytic Jacobians against complex step."""
    base = aero_model(kind, inflow)
    t = naca0015_sk1981()
    af = Airfoil("t", Cl_alpha=t.lift_slope(), table=t)
    ac = replace(base, aero=replace(base.aero, surfaces=tuple(replace(s, airfoil=af) for s in base.aero.surfaces),
                                    rigid_surfaces=tuple(replace(r, airfoil=af) for r in base.aero.rigid_surfaces)))
    s = ReferenceSystem(ac, inertial_axes=axes)
    assert s.aero.am.strips.has_tables and s.aero.am.rigid.has_tables
    L = s.layout
    x = 0.3 * rng.normal(size=L.n_x)
    x[L.node_vars()[:, 0:3].ravel()] += np.tile([12.0, 3.0, -4.0], L.n_nodes)
    xd, u, skip = random_rates_and_inputs(L, rng)
    assert_jacobians(s, xd, x, u, 1e-11, skip)


def tunnel_wing(airfoil: Airfoil, incidence: float, inflow: int = 0):
    """A very stiff clamped 4 m wing in a 20 m/s tunnel flow (the flow along +x of the file)."""
    sec = hale_section(GJ=1e9, EI2=1e9, EI3=1e10)
    ac = straight_beam(4, 4.0, section=sec, gravity=np.zeros(3))
    surf = LiftingSurface("beam", airfoil, 1.0, elastic_axis=0.25, aerodynamic_center=0.25,
                          incidence=incidence, control=ControlEffect("flap", 0.5, -0.1, 0.2))
    return replace(ac, aero=Aerodynamics((surf,), inflow_states=inflow), controls=(Control("flap"),),
                   flight=Flight(airspeed=20.0, density=1.2))


@pytest.mark.parametrize("deg", [5.0, 12.5, 20.0, 60.0, 150.0])
def test_newton_converges_and_root_loads_are_the_tables(deg):
    """Static solve of a stiff wing at incidence 5 to 150 deg: Newton converges, and the root
    reaction is the table's lift and drag times q c span (the stiff wing barely twists: 1e-4)."""
    import flexbeam as fb

    tab = naca0015_sk1981()
    af = Airfoil("n", Cl_alpha=tab.lift_slope(), table=tab)
    ac = tunnel_wing(af, np.radians(deg))
    res = fb.solve_static(ac)
    a = np.radians(deg)
    (cl, cd, _), _ = tab.evaluate(np.array(a))
    qcs = 0.5 * 1.2 * 20.0 ** 2 * 1.0 * 4.0
    # root frame: b1 = -y (span), b2 = +x (forward), b3 = +z; the wing flies along +x, so lift
    # is +b3 and drag -b2; the reaction balances them
    F = -res.reaction[:3]
    lift, drag = F[2], -F[1]
    assert abs(lift - qcs * cl) < 1e-4 * qcs and abs(drag - qcs * cd) < 1e-4 * qcs, (lift / qcs, cl, drag / qcs, cd)


def test_linear_table_matches_the_linear_model_in_the_small():
    """A table Cl = 2 pi alpha, Cd = Cd0 and the linear airfoil give the same root loads to
    second order in the angle (1e-3 at 0.01 rad)."""
    import flexbeam as fb

    a = np.radians(np.arange(-180.0, 181.0, 1.0))
    lin_tab = AirfoilTable(a, 2 * np.pi * np.sin(a) * np.cos(a), np.full_like(a, 0.01), np.zeros_like(a))
    r_tab = fb.solve_static(tunnel_wing(Airfoil("t", Cl_alpha=2 * np.pi, table=lin_tab), 0.01)).reaction
    r_lin = fb.solve_static(tunnel_wing(Airfoil("l", Cl_alpha=2 * np.pi, Cd0=0.01), 0.01)).reaction
    assert np.abs(r_tab - r_lin).max() < 1e-3 * np.abs(r_lin).max()


def write(tmp_path, airfoil_lines: str):
    text = f"""
[aircraft]
name = "w"
[sections.s]
mass_per_length_kg_m = 0.75
GJ_Nm2 = 1.0e4
EI2_Nm2 = 2.0e4
EI3_Nm2 = 4.0e6
[[members]]
name = "wing"
section = "s"
points_m = [[0.0, 0.0, 0.0], [0.0, -4.0, 0.0]]
elements = 2
[boundary]
type = "clamped"
member = "wing"
node = 1
[airfoils.a]
{airfoil_lines}
[[surfaces]]
member = "wing"
airfoil = "a"
chord_m = 1.0
"""
    p = tmp_path / "w.toml"
    p.write_text(text)
    return p


def test_reader_tables_and_errors(tmp_path):
    import flexbeam as fb

    ac = fb.load_aircraft(write(tmp_path, 'data = "naca0015_sk1981_re1e6"'))
    af = ac.aero.surfaces[0].airfoil
    assert af.table is not None and abs(af.Cl_alpha - 0.11 * 180 / np.pi) < 1e-9 and af.Cd0 == 0.0074
    ac = fb.load_aircraft(write(tmp_path, "alpha_rad = [-0.2, 0.0, 0.2]\nCl = [-1.0, 0.1, 1.2]\n"
                                          "Cd = [0.02, 0.01, 0.02]\nalpha_stall_rad = 0.2"))
    af = ac.aero.surfaces[0].airfoil
    assert af.alpha_stall == 0.2 and abs(af.Cl0 - 0.1) < 1e-12 and af.table.alpha_range == (-0.2, 0.2)
    for lines, key in [('data = "naca0012"', "data"), ('data = "flat_plate"\nCl_alpha_1_rad = 6.0', "Cl_alpha_1_rad"),
                       ("alpha_rad = [0.0, 0.2]\nCl = [0.0, 1.0]", "Cd"),
                       ("alpha_rad = [0.2, 0.0]\nCl = [1.0, 0.0]\nCd = [0.0, 0.0]", "alpha_rad"),
                       ("alpha_rad = [0.0, 0.2]\nCl = [0.0]\nCd = [0.0, 0.0]", "Cl"),
                       ("Cl_alpha_1_rad = 6.0\nalpha_stall_rad = -1", "alpha_stall_rad")]:
        with pytest.raises(ConfigError) as exc:
            fb.load_aircraft(write(tmp_path, lines))
        assert key in str(exc.value), str(exc.value)


def test_files_without_tables_use_the_linear_model(tmp_path):
    """No table: no table data reach the strips (the seed's loads, computed as before)."""
    import flexbeam as fb

    ac = fb.load_aircraft(write(tmp_path, "Cl_alpha_1_rad = 6.0"))
    s = ReferenceSystem(ac)
    assert s.aero.am.strips.itab is None and not s.aero.am.strips.has_tables
    assert ac.aero.surfaces[0].airfoil.table is None


def test_compiled_engine_marches_tables_and_dynamic_stall_as_python():
    """The C engine carries the tables (tests/engine/test_aero_tables.py: loads to 1e-12) and
    dynamic stall (tests/engine/test_stall.py): its marches of a table wing near stall, with and
    without the model, equal Python's; simulate's default engine is the compiled one."""
    import flexbeam as fb
    from flexbeam.aero.stall import DynamicStall
    from flexbeam.engine.aero_data import aero_arrays
    from flexbeam.engine.native import available

    tab = naca0015_sk1981()
    ac = tunnel_wing(Airfoil("naca", Cl_alpha=tab.lift_slope(), table=tab), np.radians(11.0))
    st = fb.solve_static(ac)
    aero_arrays(st.system)
    inputs = {"flap_rad": lambda t: 0.3 * np.sin(15 * t)}
    hp = fb.simulate(st.system, st, t_end=0.2, dt=0.01, inputs=inputs, engine="python")
    hn = fb.simulate(st.system, st, t_end=0.2, dt=0.01, inputs=inputs)
    if available():
        assert hn.stats.get("engine") == "native"
        for xp, xn in zip(hp.states, hn.states):
            assert np.abs(xp - xn).max() <= 1e-8 * np.abs(xp).max()
    bl = replace(ac, aero=replace(ac.aero, inflow_states=4, gust_model="uniform",
                                  surfaces=(replace(ac.aero.surfaces[0], dynamic_stall=DynamicStall()),)))
    sb = fb.solve_static(bl)
    assert aero_arrays(sb.system)["aero.n_stall"] == 2
    hp = fb.simulate(sb.system, sb, t_end=0.2, dt=0.01, inputs=inputs, engine="python")
    hn = fb.simulate(sb.system, sb, t_end=0.2, dt=0.01, inputs=inputs)
    if available():
        assert hn.stats.get("engine") == "native"
        for xp, xn in zip(hp.states, hn.states):
            assert np.abs(xp - xn).max() <= 1e-8 * np.abs(xp).max()


def stall_model(kind: str, inflow: int):
    """aero_model with the NACA 0012 table (it has a moment, so the moment term of the model is
    on) on every surface and dynamic stall on the first."""
    from flexbeam.aero.stall import DynamicStall

    base = aero_model(kind, inflow)
    t = naca0012_sk1981()
    af = Airfoil("t", Cl_alpha=t.lift_slope(), table=t)
    surfaces = [replace(s, airfoil=af) for s in base.aero.surfaces]
    surfaces[0] = replace(surfaces[0], dynamic_stall=DynamicStall(1.5, 4.0))
    return replace(base, aero=replace(base.aero, surfaces=tuple(surfaces),
                                      rigid_surfaces=tuple(replace(r, airfoil=af) for r in base.aero.rigid_surfaces)))


@pytest.mark.parametrize("kind,axes", [("free", False), ("clamped", True), ("free", True)])
def test_dynamic_stall_jacobians_match_complex_step(kind, axes, rng):
    """Beddoes-Leishman states in x (with inflow, and the Kuessner gust lag when the three axes
    are carried): analytic Jacobians against complex step at random states (f in 0..1,
    alpha_F anywhere)."""
    s = ReferenceSystem(stall_model(kind, 4), inertial_axes=axes)
    L = s.layout
    P = s.aero.am.strips
    assert L.n_stall == 2 and P.bl.any() and not P.bl.all() and np.all(P.K1[P.bl] != 0)
    # only the strips with the model carry stall states (no trivial s' + s = 0 rows elsewhere)
    assert L.n_stall_strips == int(P.bl.sum()) < L.n_strips
    assert len(s.f(s.initial_state(), s.default_inputs())) == L.n_x == L.n_eq
    x = 0.3 * rng.normal(size=L.n_x)
    x[L.node_vars()[:, 0:3].ravel()] += np.tile([12.0, 3.0, -4.0], L.n_nodes)
    L.stall(x)[:, 1] = rng.uniform(0, 1, L.n_stall_strips)
    xd, u, skip = random_rates_and_inputs(L, rng)
    assert_jacobians(s, xd, x, u, 1e-11, skip)


def test_reader_dynamic_stall(tmp_path):
    """dynamic_stall on a [[surfaces]] entry: its time constants, and the errors for a wrong
    name, a non-positive constant, constants without the model, no table, no inflow."""
    import flexbeam as fb

    def surf(extra, airfoil='data = "naca0015_sk1981_re1e6"', inflow=True):
        p = write(tmp_path, airfoil)
        text = p.read_text() + extra + ("\n[aerodynamics]\ninflow_states = 4\n" if inflow else "")
        p.write_text(text)
        return p

    ac = fb.load_aircraft(surf('dynamic_stall = "beddoes_leishman"\nstall_Tf_semichords = 4.5\n'))
    ds = ac.aero.surfaces[0].dynamic_stall
    assert ds.Tf == 4.5 and ds.Tp == 1.7
    assert ReferenceSystem(ac).layout.n_stall == 2
    for extra, key in [('dynamic_stall = "bl"\n', "dynamic_stall"),
                       ('dynamic_stall = "beddoes_leishman"\nstall_Tp_semichords = 0\n', "stall_Tp_semichords"),
                       ("stall_Tp_semichords = 2.0\n", "stall_Tp_semichords")]:
        with pytest.raises(ConfigError) as exc:
            fb.load_aircraft(surf(extra))
        assert key in str(exc.value)
    for p in (surf('dynamic_stall = "beddoes_leishman"\n', airfoil="Cl_alpha_1_rad = 6.0"),
              surf('dynamic_stall = "beddoes_leishman"\n', inflow=False)):
        with pytest.raises(ConfigError, match="dynamic_stall"):
            ReferenceSystem(fb.load_aircraft(p))
