"""Wind-tunnel runs of a clamped wing: the start, the tunnel flow and the gust inputs.

A clamped structure with aerodynamics sits in a wind tunnel: the air blows along -x at the
file's airspeed (the uniform wind [-U, 0, 0]).  Wind inputs are gusts added to that flow;
the 1-cos gust field is carried past the wing by the tunnel flow.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import hale_section

import flexbeam as fb
from flexbeam.cli import main
from flexbeam.model.config import load_aircraft
from flexbeam.timedomain.simulate import one_minus_cosine_gust, simulate

EX = Path(__file__).resolve().parents[2] / "examples"
U, B = 25.0, 0.5


def wing(gust_model="kuessner", incidence=0.02):
    ac = load_aircraft(EX / "hale_wing.toml")
    m = ac.members[0]
    m = replace(m, geometry=replace(m.geometry, elements=(8,)))
    s = replace(ac.aero.surfaces[0], incidence=incidence)
    return replace(ac, members=(m,), aero=replace(ac.aero, surfaces=(s,), gust_model=gust_model))


def test_wind_input_adds_to_the_tunnel_flow():
    """A zero wind input leaves the wing at its static aeroelastic equilibrium (it used to
    replace the tunnel flow, switching the airflow off); a steady headwind component adds."""
    st = fb.solve_static(wing())
    M0 = abs(float(st.system.reaction(st.x, st.u)[4]))
    h = simulate(st.system, initial=st, t_end=0.2, dt=0.01, inputs={"wind_north_m_s": 0.0, "wind_down_m_s": 0.0})
    M = -h.outputs["root_M2_wing_Nm"]
    assert M0 > 10.0  # the wing at 0.02 rad carries lift
    np.testing.assert_allclose(M, M[0], rtol=1e-8)


@pytest.mark.parametrize("gust_model", ["kuessner", "uniform"])
def test_uniform_gust_input_equals_the_gust_field(gust_model):
    """A 1-cos wind_down_m_s history (updraft negative, NED) equals the 1-cos gust field that
    the tunnel flow carries onto the leading edges (uniform model: onto the reference line)
    at the same time, on an unswept wing where every strip meets the front at once."""
    w0, Lg, t0 = 0.5, 5.0, 0.05
    st = fb.solve_static(wing(gust_model))
    x_station = B if gust_model == "kuessner" else 0.0
    a = simulate(st.system, initial=st, t_end=0.4, dt=0.002,
                 inputs={"wind_down_m_s": one_minus_cosine_gust(-w0, Lg, U, start=t0)})
    b = simulate(st.system, initial=st, t_end=0.4, dt=0.002,
                 inputs={"gust": fb.DiscreteGust(w0, Lg, front=x_station + U * t0)})
    Ma, Mb = a.outputs["root_M2_wing_Nm"], b.outputs["root_M2_wing_Nm"]
    assert np.ptp(Ma) > 10.0
    # (the field meets the statically deformed wing, whose bent and twisted stations sit up to
    # 0.025 m aft of the undeformed ones: a time shift of up to 1 ms at the tip)
    np.testing.assert_allclose(Ma, Mb, atol=5e-3 * np.ptp(Ma))


def test_gust_field_reaches_a_clamped_wing():
    """The field travels with the tunnel flow: a gust starting at the root at 0.1 s leaves the
    wing alone before it and loads it after (before the fix it never reached a clamped wing)."""
    st = fb.solve_static(wing())
    h = simulate(st.system, initial=st, t_end=0.3, dt=0.002,
                 inputs={"gust": fb.DiscreteGust(1.0, 10.0, front=B + U * 0.1)})
    M = -h.outputs["root_M2_wing_Nm"]
    before, after = h.time_s < 0.099, h.time_s > 0.15
    np.testing.assert_allclose(M[before], M[0], rtol=1e-9)
    assert M[after].max() > M[0] + 10.0


def test_cli_simulates_a_clamped_file(tmp_path, capsys):
    """`flexbeam simulate` on a clamped file: from the static aeroelastic equilibrium (no trim),
    with a gust carried past the wing."""
    f = tmp_path / "tunnel.csv"
    rc = main(["simulate", str(EX / "hale_wing.toml"), "--t-end", "0.3", "--dt", "0.005",
               "--gust", "1.0:10:0.05", "--out", str(f)])
    assert rc == 0
    out = capsys.readouterr().out
    assert "root_M2_wing_Nm" in out
    from flexbeam.io.csvio import read_columns

    cols = read_columns(f)
    M = cols["root_M2_wing_Nm"]
    assert abs(M[0]) < 1e-6  # the file's wing at zero angle in still conditions carries no lift
    assert np.abs(M).max() > 10.0  # the gust loads it


def test_simulate_starts_a_clamped_wing_from_its_static_aeroelastic_equilibrium():
    """flexbeam.simulate(ac) of a clamped wing with aerodynamics and no start state starts from
    flexbeam.solve_static at the file's airspeed and root angle (as `flexbeam simulate` does):
    it stays there in the steady tunnel flow.  initial="undeformed" releases the undeformed
    wing into the flow instead: it starts with no root moment and is loaded by the flow."""
    ac = wing()
    st = fb.solve_static(ac)
    M0 = float(st.system.reaction(st.x, st.u)[4])
    assert abs(M0) > 10.0  # the wing at 0.02 rad carries lift
    for engine in ("native", "python"):
        h = simulate(ac, t_end=0.1, dt=0.01, engine=engine)
        np.testing.assert_allclose(h.states[0], st.x, rtol=0, atol=1e-12 * np.abs(st.x).max())
        np.testing.assert_allclose(-h.outputs["root_M2_wing_Nm"], M0, rtol=1e-8)
    u = simulate(ac, initial="undeformed", t_end=0.1, dt=0.01)
    np.testing.assert_allclose(u.states[0], u.system.initial_state(), atol=1e-15)
    assert abs(u.outputs["root_M2_wing_Nm"][0]) < 1e-9
    assert abs(u.outputs["root_M2_wing_Nm"][-1]) > 1e-3 * abs(M0)  # the flow starts to bend it
    with pytest.raises(fb.ConfigError, match="undeformed"):
        simulate(ac, initial="deformed", t_end=0.1, dt=0.01)


def test_turbulence_on_a_clamped_wing_same_on_both_engines_and_follows_the_gust():
    """A turbulence-like uniform vertical wind history (a sum of sines over 0.3 ... 3 rad/s,
    around the first bending mode at 2.24 rad/s) on the clamped HALE wing at zero angle: the
    compiled and the Python engines give the same root bending (to 1e-9 of its range), and it
    follows the gust.  Reference: quasi-steady strip theory on the rigid wing, an updraft w
    giving the lift pi rho U c w per length and the root bending moment pi rho U c w s^2 / 2
    ([PHC01] data: rho = 0.0889 kg/m^3, U = 25 m/s, c = 1 m, s = 16 m).  Sign: an updraft
    bends the wing up as positive incidence does (-root_M2 grows).  Magnitude: the dynamic
    response is fitted to the quasi-steady moment with a gain between 0.3 and 3 and a
    correlation above 0.5 (it lags and is filtered by the structure and the Kuessner/Wagner
    build-up, so no closer bound); and a slowly applied, held updraft settles on the static
    aeroelastic equilibrium in the same wind (flexbeam.solve_static, within 3 % after 25 s),
    which is 1 to 3 times the rigid quasi-steady moment (the lift ahead of the elastic axis
    twists the wing nose up: 25 m/s is 67 % of the 37.3 m/s divergence speed)."""
    ac = wing(incidence=0.0)
    rho, c, s = 0.0889, 1.0, 16.0
    rng = np.random.default_rng(1)
    om = np.linspace(0.3, 3.0, 8)
    ph = rng.uniform(0.0, 2.0 * np.pi, om.size)
    amp = 0.2 / np.sqrt(om)

    def updraft(t):  # m/s, faded in over 0.5 s
        return float(np.sum(amp * np.sin(om * t + ph)) * min(1.0, t / 0.5))

    runs = {e: simulate(ac, t_end=8.0, dt=0.02, engine=e, inputs={"wind_down_m_s": lambda t: -updraft(t)})
            for e in ("native", "python")}
    Mn, Mp = (-runs[e].outputs["root_M2_wing_Nm"] for e in ("native", "python"))
    assert np.ptp(Mn) > 100.0
    np.testing.assert_allclose(Mn, Mp, rtol=0, atol=1e-9 * np.ptp(Mn))
    qs = np.array([np.pi * rho * U * c * updraft(t) * s ** 2 / 2 for t in runs["native"].time_s])
    dM = Mn - Mn[0]
    gain, corr = dM @ qs / (qs @ qs), np.corrcoef(dM, qs)[0, 1]
    assert 0.3 < gain < 3.0 and corr > 0.5, (gain, corr)
    # the slow limit: a held updraft of 0.2 m/s (ramped in over 2 s)
    w0 = 0.2
    h = simulate(ac, t_end=25.0, dt=0.02, inputs={"wind_down_m_s": lambda t: -w0 * min(1.0, t / 2.0)})
    st0 = fb.solve_static(ac)
    u = st0.u.copy()
    u[st0.system.layout.u_wind] = [-U, 0.0, w0]  # file frame: z up
    st = fb.solve_static(st0.system, u=u)
    static = float(st.system.reaction(st.x, st.u)[4] - st0.system.reaction(st0.x, st0.u)[4])
    M = -h.outputs["root_M2_wing_Nm"]
    assert static > 0.0 and M[-1] - M[0] > 0.0
    np.testing.assert_allclose(M[-1] - M[0], static, rtol=0.03)
    assert 1.0 < static / (np.pi * rho * U * c * w0 * s ** 2 / 2) < 3.0
