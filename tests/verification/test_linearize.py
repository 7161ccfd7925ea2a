"""Linear models (flexbeam.linearize) against the nonlinear aircraft they come from.

References: the state-space model is the same residual linearised, so its poles must be the
generalised eigenvalues of the pencil that flexbeam.stability computes (dense QZ here), and its
transfer function must equal that of the descriptor model it was reduced from; the small-input
responses are checked against the nonlinear time marching (flexbeam.simulate) of the same
aircraft.  Tolerances are stated per quantity with the reason.
"""
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

from flexbeam import load_aircraft, simulate, stability, trim
from flexbeam.linear.linearize import LinearizationError, LinearModel, _sorted_poles, linearize
from flexbeam.engine.system import System

EX = Path(__file__).resolve().parents[2] / "examples"
DEG = np.pi / 180


@pytest.fixture(scope="module")
def wing():
    ac = load_aircraft(EX / "flying_wing.toml")
    tr = trim(System(ac, inertial_axes=True))
    outs = ["pitch_rad", "airspeed_m_s", "alpha_rad", "q_rad_s", "tip_dz_wing_m", "altitude_m", "load_factor"]
    lm = linearize(ac, tr, inputs=["flap_rad", "thrust_N", "wind_down_m_s"], outputs=outs)
    return ac, tr, lm


def _match(poles, ref, rtol):
    return np.array([np.min(np.abs(poles - r)) / (1 + abs(r)) for r in ref]) <= rtol


def test_poles_equal_stability_eigenvalues_one_gravity_vector():
    """Flying wing with the gravity vector only: every root of the pencil below 60 rad/s is a
    state-space pole to 1e-7 relative, and the only extra pole there is the altitude's zero."""
    ac = load_aircraft(EX / "flying_wing.toml")
    tr = trim(ac)
    lm = linearize(ac, tr)
    ref = stability(ac, tr, method="dense", max_frequency=60.0).eigenvalues
    ref = np.concatenate([ref, np.conj(ref[np.abs(ref.imag) > 0])])
    p = lm.poles
    assert np.all(_match(p, ref, 1e-7))
    slow = p[np.abs(p) < 59.0]
    extra = [l for l in slow if np.min(np.abs(ref - l)) > 1e-7 * (1 + abs(l))]
    assert len(extra) == 1 and abs(extra[0]) < 1e-9  # altitude
    labels = dict(lm.describe_poles(1.0))
    assert any(lab == "phugoid" for lab in labels.values())
    sys = lm.to_statespace()
    assert sys.input_labels == ["flap_rad", "thrust_motor_N"]
    assert "tip_dz_wing_m" in sys.output_labels and len(sys.state_labels) == lm.n_states
    assert all(n in lm.state_names for n in sys.state_labels)  # states are flexbeam's own unknowns


def test_poles_with_inertial_axes_add_only_zero_roots(wing):
    """With the three inertial axes (needed for wind inputs) the heading is a state: the poles
    are the stability eigenvalues plus two zero roots (heading, altitude), to 1e-7."""
    ac, tr, lm = wing
    ref = stability(tr.system, tr, method="dense", max_frequency=60.0).eigenvalues
    ref = np.concatenate([ref, np.conj(ref[np.abs(ref.imag) > 0])])
    p = lm.poles
    assert np.all(_match(p, ref, 1e-7))
    slow = p[np.abs(p) < 59.0]
    extra = [l for l in slow if np.min(np.abs(ref - l)) > 1e-7 * (1 + abs(l))]
    assert len(extra) == 2 and max(abs(l) for l in extra) < 1e-8


def test_transfer_function_equals_descriptor(wing):
    """G(jw) of the state space equals C (jw E - A)^-1 B + D + jw F (jw E - A)^-1 B of the
    descriptor model: to 1e-6 up to 20 rad/s; at 100 rad/s to 1e-4 (roots above 1e4 rad/s
    are residualised, a relative error of order w / 1e4 in the parts they carry)."""
    _, _, lm = wing
    for w, tol in ((0.01, 1e-6), (0.3, 1e-6), (2.0, 1e-6), (20.0, 1e-6), (100.0, 1e-4)):
        s = 1j * w
        X = np.linalg.solve(s * lm.E - lm.A, lm.B)
        gd = lm.C @ X + lm.D + s * lm.F @ X
        gs = lm.ss_C @ np.linalg.solve(s * np.eye(lm.n_states) - lm.ss_A, lm.ss_B) + lm.ss_D
        scale = np.abs(gd).max(axis=1, keepdims=True)  # per output
        assert np.all(np.abs(gs - gd) <= tol * scale), (w, np.abs(gs - gd) / scale)


