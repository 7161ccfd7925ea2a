"""Validity monitoring: each surface's largest angle of attack per saved time, and one warning
when a run leaves the range its aerodynamic model describes (issue 16, item 4).

The stiff clamped wing of test_airfoil_tables sits in a tunnel at a set incidence, so its
strips' angle of attack is that incidence (elastic twist ~1e-5 rad): the monitored angle is
checked against it, and the warning against the airfoil's range.
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from test_airfoil_tables import tunnel_wing

import flexbeam as fb
from flexbeam.aero.airfoils import AirfoilTable, naca0015_sk1981
from flexbeam.aero.data import Airfoil
from flexbeam.timedomain.validity import SIDESLIP_LIMIT_RAD, AlphaMonitor, ValidityWarning, surface_names


def run(airfoil, deg, inflow=0):
    ac = tunnel_wing(airfoil, np.radians(deg), inflow)
    st = fb.solve_static(ac)
    # (with inflow the wing carries Kuessner gust-lag states, which the compiled engine does not
    # size yet on this branch: the Python path)
    return fb.simulate(st.system, st, t_end=0.02, dt=0.01, engine="native" if inflow == 0 else "python")


@pytest.mark.parametrize("inflow", [0, 4])
def test_attached_run_is_quiet_and_reports_its_angle(inflow):
    with warnings.catch_warnings():
        warnings.simplefilter("error", ValidityWarning)
        h = run(Airfoil("lin", Cd0=0.01), 5.0, inflow)
    a = h.outputs["max_alpha_beam_rad"]
    assert len(a) == len(h.time_s) and np.abs(a - np.radians(5.0)).max() < 1e-3
    assert h.validity.ok and h.validity.messages() == []
    assert abs(h.validity.surfaces["beam"].max_abs_alpha_rad - np.radians(5.0)) < 1e-3


def test_linear_model_beyond_stall_warns_once():
    with pytest.warns(ValidityWarning, match="alpha_stall_rad") as rec:
        h = run(Airfoil("lin", Cd0=0.01, alpha_stall=np.radians(12.0)), 20.0)
    assert len([w for w in rec if issubclass(w.category, ValidityWarning)]) == 1
    sv = h.validity.surfaces["beam"]
    assert not h.validity.ok and sv.first_outside_s == 0.0 and abs(sv.max_abs_alpha_rad - np.radians(20.0)) < 1e-3
    assert "beam" in h.validity.messages()[0]


def test_full_range_table_covers_stall():
    tab = naca0015_sk1981()
    with warnings.catch_warnings():
        warnings.simplefilter("error", ValidityWarning)
        h = run(Airfoil("n", Cl_alpha=tab.lift_slope(), table=tab), 20.0)
    assert h.validity.ok and abs(h.outputs["max_alpha_beam_rad"][-1] - np.radians(20.0)) < 1e-3


def test_partial_table_warns_beyond_its_range():
    a = np.radians([-10.0, 0.0, 10.0])
    tab = AirfoilTable(a, 2 * np.pi * a, [0.01] * 3, [0.0] * 3)
    with pytest.warns(ValidityWarning, match="table"):
        h = run(Airfoil("p", Cl_alpha=2 * np.pi, table=tab), 15.0)
    assert h.validity.surfaces["beam"].high_rad == pytest.approx(np.radians(10.0))


def test_sideslip_is_reported():
    ac = tunnel_wing(Airfoil("lin"), 0.0)
    s = fb.System(ac)
    mon = AlphaMonitor(s, warn=False)
    x, u = s.initial_state(), s.default_inputs()
    mon(0.0, x, u, sideslip_rad=0.5 * SIDESLIP_LIMIT_RAD)
    assert mon.report.ok
    mon(1.0, x, u, sideslip_rad=-1.0)
    assert not mon.report.ok and mon.report.sideslip_first_outside_s == 1.0
    assert "sideslip" in mon.report.messages()[0]


def test_surface_names():
    ac = fb.load_aircraft(Path(__file__).parents[2] / "examples" / "conventional.toml")
    names = surface_names(ac)
    assert len(names) == len(ac.aero.surfaces) + len(ac.aero.rigid_surfaces) and len(set(names)) == len(names)


def test_native_and_python_histories_report_the_same_angles():
    """The compiled engine's history is monitored over its saved states: the same angles as
    the Python path (to the engines' agreement, 1e-9 rad)."""
    ac = tunnel_wing(Airfoil("lin", Cd0=0.01), np.radians(4.0), 0)
    st = fb.solve_static(ac)
    inputs = {"flap_rad": lambda t: 0.1 * np.sin(20 * t)}
    hn = fb.simulate(st.system, st, t_end=0.1, dt=0.01, inputs=inputs)
    hp = fb.simulate(st.system, st, t_end=0.1, dt=0.01, inputs=inputs, engine="python")
    if hn.stats.get("engine") != "native":
        pytest.skip("no C compiler: the compiled engine did not run")
    np.testing.assert_allclose(hn.outputs["max_alpha_beam_rad"], hp.outputs["max_alpha_beam_rad"], atol=1e-9)
    assert hn.validity.ok and hp.validity.ok
