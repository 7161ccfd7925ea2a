"""The FMU trims maneuvers at initialisation (issue 25 item 4): trim_bank_angle_rad,
trim_load_factor, trim_sideslip_rad and trim_turn_at_sideslip are fixed parameters solved in C
(trim.c) like the wings-level trim.

Oracle: flexbeam.analysis.trim.trim of the same maneuver restarted from the build-time trim, then
flexbeam.simulate on the native engine from it: the C trim equals the Python one to round-off
(tests/engine/test_trim_maneuvers_c.py), so the calculated parameters match to 1e-8 and the run
to 1e-9 of each output's peak.  A maneuver beyond the aircraft's capability, or one its trim axes
cannot trim, is fmi2Error / fmi3Error at exitInitializationMode with the reason logged.
"""
from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")

from fmpy import read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402

import flexbeam  # noqa: E402
from flexbeam.fmu.fmu_slave import FMUSlave  # noqa: E402
from flexbeam.engine.system import System  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fmi3_slave import FMU3Instance  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
ERROR = 3
NAMES = ["roll_rad", "yaw_rad", "r_rad_s", "beta_rad", "load_factor", "tip_dz_wing_m", "root_M2_wing_Nm"]


@pytest.fixture(scope="module")
def conventional():
    system = System(flexbeam.load_aircraft(ROOT / "examples" / "conventional.toml"), inertial_axes=True)
    return system, flexbeam.trim(system)


def _open(built, version, name="conventional"):
    d = built.unzipped(name, version)
    return FMUSlave(d, "t") if version == 2 else FMU3Instance(d, "t")


def _logged(s, status, pattern):
    return any(st == status and re.search(pattern, m) for st, m in s.log)


@pytest.mark.parametrize("version", [2, pytest.param(3, marks=pytest.mark.slow)])
@pytest.mark.parametrize("params, args", [
    ({"trim_bank_angle_rad": 0.1}, {"bank_angle": 0.1}),
    ({"trim_bank_angle_rad": -0.15, "trim_turn_at_sideslip": 1.0}, {"bank_angle": -0.15, "sideslip": 0.0}),
    ({"trim_load_factor": 1.3}, {"load_factor": 1.3, "bank_angle": 0.0}),
    ({"trim_sideslip_rad": 0.03}, {"sideslip": 0.03}),
], ids=["turn", "zero-sideslip turn", "pull-up", "sideslip"])
def test_maneuver_parameters_trim_at_initialisation(built, version, conventional, params, args):
    """The maneuver's calculated parameters and start inputs are Python's (1e-8); 0.3 s from it
    (0.2 s for the pull-up, which is an instant) equal simulate from Python's trim (1e-9)."""
    system, tr0 = conventional
    tr = flexbeam.trim(system, initial=tr0, **args)
    s = _open(built, version)
    try:
        s.initialize(params)
        close = dict(rel=1e-8, abs=1e-10)
        assert s.value("trim_alpha_rad") == pytest.approx(tr.angle_of_attack_rad, **close)
        assert s.value("trim_roll_rad") == pytest.approx(tr.roll_angle_rad, **close)
        assert s.value("trim_bank_rad") == pytest.approx(tr.bank_angle_rad, **close)
        assert s.value("trim_beta_rad") == pytest.approx(tr.sideslip_rad, **close)
        assert s.value("trim_normal_load_factor") == pytest.approx(tr.load_factor, **close)
        assert s.value("trim_turn_rate_rad_s") == pytest.approx(tr.turn_rate_rad_s, **close)
        assert [s.value(f"trim_{k}_rad_s") for k in "pqr"] == pytest.approx(list(tr.body_rates_rad_s), **close)
        for c in ("elevator", "aileron", "rudder"):
            assert s.value(f"{c}_rad") == pytest.approx(tr.controls_rad[c], **close)
            assert s.value(f"trim_{c}_rad") == pytest.approx(tr.controls_rad[c], **close)
        t_end = 0.2 if "load_factor" in args else 0.3
        got, h = [s.get(NAMES)], 0.01
        for _ in range(int(round(t_end / h))):
            s.step(h)
            got.append(s.get(NAMES))
    finally:
        s.close()
    ref = flexbeam.simulate(system, tr, t_end=t_end, dt=h, engine="native").outputs
    got = np.array(got)
    for j, name in enumerate(NAMES):
        r = np.asarray(ref[name])
        np.testing.assert_allclose(got[:, j], r, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(r).max()), err_msg=name)