NL = ("pitch_rad", "airspeed_m_s", "alpha_rad", "tip_dz_wing_m", "altitude_m")  # simulate's names are the model's


@pytest.mark.parametrize("case", ["flap", "thrust", "gust"])
def test_small_input_responses_match_nonlinear_simulation(wing, case):
    """0.1 deg of flap, 1 N of thrust, a 0.1 m/s upward gust (uniform, a step): over 10 s the
    linear response matches the nonlinear simulation (BDF2, dt = 5 ms).

    The part of the nonlinear response that is odd in the input, (y(+u) - y(-u)) / 2, is its
    linear part up to third order: it matches within 1 % of the peak.  The one-sided response
    also carries the quadratic terms: within 3 % (measured: 2.5 % for the flap, whose phugoid
    changes the airspeed by 1.1 % and the angle of attack by 1.7 % of their trim values, 0.9 %
    for thrust, 0.8 % for the gust).  The pitch rate is left out: its elastic content above
    100 rad/s is not resolved at dt = 5 ms (it is checked by the transfer-function test).
    """
    _, tr, lm = wing
    flap0 = tr.controls_rad["flap"]
    nl_in, lin_in = {
        "flap": (lambda sgn: {"flap_rad": flap0 + sgn * 0.1 * DEG}, {"flap_rad": 0.1 * DEG}),
        "thrust": (lambda sgn: {"thrust_N": tr.thrust_N + sgn * 1.0}, {"thrust_N": 1.0}),
        "gust": (lambda sgn: {"wind_down_m_s": -sgn * 0.1}, {"wind_down_m_s": -0.1}),
    }[case]
    hp = simulate(tr.system, tr, t_end=10.0, dt=0.005, inputs=nl_in(1))
    hm = simulate(tr.system, tr, t_end=10.0, dt=0.005, inputs=nl_in(-1))
    r = lm.response(hp.time_s, lin_in)
    for k in NL:
        y0 = 0.0 if k == "altitude_m" else lm.operating_point["outputs"][k]
        yp, ym = hp.outputs[k] - y0, hm.outputs[k] - y0
        peak = np.max(np.abs(r[k]))
        assert peak > 0
        odd = np.max(np.abs(0.5 * (yp - ym) - r[k])) / peak
        one = np.max(np.abs(yp - r[k])) / peak
        assert odd < 0.01, (case, k, odd)
        assert one < 0.03, (case, k, one)


def test_conventional_elevator_response_within_two_percent():
    """Conventional aircraft (examples/conventional.toml), 0.1 deg of elevator over 10 s:
    the nonlinear simulation (BDF2, dt = 5 ms) and the linear model agree within 2 % of each
    output's peak one-sided (measured 1.4-1.9 %) and within 1 % in the odd part (measured
    0.02-0.44 %)."""
    ac = load_aircraft(EX / "conventional.toml")
    tr = trim(ac)
    outs = ["pitch_rad", "airspeed_m_s", "alpha_rad", "tip_dz_wing_m", "altitude_m"]
    lm = linearize(ac, tr, inputs=["elevator_rad"], outputs=outs)
    e0 = tr.controls_rad["elevator"]
    hp = simulate(tr.system, tr, t_end=10.0, dt=0.005, inputs={"elevator_rad": e0 + 0.1 * DEG})
    hm = simulate(tr.system, tr, t_end=10.0, dt=0.005, inputs={"elevator_rad": e0 - 0.1 * DEG})
    r = lm.response(hp.time_s, {"elevator_rad": 0.1 * DEG})
    for k in NL:
        y0 = 0.0 if k == "altitude_m" else lm.operating_point["outputs"][k]
        yp, ym = hp.outputs[k] - y0, hm.outputs[k] - y0
        peak = np.max(np.abs(r[k]))
        assert np.max(np.abs(yp - r[k])) < 0.02 * peak, k
        assert np.max(np.abs(0.5 * (yp - ym) - r[k])) < 0.01 * peak, k


