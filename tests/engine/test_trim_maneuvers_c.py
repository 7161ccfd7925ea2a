"""The compiled trim in maneuvers (fmu_src/engine/trim.c, fb_engine_trim_maneuver) equals
flexbeam.analysis.trim.trim: a coordinated turn, a turn at zero sideslip, the instant of a
pull-up, straight sideslip (the conventional aircraft, the FMU's three inertial axes), and a
turn held by its rate (one lateral axis: the flying wing with differential thrust only).

Oracle: flexbeam.analysis.trim.trim of the same maneuver restarted from the same wings-level
trim (``initial=``): the C solver takes its problem over unknown for unknown (the border of
_TrimProblem, the same scales and Newton rules), so they agree to the solver's tolerance:
angles, thrust and controls within 1e-8 (relative, or absolute in rad near zero), every
unknown within 1e-7 of its scale (System.scales), the attitude's quaternion within 1e-9.  What
the aircraft cannot trim is refused with the reason; the engine is left unchanged.
"""
from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

import flexbeam as fb
from flexbeam.model.config import parse_aircraft
from flexbeam.engine.system import System

EX = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def conventional():
    system = System(fb.load_aircraft(EX / "conventional.toml"), inertial_axes=True)
    return system, fb.trim(system)


def _check(native, system, tr, args, engine_args, U=None):
    from flexbeam.timedomain.integrate import matrix_to_quat

    U = tr.airspeed_m_s if U is None else U
    eng = native.NativeEngine(system, tr.x, tr.u, trim=tr, attitude=tr.attitude())
    rep = eng.trim(U, tr.density_kg_m3, 0.0, **engine_args)
    ref = fb.trim(system, airspeed=U, initial=tr, **args)
    close = dict(rel=1e-8, abs=1e-10)
    assert rep["angle_of_attack_rad"] == pytest.approx(ref.angle_of_attack_rad, **close)
    assert rep["pitch_angle_rad"] == pytest.approx(ref.pitch_angle_rad, **close)
    assert rep["thrust_N"] == pytest.approx(ref.thrust_N, **close)
    assert rep["bank_angle_rad"] == pytest.approx(ref.bank_angle_rad, **close)
    assert rep["roll_angle_rad"] == pytest.approx(ref.roll_angle_rad, **close)
    assert rep["sideslip_rad"] == pytest.approx(ref.sideslip_rad, **close)
    assert rep["load_factor"] == pytest.approx(ref.load_factor, **close)
    assert rep["turn_rate_rad_s"] == pytest.approx(ref.turn_rate_rad_s, **close)
    assert [rep["p_rad_s"], rep["q_rad_s"], rep["r_rad_s"]] == pytest.approx(list(ref.body_rates_rad_s), **close)
    for k, name in (("pitch", "control_rad"), ("roll", "roll_axis"), ("yaw", "yaw_axis")):
        assert rep[name] == pytest.approx(ref.trim_axes.get(k, 0.0), **close), k
    assert rep["residual_norm"] < 1e-9
    x_scale, _ = system.scales(ref.u, airspeed=U)
    st = eng.march_state()
    assert np.max(np.abs(st.x - ref.x) / x_scale) < 1e-7
    assert np.max(np.abs(st.u - ref.u) / np.maximum(1.0, np.abs(ref.u))) < 1e-9
    assert np.allclose(st.quaternion, matrix_to_quat(ref.attitude()), rtol=0, atol=1e-9)
    return eng, ref


