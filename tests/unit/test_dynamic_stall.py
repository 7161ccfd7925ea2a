"""Beddoes-Leishman type dynamic stall (flexbeam.aero.stall): its limits and its dynamics.

Sources: Leishman & Beddoes (1989), J. AHS 34(3) [LB89] and the state-space form of Hansen,
Gaunaa & Madsen (2004), Risoe-R-1354 [HGM04] (docs/references.md); NACA 0015 static data of
Sheldahl & Klimas (1981) [SK81].  What is checked here is what the model must satisfy by
construction: no effect below stall (f_st = 1 keeps f = 1 and the table's loads), the static
table in steady flow, the quasi-steady limit of slow oscillations, and the delayed separation
(lift overshoot and hysteresis) of fast ones.  Agreement with measured loops (McAlister et al.
1982, NASA TM-84245) is checked in tests/verification/test_dynamic_stall_experiments.py.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import flexbeam as fb
from flexbeam.aero.airfoils import naca0015_sk1981
from flexbeam.aero.data import Airfoil
from flexbeam.aero.stall import DynamicStall, separation_table, stall_equations
from flexbeam.aero.strip import StripParams

from test_airfoil_tables import tunnel_wing

TAB = naca0015_sk1981()
CLA = TAB.lift_slope()


def wing(deg, stall: bool, inflow=4):
    ac = tunnel_wing(Airfoil("n", Cl_alpha=CLA, table=TAB), np.radians(deg), inflow)
    if stall:
        s = ac.aero.surfaces[0]
        ac = replace(ac, aero=replace(ac.aero, surfaces=(replace(s, dynamic_stall=DynamicStall()),)))
    return ac


def test_separation_point_of_the_table():
    """Kirchhoff's f_st from the NACA 0015 table: 1 up to 7 deg (the table's linear range),
    falling through stall, 0 in deep stall; Cl_a (a - a0) f + Cl_fs (1 - f) = Cl at the nodes."""
    sep = separation_table(TAB, CLA, 0.0)
    (f, clfs, _), _ = sep.evaluate(TAB.alpha)
    lin = np.abs(np.degrees(TAB.alpha)) <= 7.0 + 1e-9
    assert np.all(f[lin] == 1.0) and np.all((f >= 0) & (f <= 1))
    i20 = int(np.argmin(np.abs(TAB.alpha - np.radians(20.0))))
    i45 = int(np.argmin(np.abs(TAB.alpha - np.radians(45.0))))
    assert 0.0 < f[i20] < 0.1 and f[i45] == 0.0
    np.testing.assert_allclose(CLA * TAB.alpha * f + clfs * (1 - f), TAB.Cl, atol=1e-12)


def test_does_nothing_below_stall():
    """Attached flow (|alpha| < 6 deg, where the table is exactly linear): the wing with the
    model and without it march the same history to 1e-10 relative, and f stays exactly 1."""
    inputs = {"flap_rad": lambda t: 0.05 * np.sin(8.0 * t), "wind_down_m_s": lambda t: 1.0 * np.sin(5.0 * t)}
    out = []
    for stall in (False, True):
        st = fb.solve_static(wing(2.0, stall))
        out.append(fb.simulate(st.system, st, t_end=0.6, dt=0.01, inputs=inputs, engine="python"))
    h0, h1 = out
    s1 = h1.system
    assert s1.layout.n_stall == 2
    assert max(np.abs(h1.outputs["max_alpha_beam_rad"])) < np.radians(6.0)
    for x in h1.states:
        np.testing.assert_array_equal(s1.layout.stall(x)[:, 1], 1.0)
    n0 = h0.system.layout.n_x
    for x0, x1 in zip(h0.states, h1.states):
        assert np.abs(x1[:n0] - x0).max() <= 1e-10 * np.abs(x0).max()


@pytest.mark.parametrize("deg", [10.0, 14.0, 20.0, 40.0])
def test_steady_flow_is_the_static_table(deg):
    """Static aeroelastic solutions (xdot = 0: f = f_st(alpha_E)) lift as the table at its
    angles (the stiff wing: 1e-4 of q c span)."""
    res = fb.solve_static(wing(deg, True))
    (cl, cd, _), _ = TAB.evaluate(np.array(np.radians(deg)))
    qcs = 0.5 * 1.2 * 20.0 ** 2 * 4.0
    lift, drag = res.reaction[2] * -1, res.reaction[1]
    assert abs(lift - qcs * cl) < 1e-4 * qcs and abs(drag - qcs * cd) < 1e-4 * qcs


def section(Tp=1.7, Tf=3.0):
    """One strip of semichord 0.5 m with the NACA 0015 table and the model (for the states alone)."""
    one = np.ones(1)
    z = np.zeros(1)
    return StripParams(R=np.eye(3)[None], b=0.5 * one, r_mc=np.zeros((1, 3)), r_ac=np.zeros((1, 3)), Cl0=z,
                       Cla=CLA * one, Cd0=z, Cm0=z, Cma=z, Cld=z, Cmd=z, Cdd2=z, ctrl=-one.astype(int), gain=z,
                       tables=(TAB,), itab=np.zeros(1, int), sep_tables=(separation_table(TAB, CLA, 0.0),),
                       bl=np.ones(1, bool), Tp=Tp * one, Tf=Tf * one, alpha0=z)


def loop(k: float, mean_deg=12.0, amp_deg=8.0, cycles=4):
    """alpha_E(t) = mean + amp sin(omega t) at reduced frequency k = omega b / U, U = 20 m/s:
    the states integrated (scipy, tight tolerances); the last cycle's (alpha, Cl_dyn)."""
    from scipy.integrate import solve_ivp

    from flexbeam.aero.stall import dynamic_lift

    P = section()
    U, b = 20.0, 0.5
    om = k * U / b
    alpha = lambda t: np.radians(mean_deg + amp_deg * np.sin(om * t))  # noqa: E731

    def rhs(t, s):
        ef = {"alpha": np.array([alpha(t)]), "U": np.array([U]), "dU": np.zeros((1, 5)),
              "dalpha": np.zeros((1, 5))}
        r, _, _ = stall_equations(P, ef, s.reshape(1, 2))
        return -r.ravel()

    T = 2 * np.pi / om
    a0 = alpha(0.0)
    (f0, _, _), _ = P.sep_tables[0].evaluate(np.array([a0]))
    sol = solve_ivp(rhs, (0, cycles * T), [a0, float(f0[0])], rtol=1e-10, atol=1e-12, dense_output=True,
                    method="LSODA")
    t = np.linspace((cycles - 1) * T, cycles * T, 721)
    s = sol.sol(t)
    a = alpha(t)
    cl, _, _ = dynamic_lift(P, np.zeros(len(t), int), a, s[1])
    return a, cl