def test_response_equals_matrix_exponential(wing):
    """LinearModel.response (first-order hold) of a step equals the exact step response
    from the augmented matrix exponential at t (scipy's expm), to 1e-6 of the peak (the
    model is stiff: roots up to 1e4 rad/s, so |A t| reaches 3e4 and scaling-and-squaring
    loses digits)."""
    import scipy.linalg as sla

    _, _, lm = wing
    t = np.linspace(0.0, 3.0, 31)
    r = lm.response(t, {"thrust_N": 1.0})
    n = lm.n_states
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = lm.ss_A, lm.ss_B[:, 1]
    for i in (5, 17, 30):
        x = sla.expm(M * t[i])[:n, n]
        y = lm.ss_C @ x + lm.ss_D[:, 1]
        for j, name in enumerate(lm.output_names):
            assert abs(r[name][i] - y[j]) <= 1e-6 * (1e-12 + np.abs(r[name]).max())


@pytest.mark.parametrize("suffix", [".npz", ".mat"])
def test_save_and_load_roundtrip(wing, tmp_path, suffix):
    _, _, lm = wing
    path = lm.save(tmp_path / f"model{suffix}")
    back = LinearModel.load(path)
    for k in ("E", "A", "B", "C", "D", "F", "ss_A", "ss_B", "ss_C", "ss_D"):
        np.testing.assert_array_equal(getattr(back, k), getattr(lm, k))
    assert back.input_names == lm.input_names and back.output_names == lm.output_names
    assert back.ss_state_names == lm.ss_state_names and back.mode_labels == lm.mode_labels
    np.testing.assert_array_equal(back.poles, lm.poles)  # (the order of the labels)
    assert back.operating_point["outputs"]["pitch_rad"] == pytest.approx(lm.operating_point["outputs"]["pitch_rad"])
    assert back.to_statespace().state_labels == lm.to_statespace().state_labels


def test_clear_errors(wing):
    ac, tr, lm = wing
    with pytest.raises(LinearizationError, match="unknown input 'rudder_rad'.*flap_rad"):
        linearize(ac, tr, inputs=["rudder_rad"])
    with pytest.raises(LinearizationError, match="unknown output"):
        linearize(ac, tr, outputs=["pitch_deg"])
    with pytest.raises(LinearizationError, match="horizontal position"):
        linearize(ac, tr, outputs=["north_m"])
    with pytest.raises(LinearizationError, match="TrimResult"):
        linearize(ac, tr.x)
    with pytest.raises(LinearizationError, match="unknown input"):
        lm.response([0.0, 1.0], {"elevator_rad": 1.0})
    hale = load_aircraft(EX / "hale_wing.toml")
    from flexbeam.analysis.trim import TrimResult

    fake = TrimResult(converged=True, airspeed_m_s=20.0, density_kg_m3=0.09, flight_path_angle_rad=0.0,
                      angle_of_attack_rad=0.0, pitch_angle_rad=0.0, thrust_N=0.0, controls_rad={},
                      lateral_residual=np.zeros(3), residual_norm=0.0, iterations=0,
                      x=np.zeros(1), u=np.zeros(1), system=System(hale), shape=None)
    with pytest.raises(LinearizationError, match="clamped"):
        linearize(hale, fake)


def _split_marginal(sys, tol=1e-8):
    """The stable part of ``sys`` and the residue C P B of its marginal roots (|lambda| < tol,
    the heading and altitude integrators), from eigenvectors: P = V (W^H V)^-1 W^H is the
    spectral projector on them, and the stable part is A on the range of I - P.  Independent
    of flexbeam.linear.reduce (no Schur reordering, no Sylvester equation)."""
    import control

    A, B, C, D = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C, sys.D))
    lam, left, right = sla.eig(A, left=True, right=True)
    pick = np.abs(lam) < tol
    V, W = right[:, pick], left[:, pick]
    P = (V @ np.linalg.solve(W.conj().T @ V, W.conj().T)).real
    n, k = A.shape[0], int(pick.sum())
    Q = np.linalg.svd(np.eye(n) - P)[0][:, :n - k]
    L = np.linalg.svd((np.eye(n) - P).T)[0][:, :n - k]
    M = np.linalg.inv(L.T @ Q)
    return control.ss(M @ L.T @ A @ Q, M @ L.T @ B, C @ Q, D), C @ P @ B


