"""Model reduction (flexbeam.linear.reduce): balanced truncation, singular perturbation, modal truncation
and residualisation, and the measured H-infinity error, against published properties and dense
brute-force evaluations."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

control = pytest.importorskip("control")
pytest.importorskip("slycot")

from flexbeam.linear.reduce import (Reduction, ReductionError, balanced_truncation, band_error,  # noqa: E402
                                    frequency_response, hinf_error, modal_truncation)

INPUTS, OUTPUTS = ["aileron", "elevator"], ["p", "q", "nz"]


# --------------------------------------------------------------------------- builders and references

def _random_stable(seed: int = 20240611, n_real: int = 10, n_pairs: int = 10):
    """A ~30-state stable model, 2 inputs, 3 outputs: real roots -0.1..-100 and complex pairs,
    hidden by a random (non-orthogonal) similarity; returns (A0 block diagonal, S, B0, C0, D)."""
    rng = np.random.default_rng(seed)
    blocks = [np.array([[lam]]) for lam in -np.logspace(-1, 2, n_real)]
    for _ in range(n_pairs):
        s, w = -rng.uniform(0.05, 2.0), rng.uniform(0.5, 50.0)
        blocks.append(np.array([[s, w], [-w, s]]))
    A0 = sla.block_diag(*blocks)
    n = A0.shape[0]
    S = np.eye(n) + 0.3 * rng.standard_normal((n, n))
    return A0, S, rng.standard_normal((n, 2)), rng.standard_normal((3, n)), rng.standard_normal((3, 2))


def _ss(A0, S, B0, C0, D):
    """The model S A0 S^-1, S B0, C0 S^-1, D with labelled inputs and outputs."""
    Si = np.linalg.inv(S)
    return control.ss(S @ A0 @ Si, S @ B0, C0 @ Si, D, inputs=INPUTS, outputs=OUTPUTS)


@pytest.fixture(scope="module")
def stable():
    return _ss(*_random_stable())


@pytest.fixture(scope="module")
def unstable():
    """The stable model plus an unstable pair 0.05 +- 0.8j and an integrator, all coupled by one
    random similarity (so the split into parts is not given away by the structure)."""
    A0, _, B0, C0, D = _random_stable()
    rng = np.random.default_rng(7)
    A0 = sla.block_diag(A0, np.array([[0.05, 0.8], [-0.8, 0.05]]), np.zeros((1, 1)))
    n = A0.shape[0]
    S = np.eye(n) + 0.3 * rng.standard_normal((n, n))
    B0 = np.vstack([B0, rng.standard_normal((3, 2))])
    C0 = np.hstack([C0, rng.standard_normal((3, 3))])
    return _ss(A0, S, B0, C0, D)


def _dense_response(sys, w):
    """Brute force: a fresh dense solve of (jwI - A) X = B at every frequency."""
    A, B, C, D = (np.asarray(x, float) for x in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    return np.array([C @ np.linalg.solve(1j * wi * np.eye(n) - A, B) + D if n else D + 0j for wi in w])


def _dense_sigma_max(full, red, w):
    return np.linalg.svd(_dense_response(full, w) - _dense_response(red, w), compute_uv=False)[:, 0]


def _dc(sys):
    A, B, C, D = (np.asarray(x, float) for x in (sys.A, sys.B, sys.C, sys.D))
    return D - C @ np.linalg.solve(A, B)


def _dc_rtol(sys) -> float:
    """Relative accuracy a DC gain -C A^-1 B + D can be computed to: a backward-stable solve gives
    a forward error of order cond(A) eps (Higham 2002, Accuracy and Stability of Numerical
    Algorithms, 2nd ed., Sect. 7.1); ten times that, so the check follows the model's conditioning
    and not the rounding of one BLAS (the chain below has cond(A) ~ 2e7: rtol ~ 4e-8)."""
    return 10 * np.finfo(float).eps * np.linalg.cond(np.asarray(sys.A, float))


def _chain(n: int = 8, alpha: float = 0.02, beta: float = 2e-5):
    """Mass-spring-damper chain: unit masses, springs 1..1e6 N/m (spring 1 to the wall), Rayleigh
    damping C = alpha M + beta K; forces on the first and last masses, outputs the first and last
    displacements and the last velocity.  Returns (sys, analytic eigenvalues)."""
    k = np.logspace(0, 6, n)
    K = np.diag(k + np.append(k[1:], 0.0)) - np.diag(k[1:], 1) - np.diag(k[1:], -1)
    M = np.eye(n)
    Cd = alpha * M + beta * K
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -Cd]])
    B = np.zeros((2 * n, 2))
    B[n, 0] = B[2 * n - 1, 1] = 1.0
    C = np.zeros((3, 2 * n))
    C[0, 0] = C[1, n - 1] = C[2, 2 * n - 1] = 1.0
    # proportional damping keeps the undamped mode shapes (Caughey & O'Kelly 1965, J. Appl. Mech.
    # 32(3)): each mode is a damped oscillator with zeta = alpha / (2 w) + beta w / 2
    w = np.sqrt(sla.eigh(K, M, eigvals_only=True))
    zeta = alpha / (2 * w) + beta * w / 2
    assert np.all(zeta < 1)
    lam = np.concatenate([-zeta * w + 1j * w * np.sqrt(1 - zeta ** 2), -zeta * w - 1j * w * np.sqrt(1 - zeta ** 2)])
    sys = control.ss(A, B, C, np.zeros((3, 2)), inputs=["F1", "Fn"], outputs=["x1", "xn", "vn"])
    return sys, lam[np.lexsort((-lam.imag, np.abs(lam)))]


def _nearest_distance(values, targets):
    return np.array([np.min(np.abs(np.asarray(values) - t)) for t in targets])


# --------------------------------------------------------------------------- balanced truncation

def test_balanced_truncation_of_a_stable_model_meets_the_glover_bound(stable):
    """Balanced truncation to 8 of 30 states.

    Enns (1984, Proc. 23rd IEEE CDC) and Glover (1984, Int. J. Control 39(6), 1115-1193, Thm 9.6):
    ||G - G_r||_inf <= 2 (sigma_{r+1} + ... + sigma_n); Glover (1984, Lemma 7.1): no model of order
    r does better than sigma_{r+1}.  The measured error must lie between the two, and the Hankel
    singular values must be those of control.hsvd (Gramians by SLICOT SB03MD).
    """
    r = balanced_truncation(stable, 8)
    hsv = r.hankel_singular_values
    ref = control.hsvd(stable)
    np.testing.assert_allclose(hsv, ref, rtol=1e-7, atol=1e-10 * ref[0])
    assert r.order == r.system.nstates == 8 and r.full_order == 30 and r.n_unstable == 0
    np.testing.assert_allclose(r.error_bound, 2 * np.sum(ref[8:]), rtol=1e-8)
    assert hsv[8] * (1 - 1e-9) <= r.error_hinf <= r.error_bound
    assert r.error_hinf > 0.1 * r.error_bound  # the bound is not trivially loose here
    # the measured error agrees with hinf_error on the full and reduced models
    peak, w_peak = hinf_error(stable, r.system, r.frequencies_rad_s)
    np.testing.assert_allclose(peak, r.error_hinf, rtol=1e-8)
    assert r.system.input_labels == INPUTS and r.system.output_labels == OUTPUTS
    assert r.system.state_labels == [f"balanced {i}" for i in range(1, 9)]
    np.testing.assert_allclose(np.sort_complex(r.kept_eigenvalues), np.sort_complex(np.linalg.eigvals(r.system.A)),
                               rtol=1e-10)
    assert np.all(r.kept_eigenvalues.real < 0)
    assert "balanced truncation: 30 -> 8 states" in r.summary()


def test_singular_perturbation_matches_the_dc_gain(stable):
    """Singular perturbation approximation of the balanced realisation (Liu & Anderson 1989,
    Int. J. Control 50(4), 1379-1405): exact at s = 0 and the same 2 sum sigma bound."""
    r = balanced_truncation(stable, 8, method="matchdc")
    g0 = _dc(stable)
    assert np.max(np.abs(_dc(r.system) - g0)) <= 1e-10 * np.max(np.abs(g0))
    assert r.hankel_singular_values[8] * (1 - 1e-9) <= r.error_hinf <= r.error_bound
    assert r.method == "singular perturbation"
    # the SPA is the reciprocal of balanced truncation of the reciprocal system G(1/s), which has
    # the same Gramians (Liu & Anderson 1989, Sect. 4)
    A, B, C, D = (np.asarray(x, float) for x in (stable.A, stable.B, stable.C, stable.D))
    Ai = np.linalg.inv(A)
    recip = control.ss(Ai, Ai @ B, -C @ Ai, D - C @ Ai @ B, inputs=INPUTS, outputs=OUTPUTS)
    bt = balanced_truncation(recip, 8).system
    w = np.logspace(-2, 3, 60)
    Ar, Br, Cr, Dr = (np.asarray(x, float) for x in (bt.A, bt.B, bt.C, bt.D))
    G_recip = np.array([Cr @ np.linalg.solve(np.eye(8) / (1j * wi) - Ar, Br) + Dr for wi in w])
    G_spa = _dense_response(r.system, w)
    assert np.max(np.abs(G_spa - G_recip)) <= 1e-8 * np.max(np.abs(G_spa))
    # truncation is exact at infinite frequency instead, so it misses the DC gain here
    t = balanced_truncation(stable, 8)
    assert np.max(np.abs(_dc(t.system) - g0)) > 1e-3 * np.max(np.abs(g0))
    np.testing.assert_allclose(t.system.D, stable.D, rtol=0, atol=0)


def test_balanced_truncation_keeps_unstable_and_integrator_exactly(unstable):
    """Unstable pair 0.05 +- 0.8j and an integrator, coupled to the 30 stable states: kept unchanged
    (Re lambda >= 0 part), the stable part reduced to 5 states, and Glover's bound holds on the
    stable part (the error of the whole model is the error of its stable part)."""
    targets = np.array([0.05 + 0.8j, 0.05 - 0.8j, 0.0])
    for method in ("truncate", "matchdc"):
        r = balanced_truncation(unstable, 8, method=method)
        assert r.order == 8 and r.n_unstable == 3 and r.full_order == 33
        lam = np.linalg.eigvals(r.system.A)
        assert np.all(_nearest_distance(lam, targets) <= 1e-10)
        assert np.all(_nearest_distance(r.kept_eigenvalues, targets) <= 1e-10)
        assert r.hankel_singular_values.shape == (30,)
        assert r.hankel_singular_values[5] * (1 - 1e-9) <= r.error_hinf <= r.error_bound
        # on the whole models (the shared integrator makes w = 0 a skipped point)
        peak, _ = hinf_error(unstable, r.system, r.frequencies_rad_s)
        np.testing.assert_allclose(peak, r.error_hinf, rtol=1e-6)
        labels = r.system.state_labels
        assert labels[:3] == ["mode 1 (0)", "mode 2 (0.05+0.8j) re", "mode 2 (0.05+0.8j) im"]
        assert labels[3:] == [f"balanced {i}" for i in range(1, 6)]
        assert r.system.input_labels == INPUTS and r.system.output_labels == OUTPUTS


def test_order_from_tolerance(stable):
    """order=None, tolerance=t: the smallest order whose a priori bound is <= t."""
    full = balanced_truncation(stable, 30)
    hsv = full.hankel_singular_values
    tol = 2 * np.sum(hsv[12:]) * 1.001
    r = balanced_truncation(stable, tolerance=tol)
    assert r.order == 12 and r.error_bound <= tol and r.error_hinf <= r.error_bound
    assert 2 * np.sum(hsv[11:]) > tol
    assert full.error_hinf < 1e-9 * hsv[0]  # nothing discarded


def test_balanced_truncation_errors(stable, unstable):
    with pytest.raises(ValueError, match="at least 3"):
        balanced_truncation(unstable, 2)
    with pytest.raises(ValueError, match="between 0 and 30"):
        balanced_truncation(stable, 31)
    with pytest.raises(TypeError, match="integer"):
        balanced_truncation(stable, 8.0)
    with pytest.raises(ValueError, match="'truncate' or 'matchdc'"):
        balanced_truncation(stable, 8, method="hankel")
    with pytest.raises(ValueError, match="exactly one"):
        balanced_truncation(stable)
    with pytest.raises(ValueError, match="stability_margin"):
        balanced_truncation(stable, 8, stability_margin=-1.0)
    with pytest.raises(ReductionError, match="discrete time"):
        balanced_truncation(control.c2d(stable, 0.01), 8)
    with pytest.raises(TypeError, match="control.StateSpace"):
        balanced_truncation(control.tf([1.0], [1.0, 1.0]), 1)
    with pytest.raises(TypeError, match="control.StateSpace"):
        balanced_truncation(np.eye(3), 1)


def test_stability_margin_keeps_slow_stable_roots(stable):
    """Roots with Re > -margin are kept unchanged: here the real roots -0.1, -0.215, -0.464."""
    r = balanced_truncation(stable, 8, stability_margin=0.5)
    slow = np.array([-0.1, -10 ** (-1 + 1 / 3), -10 ** (-1 + 2 / 3)])
    assert r.n_unstable >= 3
    assert np.all(_nearest_distance(np.linalg.eigvals(r.system.A), slow) <= 1e-10)
    assert r.error_hinf <= r.error_bound


# --------------------------------------------------------------------------- modal truncation

def test_modal_residualisation_of_a_stiff_mass_spring_chain():
    """8 masses, springs 1..1e6 N/m: keep the two slowest modes (4 eigenvalues) exactly.

    Residualisation adds the static contribution of the discarded modes, so the DC gain is
    unchanged (Skogestad & Postlethwaite 2005, Multivariable Feedback Control, 2nd ed., Sect.
    11.3); plain truncation loses it.  The measured error equals a dense brute-force evaluation on
    the same grid (and at the refined peak)."""
    sys, lam = _chain()
    g0 = _dc(sys)
    r = modal_truncation(sys, 4)
    assert r.order == 4 and r.method == "modal residualisation" and r.error_bound is None
    np.testing.assert_allclose(r.kept_eigenvalues, lam[:4], rtol=1e-9)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(r.system.A)), np.sort_complex(lam[:4]), rtol=1e-9)
    assert np.max(np.abs(_dc(r.system) - g0)) <= _dc_rtol(sys) * np.max(np.abs(g0))
    # real modal form: [[sigma, omega], [-omega, sigma]] blocks, nothing off the blocks
    A = np.asarray(r.system.A)
    for i, l in zip((0, 2), lam[:4:2]):
        np.testing.assert_allclose(A[i:i + 2, i:i + 2], [[l.real, l.imag], [-l.imag, l.real]], rtol=1e-9)
    assert np.all(A[:2, 2:] == 0) and np.all(A[2:, :2] == 0)
    name = f"mode 1 ({lam[0].real:.3g}+{lam[0].imag:.3g}j)"
    assert r.system.state_labels == [f"{name} re", f"{name} im", *r.system.state_labels[2:]]
    assert r.system.state_labels[2].startswith("mode 2 (") and r.system.state_labels[3].endswith(" im")
    assert r.system.input_labels == ["F1", "Fn"] and r.system.output_labels == ["x1", "xn", "vn"]
    assert np.isfinite(r.error_hinf) and r.error_hinf > 0
    w = np.append(r.frequencies_rad_s, r.error_peak_frequency_rad_s)
    brute = _dense_sigma_max(sys, r.system, w)
    np.testing.assert_allclose(r.error_hinf, brute.max(), rtol=1e-8)
    assert brute.max() == pytest.approx(brute[-1], rel=1e-8)  # the peak is at the refined frequency
    np.testing.assert_allclose(hinf_error(sys, r.system, r.frequencies_rad_s)[0], r.error_hinf, rtol=1e-8)

    t = modal_truncation(sys, 4, residualize=False)
    assert t.method == "modal truncation"
    np.testing.assert_allclose(t.kept_eigenvalues, lam[:4], rtol=1e-9)
    # the stiff springs add little static compliance, but it is lost
    assert np.max(np.abs(_dc(t.system) - g0)) > 1e-4 * np.max(np.abs(g0))
    np.testing.assert_allclose(np.asarray(t.system.A), A, rtol=1e-12, atol=0)
    brute = _dense_sigma_max(sys, t.system, np.append(t.frequencies_rad_s, t.error_peak_frequency_rad_s))
    np.testing.assert_allclose(t.error_hinf, brute.max(), rtol=1e-8)


def test_modal_selection_by_values_and_by_callable():
    """The same modes chosen three ways; the pair of a given value comes with its conjugate."""
    sys, lam = _chain()
    by_count = modal_truncation(sys, 6)
    by_value = modal_truncation(sys, [lam[0] * (1 + 1e-3), lam[2].conjugate(), lam[4]])
    by_rule = modal_truncation(sys, lambda e: abs(e) < 0.5 * (abs(lam[4]) + abs(lam[6])))
    for r in (by_value, by_rule):
        np.testing.assert_allclose(r.kept_eigenvalues, by_count.kept_eigenvalues, rtol=1e-12)
        np.testing.assert_allclose(r.system.D, by_count.system.D, rtol=1e-10, atol=1e-14)
    # an intermediate mode alone: the lower ones are residualised, DC still exact
    mid = modal_truncation(sys, [lam[6]])
    np.testing.assert_allclose(mid.kept_eigenvalues, lam[6:8], rtol=1e-9)
    np.testing.assert_allclose(_dc(mid.system), _dc(sys), rtol=0, atol=_dc_rtol(sys) * np.abs(_dc(sys)).max())


def test_modal_truncation_errors():
    sys, lam = _chain()
    with pytest.raises(ValueError, match=r"split the complex pair .* use keep=2 or keep=4"):
        modal_truncation(sys, 3)
    with pytest.raises(ValueError, match="out of range"):
        modal_truncation(sys, -1)
    with pytest.raises(ValueError, match="out of range"):
        modal_truncation(sys, 17)
    for bad in (2.5, True, "slow", {"a": 1}):
        with pytest.raises(TypeError, match="keep"):
            modal_truncation(sys, bad)
    with pytest.raises(ReductionError, match="discrete time"):
        modal_truncation(control.c2d(sys, 1e-4), 4)
    with pytest.raises(TypeError, match="control.StateSpace"):
        modal_truncation(control.tf([1.0], [1.0, 1.0]), 1)
    # every eigenvalue kept: the reduced model is the full one
    full = modal_truncation(sys, 16)
    assert full.order == 16 and full.error_hinf < 1e-10 * np.abs(frequency_response(sys, [0.0])).max()


def test_residualised_integrator_is_refused():
    """An integrator (exact zero root) has an infinite static contribution: discarding it with
    residualisation is an error naming the eigenvalue; truncation is allowed; two integrators are
    a repeated root that keep=int may not split."""
    A0, S, B0, C0, D = _random_stable()
    rng = np.random.default_rng(11)
    A0 = sla.block_diag(np.zeros((2, 2)), A0)
    n = A0.shape[0]
    S = np.eye(n) + 0.3 * rng.standard_normal((n, n))
    sys = _ss(A0, S, np.vstack([rng.standard_normal((2, 2)), B0]), np.hstack([rng.standard_normal((3, 2)), C0]), D)
    with pytest.raises(ValueError, match=r"discarded eigenvalue .* is zero .* must be kept"):
        modal_truncation(sys, [-0.1, -1.0])
    t = modal_truncation(sys, [-0.1], residualize=False)
    np.testing.assert_allclose(t.kept_eigenvalues, [-0.1], rtol=1e-9)
    with pytest.raises(ValueError, match=r"repeated eigenvalue 0.*use keep=0 or keep=2"):
        modal_truncation(sys, 1)
    r = modal_truncation(sys, 3)  # both integrators and -0.1; one 2x2 block for the repeated root
    assert r.system.state_labels == ["mode 1 (0, 0) 1", "mode 1 (0, 0) 2", "mode 2 (-0.1)"]
    assert np.all(np.abs(r.kept_eigenvalues[:2]) < 1e-10)
    # a sequence naming one integrator keeps its copy as well (they cannot be separated)
    assert modal_truncation(sys, [0.0]).order == 2
    # the integrators come out of the Schur form as +-1e-14: still marginal, kept unchanged
    b = balanced_truncation(sys, 6)
    assert b.n_unstable == 2 and b.hankel_singular_values.shape == (30,)
    assert b.hankel_singular_values[4] * (1 - 1e-9) <= b.error_hinf <= b.error_bound


# --------------------------------------------------------------------------- frequency responses

def test_hinf_error_and_frequency_response_against_dense_brute_force(stable):
    """Schur-based responses equal fresh dense solves; the peak is the grid maximum refined to the
    local maximum a fine dense scan finds, and the default grid finds the same peak."""
    w = np.concatenate([[0.0], np.logspace(-2, 3, 300)])
    G = frequency_response(stable, w)
    assert G.shape == (301, 3, 2)
    np.testing.assert_allclose(G, _dense_response(stable, w), rtol=1e-10, atol=1e-12 * np.abs(G).max())
    red = balanced_truncation(stable, 8).system
    peak, w_peak = hinf_error(stable, red, w)
    grid = _dense_sigma_max(stable, red, w)
    i = int(np.argmax(grid))
    fine = np.linspace(w[i - 1], w[i + 1], 4001)
    scan = _dense_sigma_max(stable, red, fine)
    assert peak > grid.max() * 1.01  # the grid alone misses this resonance peak by > 1 %
    assert scan.max() <= peak * (1 + 1e-9) and peak <= scan.max() * (1 + 1e-6)
    assert w[i - 1] <= w_peak <= w[i + 1]
    np.testing.assert_allclose(peak, _dense_sigma_max(stable, red, [w_peak])[0], rtol=1e-10)
    # the default grid: 0, 400 log points 1e-4 .. 10 max|lambda|, plus the damped frequencies
    peak_d, w_d = hinf_error(stable, red)
    np.testing.assert_allclose([peak_d, w_d], [peak, w_peak], rtol=1e-6)
    with pytest.raises(ValueError, match="outputs"):
        hinf_error(stable, control.ss(red.A, red.B, red.C[:2], red.D[:2]))
    with pytest.raises(ValueError, match=">= 0"):
        hinf_error(stable, red, [-1.0, 1.0])


def test_reduction_is_a_frozen_result(stable):
    r = modal_truncation(stable, 4)
    assert isinstance(r, Reduction)
    with pytest.raises(AttributeError):
        r.order = 3
    text = r.summary()
    assert "modal residualisation: 30 -> 4 states" in text and "H-inf error" in text


# --------------------------------------------------------------------------- the error over a band

def test_band_error_against_dense_brute_force(stable):
    """The band error of a reduction (its default band: 0 to a decade above the highest kept
    eigenvalue) against fresh dense solves of both models on the same grid and on a 20 x finer
    one: the channel errors and gains are the grid maxima of |G_full,ij - G_red,ij| and
    |G_full,ij|, the overall error the largest singular value over the band, refined, never
    above a finer scan's maximum, never outside the band."""
    red = modal_truncation(stable, 10)
    b = red.band
    top = 10 * np.abs(red.kept_eigenvalues).max()
    assert b.band_rad_s == (0.0, pytest.approx(top, rel=1e-12))
    w = b.frequencies_rad_s
    assert w[0] == 0.0 and w[-1] == pytest.approx(top, rel=1e-12) and np.all(w <= top * (1 + 1e-12))
    E = _dense_response(stable, w) - _dense_response(red.system, w)
    G = _dense_response(stable, w)
    np.testing.assert_allclose(b.channel_error, np.abs(E).max(axis=0), rtol=1e-8)
    np.testing.assert_allclose(b.channel_gain, np.abs(G).max(axis=0), rtol=1e-8)
    np.testing.assert_allclose(b.channel_relative, np.abs(E).max(axis=0) / np.abs(G).max(axis=0), rtol=1e-8)
    grid = _dense_sigma_max(stable, red.system, w)
    assert grid.max() * (1 - 1e-9) <= b.error
    i = int(np.argmax(grid))
    scan = _dense_sigma_max(stable, red.system, np.linspace(w[i - 1], w[min(i + 1, len(w) - 1)], 4001))
    assert scan.max() <= b.error * (1 + 1e-9) and b.error <= scan.max() * (1 + 1e-6)  # the local peak, refined
    assert 0.0 <= b.peak_frequency_rad_s <= top
    np.testing.assert_allclose(b.error, _dense_sigma_max(stable, red.system, [b.peak_frequency_rad_s])[0],
                               rtol=1e-9)
    # the worst channel is the largest relative error, named by the model's labels
    out, inp, rel, w_peak = b.worst()
    i, j = np.unravel_index(np.nanargmax(b.channel_relative), b.channel_relative.shape)
    assert (out, inp, rel) == (OUTPUTS[i], INPUTS[j], pytest.approx(b.channel_relative[i, j]))
    assert w_peak == w[np.argmax(np.abs(E[:, i, j]))]
    # a band above everything kept sees more error than the default one
    wide = red.error_in_band(10 * top)
    assert wide.band_rad_s == (0.0, 10 * top) and wide.error >= b.error * (1 - 1e-12)


