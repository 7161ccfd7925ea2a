"""The compiled engine carries the Kuessner gust-lag states of flexbeam.aero.gust.

(Their residual, Jacobian and E(u) equal Python's in test_model.py, their marches in
test_engine.py, the leading-edge stations in test_outputs.py.)  Here: a model with them is
taken (no fallback to Python), the data name the Sears & Sparks coefficients, the C side
refuses inconsistent gust-lag data with a message, and the lag is real: a step of the wind
input builds the lift of a clamped wing in its tunnel more slowly than without the states.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import flexbeam as fb
from flexbeam.aero.gust import KUESSNER
from flexbeam.engine import datafile
from flexbeam.engine.model_data import model_arrays

EX = Path(__file__).resolve().parents[2] / "examples"


def _hale(gust_model="kuessner"):
    ac = fb.load_aircraft(EX / "hale_wing.toml")
    return fb.System(replace(ac, aero=replace(ac.aero, gust_model=gust_model)))



def test_model_data_carry_the_coefficients():
    s = _hale()
    assert s.layout.n_gust == 3
    a = model_arrays(s)
    assert int(a["sys.n_gust"]) == int(a["aero.n_gust"]) == 3
    assert np.array_equal(a["aero.gust_A"], KUESSNER.A) and np.array_equal(a["aero.gust_beta"], KUESSNER.beta)


def test_c_model_refuses_inconsistent_gust_data(native):
    from flexbeam.engine.model import NativeModel

    arrays = model_arrays(_hale())
    NativeModel(data=datafile.to_bytes(arrays))  # accepted as written
    bad = dict(arrays, **{"aero.n_gust": np.int32(2)})
    with pytest.raises(Exception, match="aero.gust_A"):  # the coefficients' count
        NativeModel(data=datafile.to_bytes(bad))
    bad.update({"aero.gust_A": arrays["aero.gust_A"][:2], "aero.gust_beta": arrays["aero.gust_beta"][:2]})
    with pytest.raises(Exception, match="aero data do not fit the model"):  # the model's count
        NativeModel(data=datafile.to_bytes(bad))
    bad = dict(arrays, **{"sys.n_gust": np.int32(99)})
    with pytest.raises(Exception, match="sys.n_gust"):
        NativeModel(data=datafile.to_bytes(bad))


def test_simulate_and_stepper_take_the_compiled_engine(native):
    from flexbeam.timedomain.integrate import Stepper

    s = _hale()
    assert Stepper(s).compiled
    st = fb.solve_static(s)
    h = fb.simulate(s, initial=st, t_end=0.05, dt=0.01, inputs={"gust": fb.DiscreteGust(1.0, 10.0, front=0.5)})
    assert h.stats.get("engine") == "native"


def test_the_lift_builds_up_through_the_lag(native):
    """A 1 m/s step of the vertical wind input on the clamped HALE wing: the root bending
    moment's first response is smaller with the gust-lag states (psi(0) = 1 - sum A = 0.08 of
    the lift at once; Kuessner 1936) than with the uniform model, and both march on the engine."""
    first = {}
    for gm in ("kuessner", "uniform"):
        s = _hale(gm)
        st = fb.solve_static(s)
        h = fb.simulate(s, initial=st, t_end=0.02, dt=0.01, inputs={"wind_down_m_s": -1.0})
        assert h.stats.get("engine") == "native"
        m = h.outputs["root_M2_wing_Nm"]
        first[gm] = abs(m[1] - m[0])
    assert first["uniform"] > 0
    assert first["kuessner"] < 0.7 * first["uniform"]


def test_native_stepper_equals_python_with_the_lag_states(native):
    """Stepper steps of the clamped HALE wing with a station-wind gust on every strip: the
    compiled stepper's states (gust-lag states included) equal Python's to 1e-10 of their scale."""
    from flexbeam.timedomain.integrate import Stepper

    s = _hale()
    L = s.layout
    st0 = fb.solve_static(s)
    sn, sp = Stepper(s), Stepper(s, engine="python")
    assert sn.compiled and not sp.compiled
    a, b = sn.initial_state(st0.x, st0.u), sp.initial_state(st0.x, st0.u)
    u = st0.u.copy()
    u[L.u_station_wind.start + 2:L.u_station_wind.stop:3] += 1.5  # a vertical gust on every station
    for k in range(20):
        a, b = sn.step(a, u, 0.01, restart=k == 0), sp.step(b, u, 0.01, restart=k == 0)
    assert np.max(np.abs(a.x - b.x) / sp.x_scale) < 1e-10
    g = L.gust(b.x)
    assert np.abs(g).max() > 0.1  # the lag states moved
    assert (sn.stats.iterations, sn.stats.factorizations) == (sp.stats.iterations, sp.stats.factorizations)