def _peak_rtol(err, w_peak: float) -> float:
    """Relative accuracy to which the H-inf norm of ``err`` is defined by its floating-point
    realisation when the peak sits on a lightly damped root: rounding perturbs the eigenvalue
    nearest j w_peak by about eps ||A|| / s (s: its left/right eigenvector cosine; Wilkinson 1965,
    The Algebraic Eigenvalue Problem, Ch. 2), and the resonant peak height moves by that over
    |Re lambda|.  The modal reduction's error peaks on a root with zeta ~ 7e-7 at 6447 rad/s:
    about 7e-4 there, so the check follows the conditioning of what it measures, not one BLAS's
    rounding; 1e-5 elsewhere."""
    A = np.asarray(err.A, float)
    lam, left, right = sla.eig(A, left=True, right=True)
    k = int(np.argmin(np.abs(lam - 1j * w_peak)))
    s = abs(left[:, k].conj() @ right[:, k]) / (np.linalg.norm(left[:, k]) * np.linalg.norm(right[:, k]))
    return max(1e-5, np.finfo(float).eps * np.linalg.norm(A, 2) / (s * abs(lam[k].real)))


def test_reduced_models_of_the_aircraft(wing):
    """Balanced truncation of the flying wing to 30 states and modal residualisation (rigid
    body + 3 elastic modes).  Independent reference of the H-inf error: python-control's
    ``linfnorm`` (SLICOT AB13DD, Bruinsma & Steinbuch 1990) of G_full - G_reduced, both with
    their two marginal roots (integrators) removed by spectral projection; the integrators'
    residues must agree (the reductions keep them unchanged), so the removed parts cancel.
    Measured error = linfnorm to 1e-5 or the conditioning of the peak (_peak_rtol), within the
    a priori bound 2 sum(discarded Hankel singular values) (Glover 1984); unstable and zero
    roots kept to 1e-8; modal: its poles are the kept ones and its gain near DC (1e-4 rad/s: the model has integrators; residualisation
    is exact at 0, off by about w / |discarded root| there) matches the full model's in the
    outputs without an integrator to 1e-5 of each output's largest gain."""
    control = pytest.importorskip("control")
    _, _, lm = wing
    full = lm.to_statespace()
    full_stable, full_residue = _split_marginal(full)
    assert full_residue.shape == (full.noutputs, full.ninputs) and np.abs(full_residue).max() > 1.0
    bal = lm.reduce(method="balanced", order=30)
    mod = lm.reduce(method="modal", elastic_modes=3)
    for red in (bal, mod):
        red_stable, red_residue = _split_marginal(red.system)
        np.testing.assert_allclose(red_residue, full_residue, rtol=0, atol=1e-6 * np.abs(full_residue).max())
        err = full_stable - red_stable
        norm, w_peak = control.linfnorm(err)
        assert red.error_hinf == pytest.approx(float(norm), rel=_peak_rtol(err, float(w_peak))), red.method
        assert red.error_peak_frequency_rad_s == pytest.approx(float(w_peak), rel=1e-3), red.method
    assert bal.order == 30 and bal.error_hinf <= bal.error_bound * (1 + 1e-6)
    # the error over a band, per channel (what `flexbeam linearize --reduce` reports): both models'
    # frequency responses, with their integrators, from python-control (SLICOT TB05AD: a Hessenberg
    # form, not flexbeam's Schur back substitution) on the band's own grid from 0.01 rad/s (below
    # it the integrators' 1/w dominates both responses); the default band reaches a decade above
    # the highest kept eigenvalue
    for red in (bal, mod):
        assert red.band.band_rad_s == (0.0, pytest.approx(10 * np.abs(red.kept_eigenvalues).max(), rel=1e-12))
        b = red.error_in_band((0.01, red.band.band_rad_s[1]))
        w = b.frequencies_rad_s
        assert w.min() >= 0.01 and w.max() <= red.band.band_rad_s[1]
        G_full = np.moveaxis(control.frequency_response(full, omega=w).complex, -1, 0)
        E = G_full - np.moveaxis(control.frequency_response(red.system, omega=w).complex, -1, 0)
        gain = np.abs(G_full).max(axis=0)
        np.testing.assert_allclose(b.channel_gain, gain, rtol=2e-6)  # (the two solvers agree to ~4e-7 here)
        assert np.all(np.abs(b.channel_error - np.abs(E).max(axis=0)) <= 1e-6 * gain + 1e-5 * b.channel_error)
        assert np.linalg.svd(E, compute_uv=False)[:, 0].max() <= b.error * (1 + 1e-5)
        coupled = np.isfinite(b.channel_relative)
        assert coupled.all()  # (longitudinal outputs of longitudinal inputs: all coupled)
        np.testing.assert_allclose(b.channel_relative, b.channel_error / b.channel_gain, rtol=1e-12)
    marginal = lm.poles[lm.poles.real > -1e-9]
    assert np.all(_match(np.linalg.eigvals(bal.system.A), marginal, 1e-8))
    assert mod.order < lm.n_states
    assert np.all(_match(np.linalg.eigvals(mod.system.A), mod.kept_eigenvalues, 1e-8))
    s = 1e-4j
    g_full = full.C @ np.linalg.solve(s * np.eye(full.nstates) - full.A, full.B) + full.D
    g_red = mod.system.C @ np.linalg.solve(s * np.eye(mod.order) - mod.system.A, mod.system.B) + mod.system.D
    for j, name in enumerate(lm.output_names):
        if name in ("pitch_rad", "alpha_rad", "tip_dz_wing_m"):
            assert np.abs(g_red[j] - g_full[j]).max() <= 1e-5 * np.abs(g_full[j]).max(), name