@pytest.mark.parametrize("args, engine_args", [
    ({"bank_angle": 0.1}, {"bank_angle_rad": 0.1}),
    ({"bank_angle": -0.2, "sideslip": 0.0}, {"bank_angle_rad": -0.2, "turn_at_sideslip": True}),
    ({"load_factor": 1.3, "bank_angle": 0.0}, {"load_factor": 1.3}),
    ({"load_factor": 0.6, "bank_angle": 0.0}, {"load_factor": 0.6}),
    ({"sideslip": 0.04}, {"sideslip_rad": 0.04}),
], ids=["coordinated turn", "zero-sideslip left turn", "pull-up", "push-over", "sideslip"])
def test_maneuver_trims_equal_python(native, conventional, args, engine_args):
    system, tr = conventional
    eng, ref = _check(native, system, tr, args, engine_args)
    assert np.abs(ref.lateral_residual).max() < 1e-8
    # the named inputs start at the new trim (the lateral controls too)
    for c in ("elevator", "aileron", "rudder"):
        assert eng.get_input(f"{c}_rad") == pytest.approx(ref.controls_rad[c], rel=1e-8, abs=1e-12)


def test_a_turn_at_another_airspeed_equals_python(native, conventional):
    """Airspeed and bank together (26 m/s, 0.15 rad): the march carries both from the start."""
    system, tr = conventional
    _check(native, system, tr, {"bank_angle": 0.15}, {"bank_angle_rad": 0.15}, U=26.0)


def test_a_turn_held_by_its_rate_equals_python(native):
    """The flying wing with differential thrust alone (no roll axis): its turn is held at the
    rate of the given bank, the bank and the sideslip solved (flexbeam.analysis.trim)."""
    d = tomllib.loads((EX / "flying_wing_elevons.toml").read_text())
    d["flight"]["trim_controls"] = {"pitch": d["flight"]["trim_controls"]["pitch"], "yaw": "differential_thrust"}
    system = System(parse_aircraft(d), inertial_axes=True)
    tr = fb.trim(system)
    eng, ref = _check(native, system, tr, {"bank_angle": 0.03}, {"bank_angle_rad": 0.03})
    assert ref.turn_rate_rad_s == pytest.approx(9.80665 * np.tan(0.03) / tr.airspeed_m_s, rel=1e-12)
    assert ref.bank_angle_rad != pytest.approx(0.03, rel=1e-6)  # solved


def test_what_cannot_be_trimmed_is_refused(native, conventional):
    """A turn of the flying wing without lateral axes, a bank with a load factor, a sideslip in a
    pull-up: FB_ERR_INPUT with the reason; a turn beyond the aileron's authority: FB_ERR_NEWTON
    naming a control beyond its limits; the engine unchanged."""
    system = System(fb.load_aircraft(EX / "flying_wing.toml"), inertial_axes=True)
    tr = fb.trim(system)
    eng = native.NativeEngine(system, tr.x, tr.u, trim=tr, attitude=tr.attitude())
    with pytest.raises(native.EngineError, match="no roll or yaw trim control: it cannot trim a turn") as exc:
        eng.trim(tr.airspeed_m_s, tr.density_kg_m3, 0.0, bank_angle_rad=0.1)
    assert exc.value.code == 1
    rep = eng.trim(tr.airspeed_m_s, tr.density_kg_m3, 0.0, load_factor=1.2)  # a pull-up needs pitch only
    assert rep["load_factor"] == pytest.approx(1.2, rel=1e-12)
    system, tr = conventional
    eng = native.NativeEngine(system, tr.x, tr.u, trim=tr, attitude=tr.attitude())
    x0 = eng.x
    for kw, what in (({"bank_angle_rad": 0.1, "load_factor": 1.2}, "both given"),
                     ({"load_factor": 1.5, "sideslip_rad": 0.02}, "a pull-up is symmetric")):
        with pytest.raises(native.EngineError, match=what):
            eng.trim(tr.airspeed_m_s, tr.density_kg_m3, 0.0, **kw)
    with pytest.raises(native.EngineError, match=r"trim needs \w+ = .* outside its limits .* in a turn"):
        eng.trim(tr.airspeed_m_s, tr.density_kg_m3, 0.0, bank_angle_rad=0.35)
    assert np.array_equal(eng.x, x0)
    # +-80 deg is the FMU's declared range of trim_bank_angle_rad: its end is tried, not refused
    lim = np.radians(80.0)
    with pytest.raises(native.EngineError, match=r"within \+-80 deg"):
        eng.trim(tr.airspeed_m_s, tr.density_kg_m3, 0.0, bank_angle_rad=np.nextafter(lim, 2.0))
    try:
        eng.trim(tr.airspeed_m_s, tr.density_kg_m3, 0.0, bank_angle_rad=lim)
    except native.EngineError as err:
        assert "within +-80 deg" not in str(err)