def test_band_error_of_balanced_truncation_and_of_any_pair(unstable):
    """A band (LO, HI) of balanced truncation, with the unstable part and the integrator kept:
    the error over the band equals band_error of the two models (the direct difference), and a
    lower band edge keeps the grid and the peak inside it."""
    red = balanced_truncation(unstable, 12, band=(0.5, 20.0))
    b = red.band
    assert b.band_rad_s == (0.5, 20.0)
    assert b.frequencies_rad_s.min() >= 0.5 and b.frequencies_rad_s.max() <= 20.0
    assert 0.5 <= b.peak_frequency_rad_s <= 20.0
    direct = band_error(unstable, red.system, (0.5, 20.0))
    np.testing.assert_allclose(direct.channel_error, b.channel_error, rtol=1e-6)
    np.testing.assert_allclose(direct.error, b.error, rtol=1e-6)
    E = _dense_response(unstable, b.frequencies_rad_s) - _dense_response(red.system, b.frequencies_rad_s)
    np.testing.assert_allclose(b.channel_error, np.abs(E).max(axis=0), rtol=1e-6)
    with pytest.raises(ReductionError, match="LO < HI"):
        red.error_in_band((20.0, 1.0))


def test_band_error_leaves_out_channels_at_round_off():
    """An output that no input reaches (a lateral output of a symmetric aircraft from symmetric
    inputs: its gain at round-off) has no relative error (NaN, '-' in the table), while its
    absolute error is still reported; the summary names the worst coupled channel."""
    A = np.diag([-1.0, -10.0, -100.0])
    B = np.array([[1.0], [1.0], [1.0]])
    C = np.array([[1.0, 1.0, 1.0], [1e-17, 0.0, 0.0]])
    sys = control.ss(A, B, C, np.zeros((2, 1)), inputs=["u"], outputs=["y", "lateral"])
    red = modal_truncation(sys, 2)
    b = red.band
    assert np.isfinite(b.channel_relative[0, 0]) and np.isnan(b.channel_relative[1, 0])
    assert b.channel_error[1, 0] >= 0
    rows = b.table().splitlines()
    assert rows[2].split()[:2] == ["lateral", "-"]
    assert b.worst()[:2] == ("y", "u")
    assert "worst channel y from u" in red.summary() and len(repr(red)) < 1000
    assert b.to_json()["channel_relative_error"]["lateral"]["u"] is None