def _labels_by_stability(lm, tr, max_frequency=60.0):
    """The labels as flexbeam.stability gives them to the same roots (its 160 roots nearest the
    origin; the nearest within 1e-4 relative), how linearize labelled its poles before it
    labelled them from its own eigenvectors."""
    st = stability(tr.system, tr, max_frequency=max_frequency, n=160)
    ref, labs = st.eigenvalues, [m.label for m in st.modes]
    out = []
    for l in lm.poles:
        lc = complex(l.real, abs(l.imag))
        i = int(np.argmin(np.abs(ref - lc)))
        out.append(labs[i] if abs(ref[i] - lc) <= 1e-4 * (1 + abs(lc)) else
                   "zero root" if abs(l) < 1e-7 else ("fast" if abs(l) > max_frequency else "unlabelled"))
    return out


@pytest.mark.parametrize("case, bank, outputs", [
    ("flying_wing", 0.0, None), ("conventional", 0.0, None),
    # a 0.1 rad turn with the heading (three carried axes, their turning roots dropped)
    ("conventional", 0.1, ["roll_rad", "yaw_rad", "r_rad_s", "beta_rad", "load_factor"])])
def test_pole_labels_equal_stability_labels(case, bank, outputs):
    """The poles' labels come from the kept subspace's own eigenvectors (stability's
    classification applied to them); they must be exactly the labels that flexbeam.stability
    gives the same roots (the same eigenvectors up to scale: the classification is scale-free)."""
    ac = load_aircraft(EX / f"{case}.toml")
    tr = trim(ac, bank_angle=bank) if bank else trim(ac)
    lm = linearize(ac, tr, outputs=outputs)
    assert lm.mode_labels == _labels_by_stability(lm, lm.trim)
    assert "phugoid" in lm.mode_labels and "short period" in lm.mode_labels


def test_pole_labels_with_gust_lag_states_equal_stability_labels(wing):
    """With a wind input the gust-lag roots repeat (one time constant at every strip, each
    value twice on the symmetric wing: the mirrored strips), so their eigenvectors, and the
    labels stability gives them, depend on a basis round-off chooses.  Every pole that is not
    repeated has exactly the label stability gives its root; every group of equal poles (equal
    to 1e-8 1/s: the pairs agree to about 1e-12 and lie 1.8e-7 or more from the next pair) has
    the labels stability gives the roots nearest to it, counted alike, in the order of their
    names (the documented rule of linearize)."""
    from collections import Counter

    ac, tr, lm = wing
    st = stability(tr.system, tr, max_frequency=60.0, n=160)
    ref, labs = st.eigenvalues, [m.label for m in st.modes]
    p = lm.poles
    up = np.flatnonzero(p.imag >= 0)
    pu = p[up]
    # groups of equal poles (upper half-plane), by linking poles closer than 1e-8
    group = np.arange(len(up))
    for i in range(len(up)):
        for j in np.flatnonzero(np.abs(pu - pu[i]) <= 1e-8):
            group[group == group[j]] = group[i]
    owner = np.array([int(np.argmin(np.abs(pu - r))) for r in ref])
    repeated = 0
    for g in np.unique(group):
        members = np.flatnonzero(group == g)
        got = [lm.mode_labels[up[i]] for i in members]
        if len(members) == 1:
            assert got == [_labels_by_stability_one(p[up[members[0]]], ref, labs)]
            continue
        want = [labs[k] for k in np.flatnonzero(np.isin(owner, members))]
        if not want:  # (the zero roots of the heading and the altitude: not stability's)
            assert got == [_labels_by_stability_one(p[up[i]], ref, labs) for i in members]
            continue
        repeated += 1
        assert Counter(got) == Counter(want), (pu[members[0]], got, want)
        assert got == sorted(got)
    assert repeated >= 11  # the gust-lag pairs at -2.32 1/s
    # conjugates share their label
    for i in np.flatnonzero(p.imag < 0):
        assert lm.mode_labels[i] == lm.mode_labels[up[int(np.argmin(np.abs(pu - np.conj(p[i]))))]]


