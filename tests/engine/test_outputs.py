"""The compiled outputs, shape recovery and gust field equal Python's.

Oracle: flexbeam.simulate (``_Outputs``, ``_station_positions``, ``with_gust``, ``DiscreteGust``),
flexbeam.analysis.shape.recover_shape and flexbeam.system.signals.output_signals, evaluated at the states of short
Python marches with a control step and a 1-cos gust field: the free flying wing and conventional
aircraft from their trims, and the clamped HALE wing in its wind tunnel.  Tolerances: every
output within 1e-12 of max(its peak over the run, 1) (so absolute 1e-12 in SI units for outputs
that are ~0, e.g. the sideslip of a symmetric flight); node positions within 1e-12 of the largest
coordinate, frames within 1e-12; station positions and winds within 1e-14 (relative to
max(1, largest coordinate) and to max(1, amplitude)).  The C code is also run under
AddressSanitizer/UBSan from a test program (init, evaluate, free in a loop, a broken model).
"""
from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import flexbeam as fb
from flexbeam.analysis.shape import recover_shape
from flexbeam.engine import build, datafile
from flexbeam.timedomain.integrate import quat_to_matrix
from flexbeam.system.signals import output_signals

SIM = sys.modules["flexbeam.timedomain.simulate"]  # the module (flexbeam.simulate is also the function)
EX = Path(__file__).resolve().parents[2] / "examples"
HERE = Path(__file__).resolve().parent
T_END, DT = 0.3, 0.01


@pytest.fixture(scope="module")
def native():
    try:
        build.library(extra=("-Werror",))
    except build.CompilerNotFound as exc:
        pytest.skip(str(exc))
    import outputs_binding

    return outputs_binding


def _evaluator_name() -> str:
    """The name under which simulate holds its Python output evaluator."""
    return "_Outputs" if hasattr(SIM, "_Outputs") else "OutputEvaluator"


def _control_input(control) -> str:
    """simulate's input name of a control (the control's name, or its signal name once the
    evaluator speaks the signal vocabulary)."""
    from flexbeam.system.signals import identifier

    return control.name if _evaluator_name() == "_Outputs" else f"{identifier(control.name)}_rad"


def python_evaluator(system):
    """Python's output evaluator (the oracle) for ``system``."""
    cls = getattr(SIM, _evaluator_name())
    return cls(system, None) if _evaluator_name() == "_Outputs" else cls(system)


def python_signals(system, raw: dict, initial_altitude_m: float = 0.0) -> dict[str, float]:
    """Python's FMU output values from a dict of the Python evaluator, as the FMU's slave forms
    them: the signal table's source times its scale (or, for entries without a source, the value
    under the signal's own name), plus the altitude parameter.  The one place to repoint when
    the evaluator renames its keys."""
    out = {}
    for o in output_signals(system):
        v = o.get("scale", 1.0) * float(raw[o["source"]]) if "source" in o else float(raw[o["name"]])
        if o.get("offset_parameter") == "initial_altitude_m":
            v += initial_altitude_m
        out[o["name"]] = v
    return out


class _Recorder:
    """Replaces simulate's output evaluator: records every (state, inputs, gust) it is called with."""

    def __init__(self):
        self.calls = []
        base = getattr(SIM, _evaluator_name())
        rec = self

        class Recording(base):
            def __call__(self, st, u, gust=None):
                r = super().__call__(st, u, gust)
                rec.calls.append((st, np.array(u, float), gust, r))
                return r

        self.cls = Recording


def _march(ac, initial, inputs):
    rec, name = _Recorder(), _evaluator_name()
    saved = getattr(SIM, name)
    setattr(SIM, name, rec.cls)
    try:
        h = SIM.simulate(ac, initial=initial, t_end=T_END, dt=DT, inputs=inputs, engine="python")
    finally:
        setattr(SIM, name, saved)
    return h, rec.calls


_CASES: dict = {}