@pytest.mark.parametrize("version", [2, pytest.param(3, marks=pytest.mark.slow)])
def test_maneuvers_beyond_the_aircraft_are_errors_with_the_reason(built, version):
    """A 20 deg turn needs more aileron than the conventional aircraft has; bank and load factor
    together over-determine the trim: fmi2Error / fmi3Error with the reason.  The flying wing's
    FMU has trim_load_factor (a pull-up needs pitch only) and no bank or sideslip parameter."""
    for params, pattern in (({"trim_bank_angle_rad": 0.35}, r"trim_bank_angle_rad = 0.35, .* failed: trim needs \w+ = "
                                                            r".* outside its limits .* in a turn"),
                            ({"trim_bank_angle_rad": 0.1, "trim_load_factor": 1.2}, r"both given")):
        s = _open(built, version)
        try:
            with pytest.raises(FMICallException) as err:
                s.initialize(params)
            assert err.value.status == ERROR
            assert _logged(s, ERROR, pattern), s.log
        finally:
            s.close()
    md = read_model_description(str(built.unzipped("flying_wing", version)))
    names = {v.name for v in md.modelVariables}
    assert "trim_load_factor" in names and "trim_bank_angle_rad" not in names and "trim_sideslip_rad" not in names
    s = _open(built, version, "flying_wing")
    try:
        s.initialize({"trim_load_factor": 1.2})
        assert s.value("trim_normal_load_factor") == pytest.approx(1.2, rel=1e-12)
        assert s.value("trim_q_rad_s") == pytest.approx(9.80665 * 0.2 / 20.0, rel=1e-9)
    finally:
        s.close()


def test_linear_model_of_the_fmu_about_a_turn(built, conventional):
    """flexbeam.linearize_fmu with the maneuver as a parameter (trim_bank_angle_rad = 0.1): the
    FMU trims the turn at initialisation and the operating point is Python's trim (1e-8); the
    identified aileron step response (ERA on the FMU's own responses, flexbeam.linear.fmu_linear)
    equals that of flexbeam.linearize about the same turn over 6 s: roll angle and sideslip within
    0.5 % of their peaks (measured 0.11 % and 0.017 %: the FMU's BDF2 at 0.01 s against the
    continuous model), the yaw rate within 5 % (measured 3.8 % at 0.5 s: the reference node's
    rate carries the wing's chordwise vibration, which the FMU's step damps, as in
    test_linear_model_about_a_turn_matches_nonlinear_responses)."""
    pytest.importorskip("control")
    from flexbeam.linear.fmu_linear import linearize_fmu

    system, tr0 = conventional
    tr = flexbeam.trim(system, initial=tr0, bank_angle=0.1)
    names = ["roll_rad", "beta_rad", "r_rad_s"]
    fmu = linearize_fmu(built.fmu("conventional", 2), ["aileron_rad"], names, duration_s=6.0,
                        parameters={"trim_bank_angle_rad": 0.1})
    op = fmu.operating_point
    assert op["aileron_rad"] == pytest.approx(tr.controls_rad["aileron"], abs=1e-10)
    assert op["roll_rad"] == pytest.approx(tr.roll_angle_rad, abs=1e-8)
    assert op["beta_rad"] == pytest.approx(tr.sideslip_rad, abs=1e-8)
    assert op["r_rad_s"] == pytest.approx(tr.body_rates_rad_s[2], abs=1e-8)
    T = np.arange(121) * fmu.step_s
    got = np.squeeze(fmu.step_response(T, input="aileron_rad").outputs)
    lin = flexbeam.linearize(system, tr, inputs=["aileron_rad"], outputs=names).response(T, {"aileron_rad": 1.0})
    for i, k in enumerate(names):
        peak = np.max(np.abs(lin[k]))
        assert peak > 0
        tol = 0.05 if k == "r_rad_s" else 0.005
        assert np.max(np.abs(got[i] - lin[k])) < tol * peak, (k, np.max(np.abs(got[i] - lin[k])) / peak)