def _labels_by_stability_one(l, ref, labs, max_frequency=60.0):
    i = int(np.argmin(np.abs(ref - l)))
    return labs[i] if abs(ref[i] - l) <= 1e-4 * (1 + abs(l)) else (
        "zero root" if abs(l) < 1e-7 else ("fast" if abs(l) > max_frequency else "unlabelled"))


@pytest.mark.parametrize("case", ["flying_wing", "wind"])
def test_labels_and_states_do_not_move_with_roundoff(wing, case, monkeypatch):
    """Round-off must not choose the states or the labels: with the descriptor matrices E and A
    perturbed by 1e-14 relative random noise (what another LU, BLAS or summation order does),
    the state names and the pole labels are identical, and the transfer function equal to
    1e-7 of its largest entry at 0.3-30 rad/s.  (Before the tie-breaks, 20-47 state names and,
    with the wind input, the labels of the repeated gust-lag roots moved: the equilibration's
    powers of two at exact ties, the pivoting among mirror-image unknowns, and which of
    stability's equal roots was nearest.)"""
    import scipy.sparse as sp

    import flexbeam.linear.linearize as lin

    if case == "wind":
        ac, tr, base = wing
        kw = {"inputs": list(base.input_names), "outputs": list(base.output_names)}
    else:
        ac = load_aircraft(EX / "flying_wing.toml")
        tr, kw = trim(ac), {}
        base = linearize(ac, tr)
    split = lin._explicit

    def tf(m):
        return np.array([m.ss_C @ np.linalg.solve(1j * w * np.eye(m.n_states) - m.ss_A, m.ss_B) + m.ss_D
                         for w in (0.3, 1.0, 3.0, 10.0, 30.0)])

    g0 = tf(base)
    for seed in (1, 2):
        rng = np.random.default_rng(seed)

        def noisy(E, A, *args, **kwargs):
            E, A = sp.csr_matrix(E, copy=True), sp.csr_matrix(A, copy=True)
            E.data *= 1 + 1e-14 * rng.standard_normal(E.nnz)
            A.data *= 1 + 1e-14 * rng.standard_normal(A.nnz)
            return split(E, A, *args, **kwargs)

        monkeypatch.setattr(lin, "_explicit", noisy)
        lm = linearize(ac, tr, **kw)
        monkeypatch.setattr(lin, "_explicit", split)
        assert lm.ss_state_names == base.ss_state_names
        assert lm.mode_labels == base.mode_labels
        g = tf(lm)
        assert np.abs(g - g0).max() <= 1e-7 * np.abs(g0).max()


def test_poles_are_the_state_matrix_eigenvalues():
    """The poles come from the split's Schur form (T11's diagonal blocks), not a second
    eigenvalue analysis: they must be numpy.linalg.eigvals(ss_A) to the eigenvalue round-off
    bound of ss_A (tests/roundoff.py; measured 5-8 % of it), and a replaced state space or a
    model read back falls back to, or keeps, them."""
    from roundoff import eigenvalue_roundoff

    for case in ("flying_wing", "conventional"):
        ac = load_aircraft(EX / f"{case}.toml")
        lm = linearize(ac, trim(ac))
        p, q = lm.poles, np.linalg.eigvals(lm.ss_A)
        assert len(p) == lm.n_states and np.all(np.diff(np.abs(p)) >= 0)
        d = np.array([np.min(np.abs(q - l)) for l in p])
        assert np.all(d <= eigenvalue_roundoff(lm.ss_A, None, p)), case
        other = lm.with_statespace(lm.to_statespace())
        assert np.array_equal(other.poles, _sorted_poles(np.linalg.eigvals(other.ss_A)))
        assert other.mode_labels == lm.mode_labels
        from dataclasses import replace

        moved = replace(lm, ss_A=lm.ss_A * 2.0)  # (the split's poles belong to the old ss_A)
        assert np.array_equal(moved.poles, _sorted_poles(np.linalg.eigvals(moved.ss_A)))
