"""Nonlinear time marching: steady flight, linear limit, energy, order of accuracy, failures.

References
----------
- Small-amplitude motion about trim follows exp(lambda t) of the linearised system (the
  stability eigenvalues), so a fitted frequency and decay must match them (issue: within 2 %).
- The trapezoidal rule conserves the energy of linear free vibration exactly; BDF2 damps it
  (Hairer & Wanner, Solving ODEs II, sec. V.1), at a rate that falls as (omega dt)^4.
- BDF2 is second-order accurate in dt for index-1 DAEs (Brenan, Campbell & Petzold 1996).
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import curve_fit

import flexbeam as fb
from flexbeam.analysis.trim import trim
from flexbeam.timedomain.integrate import IntegrationError, Stepper
from flexbeam.timedomain.simulate import DiscreteGust, one_minus_cosine_gust, simulate

EX = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def wing():
    ac = fb.load_aircraft(EX / "flying_wing.toml")
    tr = fb.trim(ac, tol=1e-12)
    return ac, tr, fb.stability(ac, tr)


def test_trimmed_state_stays_put(wing):
    """60 s from an exact trim at constant inputs: drift below 1e-6 of the state norm."""
    ac, tr, _ = wing
    h = simulate(ac, initial=tr, t_end=60.0, dt=0.01, save_every=1000)
    assert np.linalg.norm(h.states[-1] - tr.x) < 1e-6 * np.linalg.norm(tr.x)
    assert abs(h.outputs["altitude_m"][-1]) < 1e-4 and abs(h.outputs["north_m"][-1] / (20.0 * 60.0) - 1) < 1e-6
    assert abs(h.outputs["load_factor"][-1] - 1.0) < 1e-6
    assert abs(h.outputs["pitch_rad"][-1] - tr.pitch_angle_rad) < np.radians(1e-6)
    assert abs(h.outputs["alpha_rad"][-1] - tr.angle_of_attack_rad) < np.radians(1e-6)


@pytest.mark.parametrize("label,output", [("phugoid", "u_m_s"), ("Dutch roll", "v_m_s")])
def test_small_motion_follows_the_eigenvalues(wing, label, output):
    ac, tr, st = wing
    mode = st.find(label)[0]
    s = tr.system
    cols = s.layout.node_vars()[s.root, 0:3]
    v = np.real(mode.vector)
    T = 2 * np.pi / mode.eigenvalue.imag
    h = simulate(s, initial=tr, t_end=2.5 * T, dt=0.02, perturbation=0.01 * v / np.abs(v[cols]).max())
    y = h.outputs[output] - h.outputs[output][0] + (h.outputs[output][0] - h.outputs[output].mean())

    def model(t, A, sig, w, ph, c):
        return A * np.exp(sig * t) * np.cos(w * t + ph) + c

    p, _ = curve_fit(model, h.time_s, y, p0=[np.ptp(y) / 2, mode.eigenvalue.real, mode.eigenvalue.imag, 0.0, 0.0],
                     maxfev=20000)
    assert abs(p[2] / mode.eigenvalue.imag - 1) < 0.02
    assert abs(p[1] - mode.eigenvalue.real) < 0.02 * abs(mode.eigenvalue)


def _free_vibration(method, periods=10, steps_per_period=100):
    s = fb.System(fb.load_aircraft(EX / "hale_wing.toml")).stripped()
    md = fb.modes(s, n=2).modes[0]
    v = np.real(1j * md.vector)
    stp = Stepper(s, method=method)
    st = stp.initial_state(s.initial_state() + 0.5 * v / np.abs(v).max(), s.default_inputs())
    st = stp.step(st, s.default_inputs(), 1e-6)  # settle the algebraic unknowns
    dt = 2 * np.pi / md.frequency_rad_s / steps_per_period
    energy = [sum(s.energy(st.x))]
    for _ in range(periods * steps_per_period):
        st = stp.step(st, s.default_inputs(), dt)
        energy.append(sum(s.energy(st.x)))
    return np.array(energy)


def test_trapezoid_conserves_free_vibration_energy():
    e = _free_vibration("trapezoid")
    assert np.ptp(e) < 1e-6 * e[0]


def test_bdf2_energy_decays_slowly_and_monotonically():
    e = _free_vibration("bdf2")
    assert np.all(np.diff(e) <= 1e-9 * e[0])
    assert 0.0 < 1 - e[-1] / e[0] < 0.02  # 100 steps per period, 10 periods


def test_second_order_in_dt(wing):
    """A smooth flap pulse: output errors against a fine reference fall as dt^2."""
    ac, tr, _ = wing
    d0 = tr.controls_rad["flap"]

    def flap(t):
        return d0 + 0.02 * np.sin(np.pi * t) ** 2 if t < 1 else d0

    keys = ["u_m_s", "w_m_s", "q_rad_s", "tip_dz_wing_m"]
    out = {}
    for dt in (0.00125, 0.005, 0.01):
        h = simulate(ac, initial=tr, t_end=2.0, dt=dt, inputs={"flap_rad": flap})
        out[dt] = np.array([h.outputs[k][-1] for k in keys])
    e1 = np.abs(out[0.005] - out[0.00125])
    e2 = np.abs(out[0.01] - out[0.00125])
    order = np.log2(e2 / e1)
    assert np.all((order > 1.7) & (order < 2.4)), order


def _heave_peak(m_area, rho, U, c, Lg, kuessner):
    """Peak incremental load factor of a rigid 2-D airfoil free in heave (mass m_area per unit
    area) in a 1 m/s 1-cos gust of length Lg: the gust lift through Kuessner's function (Sears &
    Sparks' exponentials) or at once, the heave's through Wagner's (R. T. Jones' exponentials,
    phi = 1 - 0.165 e^-0.0455 s - 0.335 e^-0.3 s), plus the apparent mass pi rho b^2."""
    from scipy.integrate import solve_ivp

    b, T = 0.5 * c, Lg / U
    Ak, Bk, Aw, Bw = (0.236, 0.513, 0.171), (0.058, 0.364, 2.42), (0.165, 0.335), (0.0455, 0.3)

    def f(t, y):
        hd, k, x = y[0], y[1:4], y[4:6]
        w = 0.5 * (1 - np.cos(2 * np.pi * t / T)) if 0 <= t <= T else 0.0
        weff = (1 - sum(Ak)) * w + float(np.dot(Ak, k)) if kuessner else w
        heff = (1 - sum(Aw)) * hd + float(np.dot(Aw, x))
        hdd = 0.5 * rho * U * c * 2 * np.pi * (weff - heff) / (m_area * c + np.pi * rho * b * b)
        return [hdd, *(np.array(Bk) * U / b * (w - k)), *(np.array(Bw) * U / b * (hd - x))]

    t = np.linspace(0.0, 3.0, 3001)
    sol = solve_ivp(f, (0.0, 3.0), np.zeros(6), t_eval=t, max_step=0.002, rtol=1e-8, atol=1e-10)
    return float(np.max(np.gradient(sol.y[0], t)) / 9.80665)


def test_gust_response(wing):
    """A 1-cos up-gust (1 m/s, 20 m) raises the angle of attack, the load factor and the wing
    tips (more lift bends the wing up), then the aircraft settles back toward its trim."""
    ac, tr, _ = wing
    g = one_minus_cosine_gust(-1.0, 20.0, 20.0, start=0.5)  # an updraft: wind down negative
    h = simulate(ac, initial=tr, t_end=4.0, dt=0.01, inputs={"wind_down_m_s": g})
    assert h.system.directions.n_dir == 3  # the wind needs the inertial axes
    n = h.outputs["load_factor"]
    # Without gust penetration (gust_model "uniform": the gust changes the normalwash at once,
    # the motion lags by Wagner through Peters' inflow), the peak incremental load factor
    # against the Pratt & Walker gust formula (NACA Report 1206, 1954) for a rigid aircraft with
    # its alleviation factor: a semi-empirical, independent estimate (the 1-cos length here is
    # 20 chords, the formula's 25), hence 15 %.
    uni = replace(ac, aero=replace(ac.aero, gust_model="uniform"))
    hu = simulate(uni, initial=trim(uni), t_end=4.0, dt=0.01, inputs={"wind_down_m_s": g})
    nu = hu.outputs["load_factor"]
    W, S, c, a, rho, U = (0.75 * 66 + 17.75) * 9.80665, 66.0, 1.0, 2 * np.pi, 0.0889, 20.0
    mu = 2 * (W / S) / (rho * c * a * 9.80665)
    kg = 0.88 * mu / (5.3 + mu)
    assert nu.max() - 1.0 == pytest.approx(kg * rho * U * a * S * 1.0 / (2 * W), rel=0.15)
    # With it (the default, Kuessner's lag of the gust lift), the peak drops by the ratio a
    # rigid airfoil free in heave shows between the two models (Pratt & Walker's own basis:
    # Kuessner's function for the gust, Wagner's for the motion; docs/references.md [SS41], [J40])
    ratio = _heave_peak(W / S / 9.80665, rho, U, c, 20.0, True) / _heave_peak(W / S / 9.80665, rho, U, c, 20.0, False)
    assert (n.max() - 1.0) / (nu.max() - 1.0) == pytest.approx(ratio, abs=0.04)
    assert np.argmax(n) * 0.01 < 2.0
    assert h.outputs["alpha_rad"].max() > tr.angle_of_attack_rad + np.radians(1.0)
    tip = h.outputs["tip_dz_wing_m"]
    assert tip.max() > tip[0] + 0.05 and abs(tip[-1] - tip[0]) < 0.05


def test_bad_inputs_raise_typed_errors(wing):
    ac, tr, _ = wing
    stp = Stepper(tr.system)
    st = stp.initial_state(tr.x, tr.u)
    u = tr.u.copy()
    u[tr.system.layout.u_density] = np.nan
    with pytest.raises(IntegrationError) as err:
        stp.step(st, u, 0.01)
    assert err.value.time == 0.0
    with pytest.raises(fb.ConfigError, match="unknown input"):
        simulate(ac, initial=tr, t_end=0.1, inputs={"flaps": 0.0})
    # an old name is refused with its new one (a rename, not an alias)
    for old, new in (("flap", "flap_rad"), ("thrust:motor", "thrust_motor_N"), ("wind_m_s", "wind_north_m_s")):
        with pytest.raises(fb.ConfigError, match=f"renamed: use {new}"):
            simulate(ac, initial=tr, t_end=0.1, inputs={old: 0.0})
    h = simulate(ac, initial=tr, t_end=0.02, dt=0.01)
    with pytest.raises(AttributeError, match="time_s"):
        h.t
    with pytest.raises(KeyError, match="use pitch_rad"):
        h.outputs["pitch_deg"]
    with pytest.raises(KeyError, match="nothing_m"):
        h.outputs["nothing_m"]


def test_flying_spaghetti_conserves_momentum():
    """Simo & Vu-Quoc (1988) 'flying spaghetti': a free beam (EA = GA = 1e4, EI = GJ = 500,
    rho A = 1, rho I = 10) pushed at one end by a force rising to 8 N and a moment to 80 N m
    over 2.5 s and back to zero at 5 s, then free: it tumbles through large rotations, stays
    stable, and keeps the impulse it received (20 N s) and a constant angular momentum."""
    from flexbeam.model.aircraft import Aircraft, Boundary, Member, NodalLoad, NodeRef, Polyline, Section

    sec = fb.Section.from_properties("s", EA=1e4, GA2=1e4, GA3=1e4, GJ=500, EI2=500, EI3=500,
                                     mass_per_length=1.0, i22=10.0, i33=10.0)
    beam = Member("b", Polyline(np.array([[0, 0, 0], [6.0, 0, 8.0]]), (20,), np.zeros(2)), (sec,),
                  normal=np.array([0, 1.0, 0]))
    push = NodalLoad(NodeRef("b", 1), np.zeros(3), np.zeros(3), follower=False, name="push")
    s = fb.System(Aircraft("spaghetti", (beam,), Boundary("free", NodeRef("b", 11)), loads=(push,)))

    def load(t):
        f = 8.0 * t / 2.5 if t < 2.5 else (8.0 * (5.0 - t) / 2.5 if t < 5.0 else 0.0)
        return np.array([f, 0, 0, 0, -10 * f, 0])

    h = simulate(s, initial=s.initial_state(), t_end=12.0, dt=0.01, inputs={"load_push": load}, save_every=50)
    assert np.ptp(h.outputs["pitch_rad"]) > np.pi / 2  # large rotations
    free = [i for i, t in enumerate(h.time_s) if t >= 5.0]
    P = np.array([h.momentum(i)[0] for i in free])
    H = np.array([h.momentum(i)[1] for i in free])
    assert np.allclose(P[:, 0], 20.0, rtol=1e-2)  # the applied impulse, N s
    assert np.abs(P[:, 1:]).max() < 0.01 * 20.0
    assert np.ptp(H[:, 1]) < 0.02 * np.abs(H[:, 1]).mean()


def test_csv_plot_and_animation(wing, tmp_path):
    ac, tr, _ = wing
    h = simulate(ac, initial=tr, t_end=0.5, dt=0.05)
    h.to_csv(tmp_path / "h.csv")
    header = (tmp_path / "h.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "time_s" and {"north_m", "pitch_rad", "alpha_rad", "load_factor", "tip_dz_wing_m",
                                      "root_M2_wing_Nm", "node_quat_w"} <= set(header)
    # time, every output, then the inputs the run had (the trim's flap and thrust, density, winds)
    assert len(header) == len(set(header)) == 1 + len(h.outputs) + len(h.inputs)
    assert header[1 + len(h.outputs):] == list(h.inputs) and {"flap_rad", "thrust_motor_N"} <= set(h.inputs)
    h.plot(tmp_path / "h.png")
    fig = h.animate(tmp_path / "h.gif", every=2, title="from trim, no input")
    from PIL import Image

    assert Image.open(tmp_path / "h.gif").n_frames == 6
    # each frame's title: the aircraft, the case and that frame's time (set anew, not appended to)
    assert fig.axes[0].get_title() == f"{ac.name}: from trim, no input\nt = 0.50 s"
    shapes = h.inertial_shape(len(h.time_s) - 1)
    assert np.isclose(shapes["wing"][11, 0], h.outputs["north_m"][-1])  # reference node carried along
    assert np.isclose(shapes["wing"][11, 2], -h.outputs["down_m"][-1])  # inertial z up = -down


def test_gust_reaches_the_tail_after_the_wing():
    """A gust field flown through: each strip meets it at its own time.  On the conventional
    aircraft the horizontal tail (2.25 m behind the wing's quarter chord) meets the front about
    0.11 s after the wing at 20 m/s; a uniform gust of the same history hits both at once, so
    the two runs differ, and they agree before the front arrives."""
    ac = fb.load_aircraft(EX / "conventional.toml")
    tr = fb.trim(ac)
    field = simulate(ac, initial=tr, t_end=1.5, dt=0.01, inputs={"gust": DiscreteGust(1.0, 20.0, front=10.0)})
    uniform = simulate(ac, initial=tr, t_end=1.5, dt=0.01,
                       inputs={"wind_down_m_s": one_minus_cosine_gust(-1.0, 20.0, 20.0, start=0.5)})
    early = field.time_s < 0.45
    assert np.allclose(field.outputs["pitch_rad"][early], uniform.outputs["pitch_rad"][early],
                       atol=np.radians(1e-6))
    assert np.abs(field.outputs["q_rad_s"] - uniform.outputs["q_rad_s"]).max() > 1e-3
    # the reference node's own angle of attack sees the local gust in both runs
    assert field.outputs["alpha_rad"].max() > tr.angle_of_attack_rad + np.radians(1.0)


def test_adaptive_steps_meet_the_tolerance_with_fewer_steps(wing):
    """Error-controlled steps: close to a fine fixed-step reference, and long steps once the
    flap pulse has passed."""
    ac, tr, _ = wing
    d0 = tr.controls_rad["flap"]

    def flap(t):
        return d0 + 0.02 * np.sin(np.pi * t) ** 2 if t < 1 else d0

    ref = simulate(ac, initial=tr, t_end=6.0, dt=0.0025, inputs={"flap_rad": flap}, save_every=2400)
    ad = simulate(ac, initial=tr, t_end=6.0, dt=0.01, inputs={"flap_rad": flap}, adaptive=True, rtol=1e-5)
    assert abs(ad.time_s[-1] - 6.0) < 1e-9
    # relative 1e-3, with a floor of 1 m/s for the speeds and 1 deg for the pitch
    for k, floor in (("u_m_s", 1.0), ("w_m_s", 1.0), ("pitch_rad", np.radians(1.0))):
        assert abs(ad.outputs[k][-1] - ref.outputs[k][-1]) < 1e-3 * max(floor, abs(ref.outputs[k][-1]))
    assert len(ad.time_s) < 6.0 / 0.01  # fewer steps than a fixed 0.01 s march
    assert np.max(np.diff(ad.time_s)) > 0.05
