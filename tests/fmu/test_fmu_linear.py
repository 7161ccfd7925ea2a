"""Linear models identified from the flying-wing FMU alone (flexbeam.linear.fmu_linear: ERA on its
step responses), checked against flexbeam's own stability roots and nonlinear time marching.

One FMU per session (``session_fmu``), one identification per module (flap and thrust to five
outputs, about 15-20 s); the error tests stop before or at the first step.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fmpy")
control = pytest.importorskip("control")

import flexbeam  # noqa: E402
from flexbeam.linear.fmu_linear import (FMULinearizationError, FMULinearModel, FMUVariableError,  # noqa: E402
                                        linearize_fmu)
from flexbeam.engine.system import System  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
FLYING_WING = ROOT / "examples" / "flying_wing.toml"
INPUTS = ["flap_rad", "thrust_motor_N"]
OUTPUTS = ["pitch_rad", "q_rad_s", "airspeed_m_s", "alpha_rad", "tip_dz_wing_m"]
FLAP_STEP = np.radians(0.1)


@pytest.fixture(scope="module")
def reference():
    """What the FMU starts from (the trim flexbeam/fmu/build.py computes at build time): the 3-axis system
    (``inertial_axes=True``) trimmed at the file's flight condition; its stability roots."""
    tr = flexbeam.trim(System(flexbeam.load_aircraft(FLYING_WING), inertial_axes=True))
    return tr, flexbeam.stability(tr.system, tr)


@pytest.fixture(scope="module")
def model(session_fmu):
    return linearize_fmu(session_fmu, INPUTS, OUTPUTS)


@pytest.fixture(scope="module")
def internal_step(session_fmu):
    from fmpy import read_model_description

    md = read_model_description(str(session_fmu))
    return float(next(v.start for v in md.modelVariables if v.name == "internal_step_s"))


def _bdf2(lam: complex, h: float) -> complex:
    """The continuous pole that BDF2 with step h turns ``lam`` into: log of the principal root
    of (3/2 - h lam) z^2 - 2 z + 1/2 = 0, over h (Hairer & Wanner, Solving ODEs II, sec. V.1)."""
    roots = np.roots([1.5 - h * lam, -2.0, 0.5])
    return complex(np.log(roots[np.argmax(np.abs(roots))]) / h)


def _errors(identified, lam):
    """Relative errors of the natural frequency and of the damping ratio."""
    zeta = lambda s: -s.real / abs(s)  # noqa: E731
    return abs(identified) / abs(lam) - 1.0, zeta(identified) / zeta(lam) - 1.0


def test_identified_poles_are_the_phugoid_and_short_period(model, reference, internal_step):
    """The least damped longitudinal roots of :func:`flexbeam.stability` (phugoid, short period)
    are among the identified poles log(z)/dt.

    Against the continuous roots the agreement is limited by the FMU's own time discretisation
    (BDF2 with ``internal_step_s`` = 0.01 s: the identified model is the FMU's, not the ODE's):
    measured |dw/w| = 1.2e-5 and |dzeta/zeta| < 6e-5 for the phugoid, 1.3e-4 and 3.8e-4 for the
    short period; tolerances 5e-5, 2e-4 and 5e-4, 1.5e-3.  Mapped through BDF2's characteristic
    polynomial first (Hairer & Wanner, Solving ODEs II, sec. V.1), the frequencies agree to
    5e-7 (phugoid) and 1.5e-5 (short period), the damping ratios to 3.5e-5 and 2.1e-5 (an
    absolute 8e-7 on the phugoid's 0.024): ERA (Juang & Pappa 1985, J. Guidance
    8(5):620-627) recovers the FMU's dynamics to about the noise of its Newton solver.
    Tolerances there: 5e-6, 2e-4 (phugoid) and 1e-4, 1e-4 (short period).
    """
    _, st = reference
    poles = model.poles_continuous
    # tolerances (frequency, damping ratio) against the continuous roots, then against BDF2's
    cases = {"phugoid": ((5e-5, 2e-4), (5e-6, 2e-4)), "short period": ((5e-4, 1.5e-3), (1e-4, 1e-4))}
    for label, ((tol_w, tol_z), (tol_w2, tol_z2)) in cases.items():
        (mode,) = st.find(label)
        lam = mode.eigenvalue
        got = poles[np.argmin(np.abs(poles - lam))]
        dw, dz = _errors(got, lam)
        assert abs(dw) < tol_w and abs(dz) < tol_z, (label, lam, got, dw, dz)
        ref = _bdf2(lam, internal_step)
        dw, dz = _errors(got, ref)
        assert abs(dw) < tol_w2 and abs(dz) < tol_z2, (label, ref, got, dw, dz)
    # the operating point is the trim; the FMU stayed there
    tr, _ = reference
    assert model.operating_point["flap_rad"] == pytest.approx(tr.controls_rad["flap"], abs=1e-12)
    assert model.operating_point["thrust_motor_N"] == pytest.approx(tr.thrust_N, rel=1e-9)
    assert model.operating_point["airspeed_m_s"] == pytest.approx(20.0, abs=1e-6)
    assert max(model.drift.values()) < 1e-6
    assert model.markov.shape == (1201, 5, 2) and model.discrete.dt == pytest.approx(0.05)
    assert model.inputs == INPUTS and model.outputs == OUTPUTS