def test_slow_oscillation_follows_the_static_curve():
    """k = 0.001: the loop collapses onto the static table (within 0.01 in Cl)."""
    a, cl = loop(0.001)
    (cl_st, _, _), _ = TAB.evaluate(a)
    assert np.abs(cl - cl_st).max() < 0.01


def test_fast_oscillation_delays_stall_with_hysteresis():
    """k = 0.1 through stall (4..20 deg): the lift overshoots the static maximum (delayed
    separation), and the loop encloses an area (upstroke above downstroke)."""
    a, cl = loop(0.1)
    (cl_st, _, _), _ = TAB.evaluate(np.radians(np.linspace(0, 20, 401)))
    assert cl.max() > 1.15 * cl_st.max()
    area = abs(np.trapezoid(cl, a))
    assert area > 0.05


def test_static_state_gives_the_table_even_above_the_inviscid_line():
    """With f = f_st(alpha) the lift and moment are the table's at any angle, also where the
    table lies above Cl_a (alpha - alpha_0) (f_st clipped to 1, as measured sections often do
    just below stall), and the moment term vanishes; d/dalpha and d/df match complex step."""
    from flexbeam.aero.airfoils import AirfoilTable
    from flexbeam.aero.oscillating import section_strip
    from flexbeam.aero.stall import dynamic_lift, dynamic_moment

    deg = np.array([-180, -30, -16, -13, -10, -6, -3, 0, 3, 6, 10, 13, 16, 30, 180.0])
    a = np.radians(deg)
    cl = np.where(np.abs(deg) <= 13, 0.1 * deg + 0.002 * deg * np.abs(deg), np.sign(deg) * 0.9)
    cl[[0, -1]] = 0.0
    cl[[1, -2]] = [-1.0, 1.0]
    tab = AirfoilTable(a, cl, 0.01 + 0.0 * a, -0.01 * np.sin(a), "super-linear test table")
    P = section_strip(tab, 0.5, DynamicStall())
    x = np.radians(np.linspace(-40, 40, 161))
    rows = np.zeros(len(x), int)
    (fst, _, _), _ = P.sep_tables[0].evaluate(x)
    (cl_st, _, _), _ = tab.evaluate(x)
    assert np.any((cl_st > P.Cla[0] * x + 1e-3) & (fst == 1.0))  # the case this test is for
    assert P.K1[0] != 0.0 and P.K2[0] != 0.0  # the table's moment gives the moment term
    c, da, df = dynamic_lift(P, rows, x, fst)
    dm, _, _ = dynamic_moment(P, rows, x, fst, c, da, df)
    np.testing.assert_allclose(c, cl_st, atol=1e-12)
    np.testing.assert_allclose(dm, 0.0, atol=1e-12)
    f = np.random.default_rng(5).uniform(0, 1, len(x))
    h = 1e-30

    def moment(xa, ff):
        return dynamic_moment(P, rows, xa, ff, *dynamic_lift(P, rows, xa, ff))

    for fun in (lambda xa, ff: dynamic_lift(P, rows, xa, ff), moment):
        v, da, df = fun(x, f)
        va, _, _ = fun(x + 1j * h, f)
        vf, _, _ = fun(x, f + 1j * h)
        np.testing.assert_allclose(da, va.imag / h, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(df, vf.imag / h, rtol=1e-10, atol=1e-12)
