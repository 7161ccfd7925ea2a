"""Gust penetration: a gust's lift builds up by Kuessner's function, from the leading edge.

References (docs/references.md): Kuessner (1936) and von Karman & Sears (1938) for the
indicial gust lift psi(s); Sears (1941) for the sinusoidal-gust response S(k) (here
referenced to the leading edge, S(k) exp(-i k)); Sears & Sparks (1941) for the exponential
approximation flexbeam carries as states (Leishman, Principles of Helicopter Aerodynamics,
ch. 8, for the finite-state form).

The exact Kuessner function is computed here independently of the model, by inverting Sears'
function (analytic, Bessel and Hankel functions): for a causal response with transfer H(k),
H(0) = 1, the step response is psi(s) = (2/pi) int_0^inf Re H(k) sin(k s) / k dk.

The wing is the HALE wing of examples/hale_wing.toml made 10^4 times stiffer and 10 times
lighter, so its motion does not feed back on the lift: its lift and root bending moment are
those of rigid strips in the tunnel flow, L' = (1/2) rho U c Cl_alpha w_eff(t) per unit span.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import hale_section
from scipy.integrate import trapezoid

import flexbeam as fb
from flexbeam.aero.gust import KUESSNER, sears, sears_leading_edge
from flexbeam.aero.inflow import theodorsen
from flexbeam.model.config import load_aircraft
from flexbeam.system.system import ReferenceSystem
from flexbeam.timedomain.simulate import simulate

HALE = Path(__file__).resolve().parents[2] / "examples" / "hale_wing.toml"
U, B, SPAN, RHO = 25.0, 0.5, 16.0, 0.0889  # the file's tunnel speed, semichord, span, density


def psi_exact(s, kmax: float = 400.0, n: int = 200001) -> np.ndarray:
    """Kuessner's function by inversion of Sears' function (leading-edge reference)."""
    k = np.linspace(0.0, kmax, n)[1:]
    re = sears_leading_edge(k).real
    s = np.atleast_1d(np.asarray(s, float))
    out = np.array([trapezoid(re * np.sin(k * si) / k, k) for si in s])
    out += 0.5 * k[0] * s * (1.0 + re[0])  # the first interval, where sin(k s)/k -> s
    return np.where(s > 0, 2.0 / np.pi * out, 0.0)


def stiff_wing(gust_model: str = "kuessner", elements: int = 8):
    ac = load_aircraft(HALE)
    m = ac.members[0]
    sec = hale_section(GJ=1e8, EI2=2e8, EI3=4e10, mass_per_length=0.075, i22=0.00375, i33=0.00625, i11=0.01)
    m = replace(m, geometry=replace(m.geometry, elements=(elements,)), sections=(sec,))
    return replace(ac, members=(m,), aero=replace(ac.aero, gust_model=gust_model))


def test_the_reference_functions():
    """Sears' function: S(0) = 1 and, at high k, |S| ~ 1/sqrt(2 pi k) with the leading-edge
    phase tending to -pi/4 (Sears 1941); the inverted Kuessner function starts at 0, rises
    monotonically and tends to 1."""
    assert abs(sears(1e-9) - 1) < 1e-6
    k = 200.0
    assert abs(abs(sears(k)) * np.sqrt(2 * np.pi * k) - 1) < 0.01
    assert abs(np.angle(sears_leading_edge(k)) + np.pi / 4) < 0.01
    p = psi_exact([0.0, 200.0])
    assert p[0] == 0.0 and p[1] == pytest.approx(1.0, abs=0.01)
    assert np.all(np.diff(psi_exact(np.linspace(0.0, 30.0, 61))) > 0)
    # Theodorsen enters Sears' function: at k -> 0 both tend to 1
    assert abs(theodorsen(1e-9) - 1) < 1e-6


def test_exponential_approximation_against_sears_and_kuessner():
    """Sears & Sparks' approximation: within 5 % of Sears' function for k <= 2, and of
    Kuessner's function within 0.015 once the front has travelled half a semichord."""
    k = np.geomspace(0.01, 2.0, 40)
    err = np.abs(KUESSNER.frequency_response(k) - sears_leading_edge(k)) / np.abs(sears_leading_edge(k))
    assert err.max() < 0.05
    s = np.linspace(0.5, 40, 80)
    assert np.abs(KUESSNER.indicial(s) - psi_exact(s)).max() < 0.015


def _lift_rows(system):
    """Row weights giving the wing's total lift from the element force equations (sign and
    scale are normalised out by the quasi-steady response)."""
    L = system.layout
    e = system.aero.am.strip_elems
    w = np.zeros(L.n_eq)
    w[L.elem_eqs()[e, 2]] = 1.0  # b3 (up) force equations of the strip elements
    return w