def test_flap_step_response_matches_simulate(model, reference):
    """The discrete model's response to a 0.1 deg flap step over 10 s against the nonlinear
    march :func:`flexbeam.simulate` (same trim, the same signal names, units and axes).

    Against the odd part (y(+0.1 deg) - y(-0.1 deg)) / 2 the agreement is within 2 % of the
    peak response (measured 0.03 % pitch, 0.04 % airspeed, 0.4 % alpha: the alpha error is the
    first sample, where D carries modes faster than one step).  Against y(+0.1 deg) alone no
    linear model does better than the aircraft's quadratic nonlinearity at that amplitude: the
    one-sided responses at 0.1 deg and 0.001 deg differ by 2.5 % (pitch), 1.9 % (airspeed),
    0.75 % (alpha) of the peak, hence 3 % there.
    """
    tr, _ = reference
    flap0 = tr.controls_rad["flap"]

    def sim(d):
        o = flexbeam.simulate(tr.system, tr, t_end=10.0, dt=0.01, inputs={"flap_rad": flap0 + d}).outputs
        return {k: o[k] for k in ("pitch_rad", "airspeed_m_s", "alpha_rad")}

    plus, minus = sim(FLAP_STEP), sim(-FLAP_STEP)
    T = np.arange(201) * model.step_s
    r = model.step_response(T, input="flap_rad")
    np.testing.assert_allclose(r.time, T)
    y = np.squeeze(r.outputs) * FLAP_STEP
    for name in plus:
        i = OUTPUTS.index(name)
        odd = ((plus[name] - minus[name]) / 2)[::5]
        one = (plus[name] - plus[name][0])[::5]
        peak = np.max(np.abs(odd))
        assert peak > 0
        assert np.max(np.abs(y[i] - odd)) < 0.02 * peak, name
        assert np.max(np.abs(y[i] - one)) < 0.03 * np.max(np.abs(one)), name


def test_continuous_model_samples_back_to_the_discrete_one(model):
    """to_continuous inverts zero-order-hold sampling: sampled again (control.sample_system,
    'zoh') it gives the discrete matrices, and its poles are poles_continuous."""
    c = model.to_continuous()
    assert c.dt == 0 and list(c.input_labels) == INPUTS and list(c.output_labels) == OUTPUTS
    back = control.sample_system(c, model.step_s, "zoh")
    scale = max(1.0, np.max(np.abs(model.discrete.A)))
    np.testing.assert_allclose(back.A, model.discrete.A, atol=1e-9 * scale)
    np.testing.assert_allclose(back.B, model.discrete.B, atol=1e-9 * np.max(np.abs(model.discrete.B)))
    np.testing.assert_allclose(np.sort_complex(c.poles()), np.sort_complex(model.poles_continuous), atol=1e-8)


def test_step_and_pulse_excitations_and_one_sided_differences_agree(session_fmu):
    """The Markov parameters of alpha (no attitude offset at input jumps) from pulses, from
    differenced steps and from one-sided differences agree (short runs: 5 s)."""
    kw = dict(step_s=0.05, duration_s=5.0)
    step = linearize_fmu(session_fmu, "flap_rad", "alpha_rad", **kw)
    pulse = linearize_fmu(session_fmu, "flap_rad", "alpha_rad", excitation="pulse", **kw)
    one = linearize_fmu(session_fmu, "flap_rad", "alpha_rad", central=False, **kw)
    peak = np.max(np.abs(step.markov))
    assert step.markov[0, 0, 0] == 0.0 and pulse.markov[0, 0, 0] == 0.0
    np.testing.assert_allclose(pulse.markov, step.markov, atol=1e-2 * peak)
    np.testing.assert_allclose(one.markov, step.markov, atol=1e-3 * peak)
    assert pulse.amplitudes == {"flap_rad": 1e-3} and step.amplitudes == {"flap_rad": 1e-4}


def test_unknown_names_are_refused_with_the_valid_ones(session_fmu):
    with pytest.raises(FMUVariableError, match="'flap' is not an input.*valid names: flap_rad, thrust_motor_N"):
        linearize_fmu(session_fmu, ["flap"], ["pitch_rad"])
    with pytest.raises(FMUVariableError, match="'pitch_deg' is not an output.*pitch_rad") as err:
        linearize_fmu(session_fmu, ["flap_rad"], ["pitch_deg"])
    assert err.value.name == "pitch_deg" and "alpha_rad" in err.value.valid
    assert isinstance(err.value, ValueError)
    with pytest.raises(FMUVariableError, match="'airspeed' is not a parameter.*trim_airspeed_m_s"):
        linearize_fmu(session_fmu, ["flap_rad"], ["pitch_rad"], parameters={"airspeed": 25.0})
    with pytest.raises(FMUVariableError, match="amplitude is given for 'thrust_motor_N'"):
        linearize_fmu(session_fmu, ["flap_rad"], ["pitch_rad"], amplitudes={"thrust_motor_N": 1.0})


