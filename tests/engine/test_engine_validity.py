"""Validity monitoring in the compiled engine equals Python's (flexbeam.timedomain.validity).

Oracle: :class:`flexbeam.timedomain.validity.AlphaMonitor` evaluated at the engine's own march states
(unknowns and the step's input vector, read back with fb_engine_march_state), so the
comparison is of the angle computation alone: ``max_alpha_<surface>_rad`` within 1e-12 rad of
the Python value at every output call, the first time each surface left its range and the
sideslip record equal, and each event's log message produced exactly once.  Cases: the flying
wing (one flexible surface with 6 Peters inflow states, no table: the attached range
alpha_stall_rad = 15 deg) through a 1-cos gust strong enough to leave it, and the conventional
aircraft (two flexible surfaces and a rigid fin: the rigid-surface path) with a flap and
rudder step.
"""
from __future__ import annotations

import ctypes as ct
from pathlib import Path

import numpy as np
import pytest

import flexbeam as fb
from flexbeam.engine.binding import F64, f64
from flexbeam.system.signals import validity_signals
from flexbeam.timedomain.validity import AlphaMonitor, engine_report

EX = Path(__file__).resolve().parents[2] / "examples"



def _march_state(eng):
    """(t, x, u) of the engine's march state."""
    L, e = eng._lib, eng._e
    td = np.zeros(2)
    x, u = np.zeros(eng.n), np.zeros(eng.nu)
    L.fb_engine_march_state.argtypes = [ct.c_void_p, F64, F64, F64, F64, F64, F64, F64]
    L.fb_engine_march_state(e, f64(td), f64(x), None, None, f64(u), None, None)
    return float(td[0]), x, u


def _run(native, name, inputs, gust=None, t_end=1.5, dt=0.02):
    ac = fb.load_aircraft(EX / f"{name}.toml")
    system = fb.System(ac, inertial_axes=True)
    tr = fb.trim(system)
    eng = native.NativeEngine(system, tr.x, tr.u, attitude=tr.attitude(), internal_step_s=dt)
    if gust is not None:
        eng.set_gust_field(gust)
    monitor = AlphaMonitor(system, warn=False)
    names = [v["name"] for v in validity_signals(system)]
    assert names and all(n in eng.output_names for n in names)
    rows, messages = [], []
    for k in range(int(round(t_end / dt)) + 1):
        if k:
            for key, value in inputs(k * dt).items():
                eng.set_input(key, value)
            eng.step(dt)
        y = eng.output_dict()
        t, x, u = _march_state(eng)
        py = monitor(t, x, u, y["beta_rad"])
        rows.append(([y[n] for n in names], [py[n] for n in names]))
        messages += eng.validity_messages()
    return system, eng, monitor, np.array(rows), messages


def test_flying_wing_gust_leaves_attached_range(native):
    gust = fb.DiscreteGust(amplitude=10.0, length=20.0, front=-5.0, direction=(0.0, 0.0, 1.0))
    system, eng, monitor, rows, messages = _run(native, "flying_wing", lambda t: {}, gust)
    c, py = rows[:, 0], rows[:, 1]
    assert np.max(np.abs(c - py)) < 1e-12
    assert np.max(np.abs(py)) > ac_stall(system) + 0.02  # the gust takes the wing beyond 15 deg: the case tests the event
    rep, prep = engine_report(eng, system.aircraft), monitor.report
    w, pw = rep.surfaces["wing"], prep.surfaces["wing"]
    assert pw.first_outside_s is not None
    assert w.first_outside_s == pytest.approx(pw.first_outside_s, abs=1e-12)
    assert w.max_abs_alpha_rad == pytest.approx(pw.max_abs_alpha_rad, abs=1e-12)
    assert (w.low_rad, w.high_rad) == (pw.low_rad, pw.high_rad) == (-ac_stall(system), ac_stall(system))
    assert rep.max_abs_sideslip_rad == pytest.approx(prep.max_abs_sideslip_rad, abs=1e-12)
    assert rep.sideslip_first_outside_s is None  # a symmetric vertical gust: no sideslip
    assert len(messages) == 1 and "surface 'wing'" in messages[0] and "alpha_stall_rad" in messages[0]
    assert f"t = {pw.first_outside_s:.6g} s" in messages[0]
    eng.reset()  # a reset clears the record
    assert engine_report(eng, system.aircraft).ok and engine_report(eng, system.aircraft).surfaces["wing"].max_abs_alpha_rad == 0.0
    eng.set_gust_field(gust)  # paused (steps to be undone): the same gust leaves the record alone
    eng.pause_validity(True)
    for _ in range(40):
        eng.step(0.02)
        eng.outputs()
    assert engine_report(eng, system.aircraft).ok and engine_report(eng, system.aircraft).surfaces["wing"].max_abs_alpha_rad == 0.0
    assert eng.validity_messages() == []
    eng.pause_validity(False)
    eng.outputs()
    assert engine_report(eng, system.aircraft).surfaces["wing"].max_abs_alpha_rad > 0.05  # recording again
    eng.reset()
    assert engine_report(eng, system.aircraft).ok and engine_report(eng, system.aircraft).surfaces["wing"].max_abs_alpha_rad == 0.0


def ac_stall(system):
    return system.aircraft.aero.surfaces[0].airfoil.alpha_stall


def test_conventional_rigid_fin_and_sideslip(native):
    def inputs(t):  # a side wind gust and an elevator step: sideslip beyond 20 deg, angles on every surface
        return {"wind_east_m_s": 0.6 * airspeed if t > 0.1 else 0.0, "elevator_rad": -0.3 if t > 0.1 else 0.0}

    airspeed = fb.load_aircraft(EX / "conventional.toml").flight.airspeed
    system, eng, monitor, rows, messages = _run(native, "conventional", inputs, t_end=1.0)
    c, py = rows[:, 0], rows[:, 1]
    assert c.shape[1] == 5  # the wing's three surfaces (ailerons outboard), horizontal tail, the rigid vertical tail
    assert np.max(np.abs(c - py)) < 1e-12
    assert np.max(np.abs(py[:, 4])) > 0.1  # the side wind turns the fin's flow
    rep, prep = engine_report(eng, system.aircraft), monitor.report
    for n, s in prep.surfaces.items():
        assert rep.surfaces[n].max_abs_alpha_rad == pytest.approx(s.max_abs_alpha_rad, abs=1e-12)
        assert rep.surfaces[n].first_outside_s == s.first_outside_s
    assert rep.max_abs_sideslip_rad == pytest.approx(prep.max_abs_sideslip_rad, abs=1e-12)
    assert prep.sideslip_first_outside_s is not None and rep.sideslip_first_outside_s == prep.sideslip_first_outside_s
    left = any(s.first_outside_s is not None for s in prep.surfaces.values())
    assert len(messages) == 1 + left
    assert "sideslip beyond 0.349 rad" in messages[-1]
    assert eng.validity_messages() == []  # once each