def case(name: str):
    """(TimeHistory, recorded calls, gust) of a short march of example ``name`` (cached);
    "<example>/uniform": with the uniform gust model (otherwise the files' default, Kuessner)."""
    if name in _CASES:
        return _CASES[name]
    key = name
    name, *flags = name.split("/")
    ac = fb.load_aircraft(EX / f"{name}.toml")
    if "uniform" in flags:
        ac = dataclasses.replace(ac, aero=dataclasses.replace(ac.aero, gust_model="uniform"))
    gust = SIM.DiscreteGust(3.0, 10.0, front=2.0)
    if name == "hale_wing":  # clamped in the wind tunnel, stations at x ~ 0 inside the gust
        gust = SIM.DiscreteGust(2.0, 10.0, front=-3.0, direction=(0.0, 0.3, 1.0))
        h, calls = _march(ac, None, {"gust": gust})
    else:
        tr = fb.trim(ac)
        c = ac.controls[0]
        d0 = tr.controls_rad[c.name]
        h, calls = _march(ac, tr, {_control_input(c): lambda t: d0 + (0.05 if t >= 0.05 else 0.0), "gust": gust})
    _CASES[key] = (h, calls, gust)
    return _CASES[key]


AIRCRAFT = ["flying_wing", "conventional", "hale_wing"]
#: (the station winds and outputs also with the uniform gust model: strips at mid-element)
BOTH_MODELS = AIRCRAFT + ["conventional/uniform", "hale_wing/uniform"]


def _tolerances(system, calls, initial_altitude_m=0.0):
    ref = [python_signals(system, r, initial_altitude_m) for *_, r in calls]
    names = list(ref[0])
    peak = np.array([max(abs(v[n]) for v in ref) for n in names])
    return names, ref, 1e-12 * np.maximum(peak, 1.0)


@pytest.mark.parametrize("name", BOTH_MODELS)
def test_outputs_equal_python(native, name):
    """Every FMU output of the compiled evaluator equals Python's along a march (with the gust
    at the reference node, as simulate), and without a gust at a few states."""
    h, calls, gust = case(name)
    s = h.system
    no = native.NativeOutputs(s)
    names, ref, tol = _tolerances(s, calls)
    assert no.names == names == no.c_names()
    assert [no.c_index(n) for n in names] == list(range(len(names))) and no.c_index("no_such_output") == -1
    assert len(calls) == round(T_END / DT) + 1
    worst = np.zeros(len(names))
    for (st, u, g, _), r in zip(calls, ref):
        y = no.vector(st, u, g)
        worst = np.maximum(worst, np.abs(y - np.array([r[n] for n in names])))
    bad = {n: (w, t) for n, w, t in zip(names, worst, tol) if not w <= t}
    assert not bad, f"outputs off Python's (error, tolerance): {bad}"
    py = python_evaluator(s)
    for st, u, _, _ in calls[::10]:
        r = python_signals(s, py(st, u, None))
        y = no.vector(st, u, None)
        assert np.all(np.abs(y - np.array([r[n] for n in names])) <= tol)
    # the march did something: the wing tip moved
    tips = [n for n in names if n.startswith("tip_dz")]
    assert max(np.ptp([r[n] for r in ref]) for n in tips) > 1e-4


def test_signals_by_name(native):
    """A table of signal names only (no evaluator source or scale: the signals in their NED
    units, as an evaluator computing them under their own names) gives the same values."""
    h, calls, _ = case("conventional")
    s = h.system
    table = [{k: v for k, v in o.items() if k not in ("source", "scale")} for o in output_signals(s)]
    by_name = native.NativeOutputs(s, outputs=table, initial_altitude_m=100.0)
    names, ref, tol = _tolerances(s, calls, 100.0)
    for (st, u, g, _), r in zip(calls[::5], ref[::5]):
        assert np.all(np.abs(by_name.vector(st, u, g) - np.array([r[n] for n in names])) <= tol)


def test_altitude_parameter_and_constants(native):
    """altitude_m = initial_altitude_m + climb (set at build or changed later); constant
    entries ("trim:..." sources) come out as given times their scale."""
    h, calls, _ = case("flying_wing")
    s = h.system
    st, u, g, raw = calls[-1]
    table = output_signals(s) + [dict(name="trim_thrust_N", source="trim:thrust", scale=1.0),
                                 dict(name="trim_alpha_deg", source="trim:alpha", scale=180 / np.pi),
                                 dict(name="trim_pitch_rad")]
    no = native.NativeOutputs(s, outputs=table, constants={"trim:thrust": 2.5, "trim:alpha": 0.1,
                                                           "trim_pitch_rad": 0.03}, initial_altitude_m=1000.0)
    y = no.evaluate(st, u, g)
    ref = python_signals(s, raw, 1000.0)
    assert y["altitude_m"] == pytest.approx(ref["altitude_m"], abs=1e-12 * 1000.0)
    assert y["altitude_m"] == pytest.approx(1000.0 + st.position[2], abs=1e-9)  # + climb (file z up)
    assert y["trim_thrust_N"] == 2.5 and y["trim_alpha_deg"] == 0.1 * (180 / np.pi) and y["trim_pitch_rad"] == 0.03
    no.set_altitude(-50.0)
    assert no.evaluate(st, u, g)["altitude_m"] == pytest.approx(python_signals(s, raw, -50.0)["altitude_m"],
                                                                abs=1e-12 * 50.0)
    with pytest.raises(ValueError, match="not a quantity"):
        native.NativeOutputs(s, outputs=[dict(name="nope", source="nope_m", scale=1.0)])