@pytest.mark.parametrize("kw, what", [({"step_s": 0.0}, "step_s must be a positive"),
                                      ({"step_s": -0.05}, "step_s must be a positive"),
                                      ({"duration_s": 0.1}, "only 2 steps"),
                                      ({"amplitudes": {"flap_rad": 0.0}}, "amplitude of 'flap_rad'"),
                                      ({"excitation": "chirp"}, "excitation"),
                                      ({"parameters": {"input_interpolation": True}}, "not a parameter")])
def test_bad_arguments_are_refused(session_fmu, kw, what):
    with pytest.raises(ValueError, match=what):
        linearize_fmu(session_fmu, ["flap_rad"], ["pitch_rad"], **kw)


def test_a_discarded_step_says_which_run_and_when(session_fmu, capsys):
    """A flap pulse beyond the file's limits (+-0.5 rad): the FMU returns fmi2Discard at the
    first step of that run."""
    with pytest.raises(FMULinearizationError, match=r"discard from doStep in run 'flap_rad \+1' at t = 0 s.*outside"
                       ) as err:
        linearize_fmu(session_fmu, ["flap_rad"], ["pitch_rad"], amplitudes={"flap_rad": 1.0}, duration_s=0.5,
                      progress=True)
    assert err.value.run == "flap_rad +1" and err.value.time_s == 0.0 and err.value.status == 2
    err_text = capsys.readouterr().err
    assert "linearize_fmu: initialised" in err_text and "run 1/3 (unperturbed)" in err_text


def test_no_continuous_model_for_a_negative_real_pole():
    sys_d = control.StateSpace([[-0.5]], [[1.0]], [[1.0]], [[0.0]], 0.1, inputs=["u"], outputs=["y"], name="neg")
    m = FMULinearModel(discrete=sys_d, markov=np.zeros((3, 1, 1)), hankel_singular_values=np.ones(1),
                       operating_point={}, step_s=0.1)
    assert m.poles_continuous[0].imag == pytest.approx(np.pi / 0.1)
    with pytest.raises(FMULinearizationError, match="-0.5 <= 0.*smaller order"):
        m.to_continuous()


def test_fmu_model_matches_the_analytic_linearisation(model, reference):
    """The model identified from the FMU alone against the analytic one
    (``flexbeam.linearize`` of the same 3-axis trim, ZOH-sampled at the same step): step
    responses to the flap and to the thrust over 20 s agree within 1 % of each response's peak
    for pitch, airspeed, angle of attack and tip deflection (measured 0.01-0.8 %: the FMU's
    BDF2 steps of 0.01 s and the identification noise).  The pitch rate is compared at 10 %
    (measured 3 % and 8.6 % in the first 0.4 s): it carries elastic content above 100 rad/s
    that the FMU's 0.01 s steps do not resolve (the analytic model keeps roots to 1e4 rad/s;
    a nonlinear march at 0.5 ms steps agrees with it to 0.3 %, measured while writing it)."""
    tr, _ = reference
    lm = flexbeam.linearize(tr.system, tr, inputs=INPUTS, outputs=OUTPUTS)
    Gz = control.c2d(lm.to_statespace(), model.step_s, method="zoh")
    assert list(Gz.input_labels) == model.inputs and list(Gz.output_labels) == model.outputs
    T = np.arange(0, int(round(20.0 / model.step_s)) + 1) * model.step_s
    fmu_step = control.step_response(model.discrete, T)
    ana_step = control.step_response(Gz, T)
    for j in range(len(INPUTS)):
        for i, name in enumerate(OUTPUTS):
            a, f = ana_step.outputs[i, j], fmu_step.outputs[i, j]
            peak = np.max(np.abs(a))
            tol = 0.10 if name == "q_rad_s" else 0.01
            assert np.max(np.abs(f - a)) <= tol * peak, (INPUTS[j], name, np.max(np.abs(f - a)) / peak)


def test_repr_is_a_short_summary(model):
    """A notebook cell showing the model prints a few lines (23 kB of arrays before): the order,
    the signals, the fit and the slowest poles; the arrays stay in the attributes."""
    text = repr(model)
    assert len(text) < 1000 and "array(" not in text and "[[" not in text, text
    assert text == str(model) and text.startswith(f"FMULinearModel: {model.order} states")
    assert all(name in text for name in INPUTS + OUTPUTS)
    slow = model.poles_continuous[model.poles_continuous.imag >= 0][0]
    assert f"{slow.real:.4g}{slow.imag:+.4g}j" in text