@pytest.mark.slow  # (a sanitizer build of the engine: 40 s)
def test_maneuver_trims_under_sanitizers(native, conventional, tmp_path):
    """tests/engine/trim_check.c, compiled with every engine source under -Wall -Wextra -Werror,
    AddressSanitizer and UBSan, trims the conventional aircraft's model data through its cases
    (a coordinated turn, a zero-sideslip turn, a pull-up, a sideslip, a turn at another airspeed
    and two it must refuse) and steps after each: the reports equal the optimised library's
    (1e-9), a refused trim leaves the start alone, no memory error, leak or undefined behaviour."""
    import subprocess

    from flexbeam.engine import build, datafile
    from flexbeam.engine.data import engine_arrays
    from flexbeam.engine.trim_data import trim_arrays

    cc = build.compiler()
    here = Path(__file__).resolve().parent
    exe = tmp_path / "trim_check"
    flags = ("-std=c99", "-O1", "-g", "-fno-omit-frame-pointer", "-Wall", "-Wextra", "-Werror",
             "-fsanitize=address,undefined", "-fno-sanitize-recover=all")
    proc = subprocess.run([*cc.split(), *flags, f"-I{build.ENGINE_DIR}", f"-I{build.INCLUDE_DIR}", str(here / "trim_check.c"),
                           *map(str, build.sources()), "-o", str(exe), "-lm"], capture_output=True, text=True)
    if proc.returncode != 0 and "san" in proc.stderr and ("cannot find" in proc.stderr or "unrecognized" in proc.stderr):
        pytest.skip(f"no sanitizer runtime for this compiler: {proc.stderr[-300:]}")
    assert proc.returncode == 0, proc.stderr
    system, tr = conventional
    U, rho = tr.airspeed_m_s, tr.density_kg_m3
    cases = [(U, rho, 0.0, 0.1, 1.0, 0.0, 0.0, 1), (U, rho, 0.0, 0.2, 1.0, 0.0, 1.0, 1),
             (U, rho, 0.0, 0.0, 1.4, 0.0, 0.0, 1), (U, rho, 0.0, 0.0, 1.0, 0.03, 0.0, 1),
             (24.0, rho, 0.02, 0.12, 1.0, 0.0, 0.0, 1), (U, rho, 0.0, 0.1, 1.2, 0.0, 0.0, 0),
             (U, rho, 0.0, 0.35, 1.0, 0.0, 0.0, 0)]
    reports = []
    for c in cases:
        eng = native.NativeEngine(system, tr.x, tr.u, trim=tr, attitude=tr.attitude())
        if c[7]:
            rep = eng.trim(*c[:3], bank_angle_rad=c[3], load_factor=c[4], sideslip_rad=c[5],
                           turn_at_sideslip=bool(c[6]))
            reports.append([rep[k] for k in eng.TRIM_REPORT])
        else:
            reports.append([0.0] * len(eng.TRIM_REPORT))
    model = tmp_path / "model.fbm"
    datafile.write(model, {**engine_arrays(system, tr.x, tr.u, attitude=tr.attitude()), **trim_arrays(system, tr)})
    datafile.write(tmp_path / "expected.fbm", {"cases": np.array(cases, float), "reports": np.array(reports),
                                               "tol": np.float64(1e-9)})
    run = subprocess.run([str(exe), str(model), str(tmp_path / "expected.fbm")], capture_output=True, text=True,
                         timeout=900)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "trim_check: 0 failures" in run.stdout