@pytest.mark.parametrize("name", AIRCRAFT)
def test_shape_recovery_equals_python(native, name):
    """fb_shape_recover equals recover_shape: node positions and frames, element frames."""
    h, calls, _ = case(name)
    s = h.system
    no = native.NativeOutputs(s)
    scale = max(1.0, float(np.abs(s.mesh.node_pos).max()))
    for st, *_ in calls[::3]:
        ref = recover_shape(s, st.x)
        pos, frame, es, ee = no.shape(st.x)
        assert np.abs(pos - ref.node_pos).max() <= 1e-12 * scale
        assert np.abs(frame - ref.node_frame).max() <= 1e-12
        assert np.abs(es - ref.elem_start).max() <= 1e-12
        assert np.abs(ee - ref.elem_end).max() <= 1e-12
    # deformed: the shape differs from the undeformed mesh by far more than the tolerance
    assert np.abs(no.shape(calls[-1][0].x)[0] - s.mesh.node_pos).max() > 1e-3


@pytest.mark.parametrize("name", BOTH_MODELS)
def test_station_winds_equal_simulate(native, name):
    """Station positions from the start state equal _station_positions, and the per-station
    winds equal the ones simulate's with_gust put into the inputs of every step (evaluated at
    the state the step starts from)."""
    h, calls, gust = case(name)
    s, L = h.system, h.system.layout
    no = native.NativeOutputs(s)
    x0 = calls[0][0].x
    ref_pos = SIM._station_positions(s, x0)
    pos = no.set_stations(x0)
    assert pos.shape == ref_pos.shape == (L.n_stations, 3) and L.n_stations > 0
    assert np.abs(pos - ref_pos).max() <= 1e-14 * max(1.0, float(np.abs(ref_pos).max()))
    tol = 1e-14 * max(1.0, gust.amplitude)
    sl = L.u_station_wind
    seen = 0.0
    w0 = calls[0][1][L.u_wind]  # the start's wind carries the field (the tunnel flow of a clamped wing)
    for i, (st, u, _, _) in enumerate(calls):
        prev = calls[max(i - 1, 0)][0]  # with_gust(u, st) uses the state the step starts from
        # ... and the time the step ends: the field seen at X - t w0
        prev = dataclasses.replace(prev, position=prev.position - st.t * w0)
        w = no.station_winds(prev, u, gust)
        assert np.abs(w[sl] - u[sl]).max() <= tol, i
        assert np.array_equal(np.delete(w, np.r_[sl]), np.delete(u, np.r_[sl]))
        seen = max(seen, float(np.abs(u[sl]).max()))
    assert seen > 0.1 * gust.amplitude  # the gust was met
    n_gust = 0 if name.endswith("/uniform") else 3
    assert L.n_gust == n_gust
    if name.startswith("conventional"):  # the field is not uniform: the tail meets it after the wing
        met = np.array([np.abs(c[1][sl]).reshape(-1, 3).max(axis=1) > 0 for c in calls])
        first = np.argmax(met, axis=0)[met.any(axis=0)]
        assert met.any(axis=0).all() and first.max() - first.min() >= 5  # >= 0.05 s apart