@pytest.mark.parametrize("gust_model", ["kuessner", "uniform"])
def test_sinusoidal_gust_response_against_sears(gust_model):
    """The assembled model's lift per unit sinusoidal gust (every strip's leading edge in
    phase), with the structure held, over its quasi-steady value: Sears' function referenced
    to the leading edge, within 5 % for k <= 2 (Kuessner); the uniform model has no lag."""
    s = fb.System(stiff_wing(gust_model))
    st = fb.solve_static(s)
    L = s.layout
    J = s.jacobian(np.zeros(L.n_x), st.x, st.u).toarray()
    E = s.rate_jacobian(st.u).toarray()
    Bu = s.input_jacobian(np.zeros(L.n_x), st.x, st.u).toarray()
    cols = np.arange(L.u_station_wind.start, L.u_station_wind.stop).reshape(-1, 3)[0:s.aero.am.strips.n, 2]
    b_in = Bu[:, cols].sum(axis=1)  # a vertical gust at every strip
    w = _lift_rows(s)
    gv, ge = (L.gust_vars().ravel(), L.gust_eqs().ravel()) if L.n_gust else (np.zeros(0, int),) * 2

    def response(omega):
        direct = w @ b_in
        if not len(gv):
            return direct
        g = np.linalg.solve(1j * omega * E[np.ix_(ge, gv)] + J[np.ix_(ge, gv)], -b_in[ge])
        return direct + w @ J[:, gv] @ g

    k = np.geomspace(0.02, 2.0, 15)
    H = np.array([response(kk * U / B) for kk in k]) / response(0.0)
    if gust_model == "uniform":
        np.testing.assert_allclose(H, 1.0, atol=1e-12)
    else:
        ref = sears_leading_edge(k)
        assert np.max(np.abs(H - ref) / np.abs(ref)) < 0.05


def _lift_history(gust_model, field, t_end, dt):
    ac = stiff_wing(gust_model)
    st = fb.solve_static(ac)
    h = simulate(st.system, initial=st, t_end=t_end, dt=dt, inputs={"gust": field})
    return h.time_s, -h.outputs["root_M2_wing_Nm"]  # root bending moment, lift up positive


def _aero_lift_history(gust_model, field, t_end, dt):
    """The strips' total aerodynamic lift (element frame b3, up) at the saved times, N: the
    aerodynamic loads alone (a step load rings the wing's bending mode in its root reaction)."""
    from flexbeam.timedomain.simulate import _station_positions

    ac = stiff_wing(gust_model)
    st = fb.solve_static(ac)
    s = st.system
    h = simulate(s, initial=st, t_end=t_end, dt=dt, inputs={"gust": field})
    L, am = s.layout, s.aero.am
    ref = ReferenceSystem(s.aircraft, boundary=s.boundary, inertial_axes=s.inertial_axes)  # the numpy loads
    X0 = _station_positions(s, st.x)  # relative to the root (simulate's gust positions)
    lift = []
    for t, x in zip(h.time_s, h.states):
        u = st.u.copy()
        u[L.u_station_wind] = field(X0 + np.array([U * t, 0.0, 0.0])).ravel()  # the tunnel flow carries it
        ya, yb = s._element_z(x)
        ext = ref.aero.element_loads(0.5 * (ya + yb), u, L.inflow(x), g=L.gust(x) if L.n_gust else None)
        lift.append(float(np.sum(ext[am.strip_elems, 2] * s.mesh.dl[am.strip_elems])))
    return h.time_s, np.array(lift)


def _moment_per_w_eff():
    """Root bending moment of rigid strips per unit effective normalwash, N m / (m/s)."""
    return 0.5 * RHO * U * 2 * B * 2 * np.pi * SPAN ** 2 / 2


