"""The compiled engine (fb_engine.h, engine="native") equals the Python march (engine="python").

Oracle: flexbeam.simulate with engine="python" (flexbeam.timedomain.integrate.Stepper and
flexbeam.timedomain.outputs.OutputEvaluator).  The engine mirrors the Stepper decision for decision, so the
marches take the same Newton iterations and factorisations and agree to round-off; tolerance:
every output within 1e-9 of its peak over the run (plus 1e-12 of the largest peak among the
outputs of its unit, for outputs that are zero up to round-off, e.g. the sideslip or the
torsion moment of a symmetric flight), every unknown
within 1e-9 of its typical magnitude (System.scales).  Also: every simulate input reaches the
engine (controls, thrust, density, wind, applied loads, the gust field, CSV series), the saved
state restores bit-identically, bad states and non-finite inputs give typed errors, and without
a C compiler simulate warns once and runs the Python path.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import flexbeam as fb
from flexbeam.system.signals import identifier

SIM = sys.modules["flexbeam.timedomain.simulate"]  # the module (flexbeam.simulate is also the function)
EX = Path(__file__).resolve().parents[2] / "examples"
REL, ABS = 1e-9, 1e-12



def assert_same_march(hp, hn, what="", ignore=()):
    """Outputs (but ``ignore``) and states of two TimeHistories agree (REL of each output's peak,
    REL of each unknown's scale); returns the largest output difference relative to its peak."""
    assert list(hp.outputs) == list(hn.outputs), what
    assert np.array_equal(hp.time_s, hn.time_s)
    worst = 0.0
    unit_peak: dict = {}  # the largest peak among outputs of each unit (the name's last token)
    for k, a in hp.outputs.items():
        u = k.rsplit("_", 1)[-1]
        unit_peak[u] = max(unit_peak.get(u, 1.0), float(np.max(np.abs(a))))
    for k, a in hp.outputs.items():
        if k in ignore:
            continue
        b = hn.outputs[k]
        peak = float(np.max(np.abs(a)))
        err = float(np.max(np.abs(a - b)))
        tol = REL * peak + ABS * unit_peak[k.rsplit("_", 1)[-1]]
        assert err <= tol, f"{what}: {k} differs by {err:.3g} (peak {peak:.3g})"
        if peak > 1e-6:
            worst = max(worst, err / peak)
    scale, _ = hp.system.scales(hp.system.default_inputs())
    dx = max(float(np.max(np.abs(xa - xb) / scale)) for xa, xb in zip(hp.states, hn.states))
    assert dx <= REL, f"{what}: states differ by {dx:.3g} of their scale"
    return worst


def _with_gust_model(ac, gust_model):
    from dataclasses import replace

    return replace(ac, aero=replace(ac.aero, gust_model=gust_model))


def _gust_case(name, gust_model="kuessner"):
    ac = _with_gust_model(fb.load_aircraft(EX / f"{name}.toml"), gust_model)
    if name == "hale_wing":  # clamped in its wind tunnel: the gust sweeps over it
        return ac, None, {"gust": fb.DiscreteGust(2.0, 10.0, front=-3.0, direction=(0.0, 0.3, 1.0))}
    tr = fb.trim(fb.System(ac, inertial_axes=True))
    c = identifier(ac.controls[0].name) + "_rad"
    d0 = tr.controls_rad[ac.controls[0].name]
    speed = tr.airspeed_m_s
    gust = fb.DiscreteGust(3.0, 2.0 * speed, front=1.0 * speed)  # met after 1 s, 2 s long
    return ac, tr, {"gust": gust, c: lambda t: d0 + (0.02 if 5.0 <= t < 6.0 else 0.0)}


@pytest.mark.parametrize("gust_model", ["kuessner", "uniform"])
@pytest.mark.parametrize("name", ["flying_wing", "flying_wing_case1", "conventional", "hale_wing"])
def test_gust_march_equals_python(native, name, gust_model):
    """A 10 s march through a 1-cos gust field (and a control pulse) equals Python's, with the
    Kuessner gust-lag states (strips meet the field at their leading edges) and without."""
    ac, tr, inputs = _gust_case(name, gust_model)
    hp = fb.simulate(ac, tr, t_end=10.0, dt=0.01, inputs=inputs, engine="python")
    hn = fb.simulate(ac, tr, t_end=10.0, dt=0.01, inputs=inputs, engine="native")
    assert hn.stats.get("engine") == "native"
    assert (hp.system.layout.n_gust == 3) == (gust_model == "kuessner")
    worst = assert_same_march(hp, hn, name)
    for k in ("steps", "iterations", "factorizations", "rejected"):
        assert hp.stats[k] == hn.stats[k], (k, hp.stats, hn.stats)
    # the gust did something
    key = "tip_dz_wing_m" if "tip_dz_wing_m" in hp.outputs else next(k for k in hp.outputs if k.startswith("tip_dz"))
    assert np.ptp(hp.outputs[key]) > 1e-3
    print(f"{name}: largest output difference {worst:.2e} of its peak")


@pytest.mark.parametrize("gust_model", ["kuessner", "uniform"])
def test_every_input_reaches_the_engine(native, tmp_path, gust_model):
    """Controls, per-engine and total thrust, density, wind, a CSV series and the trapezoid
    method: the native march equals Python's (with Kuessner gust-lag states a wind input goes
    to every station's wind, and the outputs see it as the uniform wind)."""
    ac = _with_gust_model(fb.load_aircraft(EX / "conventional.toml"), gust_model)
    tr = fb.trim(fb.System(ac, inertial_axes=True))
    names = SIM.input_names(tr.system)
    ctrl = [n for n in names if n.endswith("_rad")]
    T0 = float(np.sum(tr.u[tr.system.layout.u_thrust]))
    csv = tmp_path / "in.csv"
    csv.write_text("time_s," + ctrl[0] + "\n0.0,%r\n0.2,%r\n0.6,%r\n" % (
        tr.controls_rad[ac.controls[0].name], tr.controls_rad[ac.controls[0].name] + 0.03,
        tr.controls_rad[ac.controls[0].name] - 0.01))
    inputs = dict(SIM.inputs_from_csv(csv))
    inputs.update({"thrust_N": lambda t: T0 * (1.1 if t > 0.3 else 1.0), "density_kg_m3": 1.1,
                   "wind_north_m_s": lambda t: 0.5 * np.sin(3 * t), "wind_down_m_s": -0.3,
                   "wind_east_m_s": lambda t: 0.2 if t > 0.5 else 0.0})
    for m in ("bdf2", "trapezoid"):
        hp = fb.simulate(ac, tr, t_end=1.0, dt=0.01, inputs=inputs, method=m, engine="python")
        hn = fb.simulate(ac, tr, t_end=1.0, dt=0.01, inputs=inputs, method=m, engine="native")
        assert_same_march(hp, hn, m)
    assert np.ptp(hp.outputs["beta_rad"]) > 1e-4  # the side wind arrived


def test_applied_loads_and_save_every(native):
    """An applied load's input (a 6-vector function of time) and save_every reach the engine."""
    ac = fb.load_aircraft(EX / "verification" / "tip_load_elastica.toml")
    s = fb.System(ac)
    load = [n for n in SIM.input_names(s) if n.startswith("load_")][0]
    F = np.asarray(s.default_inputs()[1:7])
    inputs = {load: lambda t: F * min(1.0, t / 0.05) * 0.01}
    hp = fb.simulate(s, None, t_end=0.2, dt=0.002, inputs=inputs, save_every=7, engine="python")
    hn = fb.simulate(s, None, t_end=0.2, dt=0.002, inputs=inputs, save_every=7, engine="native")
    # a structure at rest has no defined angle of attack or sideslip (atan2 of round-off)
    assert_same_march(hp, hn, "load", ignore=("alpha_rad", "beta_rad"))
    assert len(hp.time_s) == 1 + 100 // 7 + 1
    assert np.ptp(np.concatenate([hp.outputs[k] for k in hp.outputs if k.startswith("tip_dz")])) > 1e-5


def test_stepper_is_native_and_equal(native):
    """Stepper(system) is the engine's by default and steps as Python's to round-off."""
    from flexbeam.timedomain.integrate import Stepper

    s = fb.System(fb.load_aircraft(EX / "flying_wing.toml"))
    tr = fb.trim(s)
    sn, sp = Stepper(s), Stepper(s, engine="python")
    assert sn.compiled and not sp.compiled
    a = sn.initial_state(tr.x, tr.u, attitude=tr.attitude())
    b = sp.initial_state(tr.x, tr.u, attitude=tr.attitude())
    u = tr.u.copy()
    u[s.layout.u_controls.start] += 0.02
    for k in range(30):
        a, b = sn.step(a, u, 0.01, restart=k == 0), sp.step(b, u, 0.01, restart=k == 0)
    scale = sp.x_scale
    assert np.max(np.abs(a.x - b.x) / scale) < 1e-10
    assert np.max(np.abs(a.quaternion - b.quaternion)) < 1e-12 and np.max(np.abs(a.position - b.position)) < 1e-9
    assert (sn.stats.iterations, sn.stats.factorizations) == (sp.stats.iterations, sp.stats.factorizations)
    # a copy of a Python stepper stays one (copy calls __new__ without arguments)
    import copy

    assert type(copy.deepcopy(Stepper(s, engine="python"))) is Stepper
    # the adaptive step (Python logic over the native step) works as well
    st, h, h_next = sn.adaptive_step(a, u, 0.02)
    assert st.t == pytest.approx(a.t + h) and h_next > 0


def _engine(native, name="flying_wing"):
    s = fb.System(fb.load_aircraft(EX / f"{name}.toml"), inertial_axes=True)
    tr = fb.trim(s)
    e = native.NativeEngine(s, tr.x, tr.u, attitude=tr.attitude())
    e.set_gust_field(fb.DiscreteGust(3.0, 10.0, front=1.0))
    return s, tr, e


def test_state_restores_bit_identically(native):
    """Save mid-gust, continue; restore (same engine, a new one), continue: bit for bit."""
    s, tr, e = _engine(native)
    e.set_option("auto_restart", 1)
    for k in range(15):
        e.step(0.01)
    e.set_input("flap_rad", e.get_input("flap_rad") + 0.01)
    saved = e.get_state()
    ref = []
    for k in range(25):
        e.step(0.01)
        ref.append(e.outputs())
    x_ref = e.x
    for target in (e, native.NativeEngine(s, tr.x, tr.u, attitude=tr.attitude())):
        target.set_state(saved)
        got = []
        for k in range(25):
            target.step(0.01)
            got.append(target.outputs())
        assert np.array_equal(np.array(ref), np.array(got))
        assert np.array_equal(x_ref, target.x)


def test_bad_states_and_inputs(native):
    """Garbage, truncated, corrupted or foreign states: FB_ERR_STATE, engine unchanged; non-finite
    inputs: FB_ERR_INPUT with the input's name, no NaN in the state."""
    s, tr, e = _engine(native)
    e.step(0.01)
    good = e.get_state()
    x = e.x
    other = native.NativeEngine(s, tr.x, tr.u, attitude=tr.attitude(), position=[1.0, 0.0, 0.0])
    for bad in (good[:-1], good[:40], b"\0" * len(good), good[:60] + bytes([good[60] ^ 4]) + good[61:],
                other.get_state()):
        with pytest.raises(native.EngineError, match="serialised state") as exc:
            e.set_state(bad)
        assert exc.value.code == 7
        assert np.array_equal(e.x, x)
    for v in (np.nan, np.inf, -np.inf):
        with pytest.raises(native.EngineError, match="'flap_rad' = .* is not finite") as exc:
            e.set_input("flap_rad", v)
        assert exc.value.code == 1
    with pytest.raises(native.EngineError, match="must be positive"):
        e.step(np.nan)
    e.step(0.01)
    assert np.all(np.isfinite(e.x)) and np.all(np.isfinite(e.outputs()))


def test_gust_met_at_a_time(native):
    """fb_engine_set_gust(A, L, start_s, dir) is the DiscreteGust whose front is where the
    reference node gets at start_s at its current inertial velocity along x."""
    from flexbeam.timedomain.integrate import quat_to_matrix

    s, tr, a = _engine(native)
    a.clear_gust()
    b = native.NativeEngine(s, tr.x, tr.u, attitude=tr.attitude())
    st = b.march_state()
    vx = (quat_to_matrix(st.quaternion) @ st.x[s.layout.node_vars()[s.root, 0:3]])[0]
    d = np.array([0.0, 0.0, 1.0])
    assert a._lib.fb_engine_set_gust(a._e, 3.0, 10.0, 0.5, d.ctypes.data_as(native.F64)) == 0
    b.set_gust_field(fb.DiscreteGust(3.0, 10.0, front=st.position[0] + 0.5 * vx))
    for _ in range(60):
        a.step(0.01)
        b.step(0.01)
    ya, yb = a.outputs(), b.outputs()
    assert np.all(np.abs(ya - yb) <= 1e-10 * np.maximum(np.abs(yb), 1.0))  # (the front to round-off)
    assert abs(a.output_dict()["alpha_rad"] - tr.angle_of_attack_rad) > 1e-3  # the gust was met