def test_gust_profile(native):
    """The compiled DiscreteGust and one_minus_cosine_gust equal Python's at sample points,
    including the edges; a gust without length or direction is refused."""
    g = SIM.DiscreteGust(2.5, 8.0, front=3.0, direction=(1.0, -2.0, 2.0))
    X = np.column_stack([np.linspace(0.0, 13.0, 131), np.linspace(-1, 1, 131), np.zeros(131)])
    X[[10, 20, 30], 0] = [3.0, 7.0, 11.0]
    ng = native.NativeGust.of(g)
    assert np.abs(ng(X) - g(X)).max() <= 1e-14 * 2.5
    assert np.abs(ng(X)[20] - 2.5 * np.array([1, -2, 2]) / 3).max() <= 1e-14 * 2.5  # peak at mid-length
    try:
        w = SIM.one_minus_cosine_gust(1.5, 20.0, 25.0, start=0.4, direction=(0.0, 0.0, -1.0))
    except TypeError:  # a scalar profile (one wind component per input)
        profile = SIM.one_minus_cosine_gust(1.5, 20.0, 25.0, start=0.4)

        def w(t):
            return profile(t) * np.array([0.0, 0.0, -1.0])
    nu = native.NativeGust(1.5, 20.0, direction=(0.0, 0.0, -1.0), uniform=(25.0, 0.4))
    for t in np.r_[np.linspace(0.0, 1.5, 61), 0.4, 1.2]:
        assert np.abs(nu.at_time(t) - w(t)).max() <= 1e-14 * 1.5
    # placed by time: the front where the reference node gets at start_s at the given airspeed
    timed = native.NativeGust.timed(2.5, 8.0, airspeed=20.0, start_s=0.7, t_now=0.2, x_now=-1.0,
                                    direction=(1.0, -2.0, 2.0))
    field = SIM.DiscreteGust(2.5, 8.0, front=-1.0 + 20.0 * 0.5, direction=(1.0, -2.0, 2.0))
    assert np.abs(timed(X) - field(X)).max() <= 1e-14 * 2.5 and field(X).any()
    with pytest.raises(ValueError, match="airspeed must be positive"):
        native.NativeGust.timed(1.0, 5.0, airspeed=0.0, start_s=1.0)
    with pytest.raises(ValueError, match="length must be positive"):
        native.NativeGust(1.0, 0.0)
    with pytest.raises(ValueError, match="no length"):
        native.NativeGust(1.0, 5.0, direction=(0.0, 0.0, 0.0))
    with pytest.raises(TypeError):
        native.NativeGust.of(w)


@pytest.mark.parametrize("geometry", ["helix", "straight"])
@pytest.mark.parametrize("boundary_node", [1, 7])
@pytest.mark.parametrize("size", [0.0, 1e-9, 1e-5, 1.0, 30.0])
def test_random_states(native, geometry, boundary_node, size):
    """Arbitrary states of a twisted, curved member and of a straight one (no aerodynamics,
    tilted gravity), clamped at an end or in the middle (the walk runs both ways).  Elastic
    curvatures of about 0.01 ``size`` 1/m: on the straight member the zero and tiny states take
    the small-angle series of the element maps, larger ones the closed forms; random attitude
    (quaternion not normalised), rates and wind.  Outputs within 1e-12 of max(|value|, 1), shape
    within 1e-12 of its size."""
    from conftest import hale_section

    from flexbeam.model.aircraft import Aircraft, Arc, Boundary, Member, NodeRef, Polyline
    from flexbeam.timedomain.integrate import MarchState

    if geometry == "helix":
        geo = Arc(np.zeros(3), np.array([0.2, -1.0, 0.1]), 12.0, np.array([0.05, 0.02, 0.1]), 12)
    else:
        geo = Polyline(np.array([[0.0, 0.0, 0.0], [1.0, -12.0, 0.5]]), (12,), np.zeros(2))
    ac = Aircraft(geometry, (Member("m", geo, (hale_section(),), normal=np.array([0.0, 0.0, 1.0])),),
                  Boundary("clamped", NodeRef("m", boundary_node)), gravity=np.array([0.5, 0.3, -9.81]))
    s = fb.System(ac)
    assert s.layout.n_stations == 0
    no = native.NativeOutputs(s)
    py = python_evaluator(s)
    rng = np.random.default_rng(7 + boundary_node)
    S = np.abs(s.mesh.compliance).max()
    for _ in range(5):
        elastic = np.arange(s.layout.n_x) < 12 * s.mesh.n_elements
        x = size * rng.standard_normal(s.layout.n_x) * np.where(elastic, 1e-2 / S, 1.0)
        st = MarchState(t=0.0, x=x, xdot=rng.standard_normal(s.layout.n_x), x_prev=None, dt_prev=0.0,
                        u=s.default_inputs(), position=rng.standard_normal(3) * 10,
                        quaternion=rng.standard_normal(4) * 1.3)
        u = st.u.copy()
        u[s.layout.u_wind] = rng.standard_normal(3) * 5
        ref = python_signals(s, py(st, u, None))
        y = no.evaluate(st, u)
        for k, v in ref.items():
            assert abs(y[k] - v) <= 1e-12 * max(abs(v), 1.0), (k, y[k], v)
        sh = recover_shape(s, x)
        pos, frame, es, ee = no.shape(x)
        assert np.abs(pos - sh.node_pos).max() <= 1e-12 * max(1.0, float(np.abs(sh.node_pos).max()))
        assert max(np.abs(a - b).max() for a, b in ((frame, sh.node_frame), (es, sh.elem_start),
                                                    (ee, sh.elem_end))) <= 1e-12
    assert no.set_stations(x).shape == (0, 3)