def test_sharp_edged_gust_against_kuessner():
    """A sharp-edged gust reaching every leading edge at t0: the wing's lift builds up as
    psi(U (t - t0) / b) times its steady value, within 2 % of that value for s >= 0.5; the
    uniform model (no gust penetration) jumps to it at once."""
    w0, t0, dt = 0.5, 0.02, 0.001
    le_x = B  # the leading edge is a semichord ahead of the reference line (elastic axis at mid-chord)

    def field(X):  # a step gust whose front the tunnel flow carries onto the leading edges at t0
        return np.where(X[:, 0] - (le_x + U * t0) >= 0, w0, 0.0)[:, None] * np.array([0.0, 0.0, 1.0])

    t, lift = _aero_lift_history("kuessner", field, 0.35, dt)
    L_ss = 0.5 * RHO * U * 2 * B * 2 * np.pi * SPAN * w0
    s = U * (t - t0) / B
    late = s >= 0.5
    assert np.abs(lift[late] / L_ss - psi_exact(s[late])).max() < 0.02
    assert np.abs(lift[s < -0.01]).max() < 1e-6 * L_ss  # nothing before the front arrives
    tu, lu = _aero_lift_history("uniform", field, 0.1, dt)
    su = U * (tu - t0) / B
    # the old model: no build-up once the front reaches its stations (the reference line, one
    # semichord behind the leading edge here)
    assert np.all(lu[(su > 1.2) & (su < 3)] > 0.95 * L_ss)


def one_minus_cos_reference(t, w0, Lg, t0):
    """Root bending moment of rigid strips in a 1-cos gust (front at the leading edges at t0):
    the Duhamel integral w_eff(t) = int psi(U (t - tau) / b) w'(tau) dtau with the exact
    Kuessner function (independent of flexbeam's finite states)."""
    T = Lg / U
    tau = np.linspace(t0, t0 + T, 801)
    dw = 0.5 * w0 * (2 * np.pi / T) * np.sin(2 * np.pi * (tau - t0) / T)
    s_grid = np.linspace(0.0, U * (t.max() - t0) / B + 1, 3001)
    psi = psi_exact(s_grid, n=100001)
    out = []
    for ti in t:
        sk = np.clip(U * (ti - tau) / B, 0.0, None)
        out.append(trapezoid(np.interp(sk, s_grid, psi) * dw * (tau <= ti), tau))
    return _moment_per_w_eff() * np.array(out)


@pytest.mark.parametrize("Lg", [2.5, 10.0, 25.0])
def test_one_minus_cosine_gust_root_moment(Lg):
    """Verification case (issue 17): a clamped wing's 1-cos gust response against the
    independent strip-theory solution with Kuessner's function, at three gust lengths
    (5, 20 and 50 semichords): the peak within 3 % (in value and within 0.5 b/U in time) and
    the history within 4 % of the peak; the uniform model misses the short gust's peak."""
    w0, t0 = 0.5, 0.02
    T = Lg / U
    dt = min(0.001, T / 100)
    gust = fb.DiscreteGust(w0, Lg, front=B + U * t0)
    t, M = _lift_history("kuessner", gust, t0 + T + 0.2, dt)
    ref = one_minus_cos_reference(t, w0, Lg, t0)
    peak = ref.max()
    assert M.max() == pytest.approx(peak, rel=0.03)
    assert abs(t[np.argmax(M)] - t[np.argmax(ref)]) <= 0.5 * B / U + dt
    assert np.abs(M - ref).max() < 0.04 * peak
    if Lg == 2.5:
        tu, Mu = _lift_history("uniform", gust, t0 + T + 0.05, dt)
        assert Mu.max() > 1.3 * peak  # (what the issue saw: a response that leads and overshoots)


def test_motion_aerodynamics_unchanged():
    """The gust-lag states leave the wing's own (motion) aeroelastic roots alone: the clamped
    HALE wing in its tunnel (examples/hale_wing.toml, Peters' inflow: Theodorsen's lift) has the
    same roots with either gust model, plus, with Kuessner's, the lag roots -beta_i U / b."""
    from scipy.linalg import eig

    roots = {}
    for gm in ("uniform", "kuessner"):
        ac = load_aircraft(HALE)
        s = fb.System(replace(ac, aero=replace(ac.aero, gust_model=gm)))
        st = fb.solve_static(s)
        J = s.jacobian(np.zeros(s.layout.n_x), st.x, st.u).toarray()
        E = s.rate_jacobian(st.u).toarray()
        lam = eig(-J, E, right=False)
        lam = lam[np.isfinite(lam)]
        roots[gm] = lam[np.abs(lam) < 200.0]
    uni, kue = roots["uniform"], roots["kuessner"]
    assert len(uni) > 20
    for r in uni:  # every root of the motion is kept
        assert np.min(np.abs(kue - r)) <= 1e-7 * (1 + abs(r))
    extra = [r for r in kue if np.min(np.abs(uni - r)) > 1e-7 * (1 + abs(r))]
    lag = -np.array(KUESSNER.beta) * U / B
    for r in extra:
        assert abs(r.imag) < 1e-6 and np.min(np.abs(lag - r.real)) < 1e-6 * (1 + abs(r))
    assert {int(np.argmin(np.abs(lag - r.real))) for r in extra} == {0, 1, 2}