# ------------------------------------------------------------------ sanitizer test program
def _case_file(path, h, calls, gust, no, altitude):
    s, L = h.system, h.system.layout
    names, ref, tol = _tolerances(s, calls, altitude)
    x0 = calls[0][0].x
    no.set_stations(x0)
    winds = np.array([no.station_winds(st, u, gust)[L.u_station_wind] for st, u, _, _ in calls])
    # the expected winds are Python's (with_gust's formula at each recorded state)
    stations = SIM._station_positions(s, x0)
    py = []
    for st, *_ in calls:
        Q = quat_to_matrix(st.quaternion) @ s.mesh.node_frame[s.root].T
        py.append(np.asarray(gust(st.position + stations @ Q.T)).ravel())
    py = np.array(py)
    assert np.abs(winds - py).max() <= 1e-14 * max(1.0, gust.amplitude)
    arrays = {
        "case.n": np.int32(len(calls)),
        "case.x": np.array([c[0].x for c in calls]), "case.xdot": np.array([c[0].xdot for c in calls]),
        "case.position": np.array([c[0].position for c in calls]),
        "case.quaternion": np.array([c[0].quaternion for c in calls]),
        "case.u": np.array([c[1] for c in calls]),
        # (the field each call saw: simulate carries it with the start's wind, the tunnel flow)
        "case.gust_at_ref": np.array([c[2](c[0].position[None, :])[0] for c in calls]),
        "case.y": np.array([[r[n] for n in names] for r in ref]), "case.tol": tol,
        "case.x0": x0, "case.altitude": np.float64(altitude),
        "case.gust": np.r_[gust.amplitude, gust.length, gust.front, gust.direction],
        "case.wind": py, "case.wind_tol": np.array([1e-14 * max(1.0, gust.amplitude)]),
    }
    datafile.write(path, arrays)


@pytest.mark.parametrize("name", AIRCRAFT)
def test_c_program_under_sanitizers(native, name, tmp_path):
    """A C99 program (-Wall -Wextra -Werror, AddressSanitizer + UBSan) initialises, evaluates
    every recorded state, compares with Python's outputs and station winds, and frees, three
    times; then a model missing an array is refused with a message and no leak."""
    from flexbeam.engine.output_data import output_arrays

    cc = build.compiler()
    h, calls, gust = case(name)
    s = h.system
    arrays = output_arrays(s, initial_altitude_m=0.0)
    datafile.write(tmp_path / "model.fbm", arrays)
    datafile.write(tmp_path / "broken.fbm", {k: v for k, v in arrays.items() if k != "out.T"})
    _case_file(tmp_path / "case.fbm", h, calls, gust, native.NativeOutputs(s), 250.0)
    exe = tmp_path / "outputs_check"
    srcs = [build.ENGINE_DIR / f for f in ("data.c", "outputs.c", "gust.c")]
    cmd = [*cc.split(), "-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-fsanitize=address,undefined",
           "-fno-sanitize-recover=undefined", f"-I{build.ENGINE_DIR}", str(HERE / "outputs_check.c"),
           *map(str, srcs), "-o", str(exe), "-lm"]
    comp = subprocess.run(cmd, capture_output=True, text=True)
    if comp.returncode != 0 and "sanitize" in comp.stderr:
        pytest.skip(f"the compiler has no sanitizer runtime: {comp.stderr[-300:]}")
    assert comp.returncode == 0, comp.stderr
    run = subprocess.run([str(exe), str(tmp_path / "model.fbm"), str(tmp_path / "case.fbm"), "3",
                          str(tmp_path / "broken.fbm")], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "0 mismatches" in run.stdout and "model data has no array 'out.T'" in run.stdout
