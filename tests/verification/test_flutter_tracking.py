"""Flutter sweeps: tracked branches, located crossings, and no wrong answer above the range.

References
----------
- Patil, Hodges & Cesnik (2001), "Nonlinear aeroelasticity and flight dynamics of
  high-altitude long-endurance aircraft", J. Aircraft 38(1): the clamped HALE wing at
  rho = 0.0889 kg/m^3 flutters at 32.21 m/s and 22.61 rad/s and diverges at 37.29 m/s
  (REFERENCE.md section 3).  The tolerance, 3 %, is the one of tests/verification/test_flight.py:
  strip theory with Peters inflow (6 states) and 16 elements against Patil's finite-state
  aerodynamics and mixed finite elements.
- The crossing speeds are checked against an independent computation: the full QZ spectrum on a
  0.02 m/s grid, the least stable root of the right kind interpolated linearly to Re = 0.
"""
from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

import flexbeam as fb
from flexbeam.analysis.flutter_track import locate_crossing

EX = Path(__file__).resolve().parents[2] / "examples"
HALE = EX / "hale_wing.toml"


@pytest.fixture(scope="module")
def hale():
    return fb.load_aircraft(HALE)


@pytest.fixture(scope="module")
def sweep(hale):
    return fb.flutter(hale, np.linspace(20, 45, 26))


def dense_crossing(system, u_of, speeds, oscillatory: bool, x_of=None):
    """Re = 0 of the least stable root of one kind on a grid, from the full QZ spectrum."""
    top = []
    for U in speeds:
        u = u_of(U)
        x = system.initial_state() if x_of is None else x_of(U)
        lam = sla.eig(system.jacobian(np.zeros_like(x), x, u).toarray(), -system.rate_jacobian(u).toarray(),
                      right=False)
        lam = lam[np.isfinite(lam) & (np.abs(lam) < 60.0)]
        osc = np.abs(lam.imag) > 1e-6 * np.abs(lam)
        top.append(lam[osc == oscillatory].real.max())
    top = np.array(top)
    i = int(np.argmax(top > 0))
    assert i > 0 and top[i - 1] < 0, "the fine grid does not bracket the crossing"
    return speeds[i - 1] + (speeds[i] - speeds[i - 1]) * (-top[i - 1]) / (top[i] - top[i - 1])


def test_hale_linear_flutter_and_divergence_against_patil(sweep):
    """Patil, Hodges & Cesnik (2001): 32.21 m/s, 22.61 rad/s, divergence 37.29 m/s (3 %)."""
    assert abs(sweep.flutter_speed_m_s / 32.21 - 1) < 0.03
    assert abs(sweep.flutter_frequency_rad_s / 22.61 - 1) < 0.03
    assert abs(sweep.divergence_speed_m_s / 37.29 - 1) < 0.03
    assert not sweep.unstable_at_lowest_speed and not sweep.warnings
    fl, dv = sweep.flutter, sweep.divergence
    assert fl.kind == "flutter" and fl.destabilising and fl.branch != dv.branch
    assert dv.kind == "divergence" and dv.frequency_rad_s == 0.0
    # the flutter branch is the one that crosses: stable at 20 m/s, unstable at 45 m/s
    b = sweep.branches[fl.branch]
    assert b.eigenvalues[0].real < 0 < b.eigenvalues[-1].real
    assert b.speeds_m_s[0] <= fl.speed_m_s <= b.speeds_m_s[-1]


def test_tracked_crossings_equal_fine_grid_crossings(hale, sweep):
    """Flutter and divergence located between 1 m/s grid points equal a 0.02 m/s dense-grid crossing."""
    system = fb.System(hale)
    L = system.layout

    def u_of(U):
        u = system.default_inputs()
        u[L.u_density] = 0.0889
        u[L.u_wind] = [-U, 0.0, 0.0]
        return u

    for speed, osc in ((sweep.flutter_speed_m_s, True), (sweep.divergence_speed_m_s, False)):
        fine = np.round(np.arange(np.floor(speed * 10) / 10 - 0.06, np.floor(speed * 10) / 10 + 0.161, 0.02), 4)
        assert abs(speed - dense_crossing(system, u_of, fine, osc)) < 2e-3
    # a coarser grid tracks the same branches to the same crossings
    coarse = fb.flutter(hale, np.linspace(20, 44, 7))
    assert abs(coarse.flutter_speed_m_s - sweep.flutter_speed_m_s) < 1e-3
    assert abs(coarse.divergence_speed_m_s - sweep.divergence_speed_m_s) < 1e-3


def test_tracked_crossing_about_the_deflected_wing():
    """about="static" with a 20 N dead tip load: the crossing equals a 0.02 m/s dense-grid one."""
    doc = tomllib.loads(HALE.read_text())
    doc["loads"] = [{"name": "tip", "member": "wing", "node": 17, "force_N": [0.0, 0.0, 20.0], "follower": False}]
    system = fb.System(fb.parse_aircraft(doc, source="hale + 20 N"))
    res = fb.flutter(system, np.arange(20.0, 27.01, 1.0), about="static")
    speed = res.flutter_speed_m_s
    assert 22.0 < speed < 26.0 and not res.unstable_at_lowest_speed
    fl = res.flutter
    # the state at the crossing is the static equilibrium there
    assert abs(fl.inputs[system.layout.u_wind][0] + speed) < 1e-12
    assert np.abs(system.residual(np.zeros_like(fl.state), fl.state, fl.inputs)).max() < 1e-6
    states = {}

    def x_of(U):
        u = res.inputs[0].copy()
        u[system.layout.u_wind] = [-U, 0.0, 0.0]
        states[U] = fb.solve_static(system, u=u, x0=fl.state).x
        return states[U]

    def u_of(U):
        u = res.inputs[0].copy()
        u[system.layout.u_wind] = [-U, 0.0, 0.0]
        return u

    fine = np.round(np.arange(np.floor(speed * 10) / 10 - 0.04, np.floor(speed * 10) / 10 + 0.141, 0.02), 4)
    assert abs(speed - dense_crossing(system, u_of, fine, True, x_of)) < 2e-3


def test_a_sweep_above_the_flutter_speed_says_so(hale, sweep):
    """The issue's case: 34..45 m/s must not report 34 m/s as the flutter speed."""
    res = fb.flutter(hale, np.linspace(34, 45, 12))
    assert res.flutter_speed_m_s is None and res.flutter_frequency_rad_s is None
    lam = res.unstable_at_lowest_speed[0]
    assert lam.real > 0 and 15 < lam.imag < 25  # the flutter root, already unstable
    assert res.divergence_speed_m_s == pytest.approx(sweep.divergence_speed_m_s, abs=1e-3)  # real roots were stable
    assert "UNSTABLE at the lowest speed 34" in res.summary()
    ext = fb.flutter(hale, np.linspace(34, 45, 12), extend=True)
    assert ext.extended_from_m_s == 34.0 and ext.speeds_m_s[0] < sweep.flutter_speed_m_s
    assert not ext.unstable_at_lowest_speed
    assert ext.flutter_speed_m_s == pytest.approx(sweep.flutter_speed_m_s, abs=1e-3)


def test_cli_exit_code_for_a_sweep_above_the_flutter_speed():
    out = subprocess.run([sys.executable, "-m", "flexbeam.cli", "flutter", str(HALE), "--speeds", "34:45:12"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 5, out.stderr
    assert "already unstable at the lowest speed 34 m/s" in out.stderr and "--extend" in out.stderr
    assert "0.707" in out.stderr  # the unstable root is named
    assert "34.000" not in out.stdout


def test_roots_outside_the_disk_are_followed_or_the_window_is_widened(hale, sweep):
    """A window too small for the flutter root: between the radius and the guard radius
    (max_frequency = 15 1/s, the root near 22 rad/s) it is followed as a structural root of the
    guard band; beyond the guard radius (5 1/s) it is unstable at the highest speed outside
    the followed set, and the sweep widens the window and follows it.  Either way the answer
    is the default sweep's, never "no flutter"."""
    band = fb.flutter(hale, np.linspace(20, 45, 6), max_frequency=15.0)
    assert band.window.radius_rad_s == 15.0 and not band.window.extensions and not band.warnings
    wide = fb.flutter(hale, np.linspace(20, 45, 6), max_frequency=5.0)
    assert wide.window.initial_radius_rad_s == 5.0 and len(wide.window.extensions) == 1
    assert wide.window.radius_rad_s > abs(wide.flutter.eigenvalue) and "widened from 5 to" in wide.summary()
    assert "unstable root(s) outside the followed set at 45 m/s" in wide.window.extensions[0]
    for res in (band, wide):
        assert res.method == "fast"
        assert abs(res.flutter_speed_m_s - sweep.flutter_speed_m_s) < 1e-3
        assert abs(res.divergence_speed_m_s - sweep.divergence_speed_m_s) < 1e-3


def test_a_window_that_cannot_be_widened_enough_is_an_error(hale, monkeypatch):
    """With no widening allowed (MAX_EXTENSIONS = 0) the sweep fails with FlutterWindowError
    (a ConvergenceError: exit code 3 of the command) and says what to give, instead of a
    warning beside a null answer."""
    import sys as _sys

    from flexbeam.cli import main

    mod = _sys.modules["flexbeam.analysis.flutter"]
    monkeypatch.setattr(mod, "MAX_EXTENSIONS", 0)
    with pytest.raises(mod.FlutterWindowError, match=r"give max_frequency \(--max-frequency\) above"):
        fb.flutter(hale, np.linspace(20, 45, 6), max_frequency=5.0)
    assert issubclass(mod.FlutterWindowError, fb.ConvergenceError)
    assert main(["flutter", str(HALE), "--speeds", "20:45:6", "--max-frequency", "5", "--json"]) == 3


def test_crossing_solver_on_a_known_function():
    """Illinois secant: Re lambda(U) = (U - 3.3)(1 + 0.1 U) is zero at 3.3 exactly."""
    calls = []

    def evaluate(U, guess, ref):
        calls.append(U)
        return complex((U - 3.3) * (1 + 0.1 * U), 5.0 + U), ref

    v = np.ones(1)
    U, lam, it = locate_crossing(evaluate, 1.0, evaluate(1.0, 0, v)[0], v, 7.0, evaluate(7.0, 0, v)[0], v)
    assert abs(U - 3.3) < 1e-3 and abs(lam.imag - 8.3) < 1e-2 and it < 20


def test_vg_plot_is_drawn(sweep, tmp_path):
    pytest.importorskip("matplotlib")
    from flexbeam.analysis.flutter_plot import plot_vg

    path = tmp_path / "vg.png"
    fig = plot_vg(sweep, str(path))
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    ag, af, ar = fig.axes
    assert ag.get_xlabel() == "" and ar.get_xlabel().startswith("airspeed")
    # the flutter point is marked at zero damping and at the flutter frequency, divergence at Re = 0
    def marked(ax, x, y):
        return any(len(l.get_xdata()) == 1 and abs(l.get_xdata()[0] - x) < 1e-9 and abs(l.get_ydata()[0] - y) < 1e-9
                   for l in ax.get_lines())
    assert marked(ag, sweep.flutter_speed_m_s, 0.0)
    assert marked(af, sweep.flutter_speed_m_s, sweep.flutter_frequency_rad_s)
    assert marked(ar, sweep.divergence_speed_m_s, 0.0)
    assert len([l for l in ag.get_lines() if len(l.get_xdata()) == 26]) >= 3  # branches over the sweep


def test_cli_plot_and_json_with_branches(tmp_path):
    png = tmp_path / "vg.png"
    out = subprocess.run([sys.executable, "-m", "flexbeam.cli", "flutter", str(HALE), "--speeds", "28:40:7",
                          "--json", "--plot", str(png)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert abs(data["flutter_speed_m_s"] / 32.21 - 1) < 0.03
    assert data["branches"] and {"label", "speeds_m_s", "real", "imag"} <= set(data["branches"][0])
    assert {c["kind"] for c in data["crossings"]} == {"flutter", "divergence"}
    assert png.stat().st_size > 10_000


def test_repr_is_short_and_has_the_numbers(sweep):
    text = repr(sweep)
    assert len(text) < 600 and len(text.splitlines()) <= 6
    assert f"{sweep.flutter_speed_m_s:.3f}" in text and f"{sweep.flutter_frequency_rad_s:.3f}" in text
    assert f"{sweep.divergence_speed_m_s:.3f}" in text
    assert "26 speeds 20..45 m/s" in text and f"{len(sweep.branches)} branches" in text
    assert str(sweep) == text
    for item in (sweep.branches[sweep.flutter.branch], sweep.flutter):
        assert len(repr(item)) < 160
    assert "torsion" in repr(sweep.branches[sweep.flutter.branch]) or "bending" in repr(sweep.branches[sweep.flutter.branch])
    assert f"{sweep.flutter_speed_m_s:.3f} m/s" in repr(sweep.flutter)


def test_lost_correlation_halves_the_step_and_never_gives_a_wrong_answer(hale, monkeypatch):
    """With the correlation switched off (no root may continue a branch) every unstable root is
    'born' unstable: the step before it is halved (3 levels at most) and the sweep reports no
    flutter speed and a warning rather than a grid speed."""
    import flexbeam.analysis.flutter_track as ft

    monkeypatch.setattr(ft, "MIN_MAC", 1.01)
    res = fb.flutter(hale, [30.0, 34.0])
    assert res.flutter_speed_m_s is None
    assert any("already unstable" in w for w in res.warnings)
    # 34 is split at 32 (stable, kept), then 33, 32.5 and 33.5 (three levels at most, then kept)
    assert np.allclose(res.speeds_m_s, [30.0, 32.0, 32.5, 33.0, 33.5, 34.0])


def _dense_pencil_roots(system, U, vectors=False, limit=60.0):
    """All finite roots of the full pencil at U about the undeformed wing below ``limit``, from
    QZ on the pencil equilibrated by the typical magnitudes (same roots, more digits for the
    small ones)."""
    L = system.layout
    u = system.default_inputs()
    u[L.u_density] = 0.0889
    u[L.u_wind] = [-U, 0.0, 0.0]
    x = system.initial_state()
    xs, rs = system.scales(u)
    J = (system.jacobian(np.zeros_like(x), x, u).toarray() * xs[None, :]) / rs[:, None]
    M = (-system.rate_jacobian(u).toarray() * xs[None, :]) / rs[:, None]
    if not vectors:
        lam = sla.eig(J, M, right=False)
        return lam[np.isfinite(lam) & (np.abs(lam) < limit)]
    lam, vec = sla.eig(J, M)
    ok = np.isfinite(lam) & (np.abs(lam) < limit) & (lam.imag >= -1e-9)
    return lam[ok], vec[:, ok] * xs[:, None]


def test_fast_tracking_equals_the_dense_spectrum(hale, sweep):
    """The fast path (roots followed one by one) against the dense QZ spectrum of the whole
    pencil: every followed root is a root of the pencil to 1e-8 (relative) at every speed; at
    four speeds every root below the guard radius (twice the window's) that is not an inflow
    root (vector mostly structural, no gust-lag component) is followed; and the crossings equal
    those of method="full" (every root below the guard radius at every speed) to 1e-3 m/s."""
    system = fb.System(hale)
    L = system.layout
    assert sweep.method == "fast" and not sweep.warnings
    guard = sweep.window.guard_rad_s
    assert 120 < guard < 130  # 4 x the 1st chordwise bending, 31.7 rad/s
    for U, roots in zip(sweep.speeds_m_s, sweep.eigenvalues):
        dense = _dense_pencil_roots(system, U, limit=guard)
        for lam in roots:
            assert np.min(np.abs(dense - lam)) <= 1e-8 * max(1.0, abs(lam)), (U, lam)
    gust = L.gust_vars().ravel()
    for U in (20.0, 32.0, 38.0, 45.0):
        i = int(np.argmin(np.abs(sweep.speeds_m_s - U)))
        lam, vec = _dense_pencil_roots(system, U, vectors=True, limit=guard)
        for j in range(len(lam)):
            v = vec[:, j]
            if np.linalg.norm(v[gust] / system.scales(sweep.inputs[i])[0][gust]) > 1e-6 * np.linalg.norm(
                    v / system.scales(sweep.inputs[i])[0]):
                continue  # a gust-lag root: its block is decoupled, the fast path leaves it out
            *_, V, W, _D = L.split(v)
            struct = np.sum(np.abs(V) ** 2) + np.sum(np.abs(W) ** 2)
            if struct > np.sum(np.abs(L.inflow(v)) ** 2):  # not an inflow root: must be followed
                assert np.min(np.abs(sweep.eigenvalues[i] - lam[j])) <= 1e-8 * max(1.0, abs(lam[j])), (U, lam[j])
    full = fb.flutter(hale, np.linspace(20, 45, 26), method="full")
    assert full.method == "full"
    assert abs(full.flutter_speed_m_s - sweep.flutter_speed_m_s) < 1e-3
    assert abs(full.divergence_speed_m_s - sweep.divergence_speed_m_s) < 1e-3
    assert abs(full.flutter_frequency_rad_s - sweep.flutter_frequency_rad_s) < 1e-3
    # the full path's non-inflow branches are the fast path's
    for b in (b for b in full.branches if b.label != "inflow"):
        fast = [f for f in sweep.branches if len(f.speeds_m_s) == len(b.speeds_m_s)
                and np.all(np.abs(f.eigenvalues - b.eigenvalues) <= 1e-8 * np.maximum(1.0, np.abs(b.eigenvalues)))]
        assert len(fast) == 1, b


def test_an_unfollowed_unstable_root_is_caught_by_the_guard(hale, sweep, monkeypatch):
    """If the fast path did not follow the flutter root (here: told not to follow roots of
    15..30 rad/s), the check at the highest speed finds an unstable root that no branch
    explains, and the sweep is recomputed with every root in the disk: the same answer."""
    import sys as _sys

    mod = _sys.modules["flexbeam.analysis.flutter"]
    orig = mod.is_tracked
    monkeypatch.setattr(mod, "is_tracked", lambda lam, share: orig(lam, share) and not 15 < abs(lam.imag) < 30)
    res = fb.flutter(hale, np.linspace(20, 45, 26))
    assert res.method == "full" and any("were not followed" in w and "recomputed" in w for w in res.warnings)
    assert abs(res.flutter_speed_m_s - sweep.flutter_speed_m_s) < 1e-3
    assert abs(res.divergence_speed_m_s - sweep.divergence_speed_m_s) < 1e-3
    # likewise the divergence root (real, through zero)
    monkeypatch.setattr(mod, "is_tracked", lambda lam, share: orig(lam, share) and not abs(lam) < 1.0)
    res = fb.flutter(hale, np.linspace(20, 45, 26))
    assert res.method == "full" and abs(res.divergence_speed_m_s - sweep.divergence_speed_m_s) < 1e-3


def test_sign_of_the_determinant_and_of_the_real_roots():
    """_det_sign against numpy's slogdet; _real_sign counts the positive real roots."""
    import sys as _sys

    import scipy.sparse as sp

    mod = _sys.modules["flexbeam.analysis.flutter"]
    rng = np.random.default_rng(3)
    for n in (5, 40, 200):
        A = sp.random(n, n, density=0.05, random_state=rng) + sp.diags(rng.standard_normal(n))
        assert mod._det_sign(A) == int(np.linalg.slogdet(A.toarray())[0])
    assert mod._real_sign(np.array([-1.0, 2.0, 1 + 3j, 0.5])) == 1
    assert mod._real_sign(np.array([-1.0, 2.0 + 0j, -1 - 3j])) == -1


def test_a_root_that_does_not_converge_falls_back_to_the_disk(hale, sweep, monkeypatch):
    """When a local search does not converge, that speed's whole disk is computed instead
    (here forced at every speed): the same crossings, and every root of the normal sweep (the
    disk may add cluster roots that have grown past 1 % structural, which the local searches
    did not meet)."""
    import sys as _sys

    mod = _sys.modules["flexbeam.analysis.flutter"]
    orig = mod.follow_root
    monkeypatch.setattr(mod, "follow_root", lambda *a, **k: orig(*a, **k)[:4] + (False,))
    res = fb.flutter(hale, np.linspace(20, 45, 26))
    assert res.method == "fast" and not res.warnings
    assert abs(res.flutter_speed_m_s - sweep.flutter_speed_m_s) < 1e-3
    assert abs(res.divergence_speed_m_s - sweep.divergence_speed_m_s) < 1e-3
    for a, b in zip(res.eigenvalues, sweep.eigenvalues):
        assert all(np.min(np.abs(a - lam)) <= 1e-8 * max(1.0, abs(lam)) for lam in b)


def test_the_pencil_is_a_quadratic_in_the_airspeed_about_the_undeformed_wing(hale):
    """The fast path's pencil at a speed from J0 + U J1 + U^2 J2 (three linearisations): equal
    to the linearisation at speeds that are not sample points (inside and outside the range)
    to round-off; stored zeros outside the pattern are dropped, a nonzero outside it is an
    error."""
    import sys as _sys

    import scipy.sparse as sp

    mod = _sys.modules["flexbeam.analysis.flutter"]
    system = fb.System(hale)
    sw = mod._Sweep(system, system.default_inputs(), hale.flight.density, "undeformed")
    x0 = system.initial_state()
    first = sw.linearise(20.0, x0)
    xs, rs = system.scales(first[1])
    sc = (xs[sw.keep_x], rs[sw.keep_r])
    sw.pencil(first[2], first[3])
    assert sw.quadratic(np.linspace(20, 45, 26), first, sc)
    for U in (23.3, 37.9, 52.0):
        _x, _u, J, M = sw.linearise(U, x0)
        Jr, Mr = sw.pencil(J, M)
        p = sw.pencil_at(U)
        for A, B in ((p.J, Jr), (p.M, Mr)):
            assert abs(A - B).max() <= 1e-13 * abs(B).max(), U
        v = np.random.default_rng(1).standard_normal(p.n)
        assert np.allclose(p.J_times(v), Jr @ v, rtol=0, atol=1e-12 * abs(Jr).max() * np.abs(v).sum())
    tpl = sw.poly[0]
    with pytest.raises(ValueError, match="outside the pencil's pattern"):
        tpl.data_of(sp.csc_matrix(np.ones((tpl.n, tpl.n))))
    # about the deflected wing the state depends on the speed: every speed is linearised
    sw2 = mod._Sweep(system, system.default_inputs(), hale.flight.density, "static")
    assert not sw2.quadratic(np.linspace(20, 45, 26), first, sc) and sw2.poly is None


def test_a_pencil_that_is_not_quadratic_in_the_airspeed_is_linearised_at_every_speed(hale, sweep, monkeypatch):
    """If J(U) were not a quadratic in U (here: a U^3 term added to one entry), the check at
    the two extra speeds refuses the interpolation and the sweep linearises every speed; a
    tiny U^3 term gives the same crossings as the normal sweep."""
    import sys as _sys

    mod = _sys.modules["flexbeam.analysis.flutter"]
    orig = mod._Sweep.linearise
    used = []

    def cubic(self, U, x0):
        x, u, J, M = orig(self, U, x0)
        J = J.tolil()
        J[0, 0] += 1e-9 * U ** 3
        return x, u, J.tocsc(), M

    orig_q = mod._Sweep.quadratic

    def spy(self, *a):
        used.append(orig_q(self, *a))
        return used[-1]

    monkeypatch.setattr(mod._Sweep, "linearise", cubic)
    monkeypatch.setattr(mod._Sweep, "quadratic", spy)
    res = fb.flutter(hale, np.linspace(20, 45, 26))
    assert used == [False] and res.method == "fast" and not res.warnings
    assert abs(res.flutter_speed_m_s - sweep.flutter_speed_m_s) < 1e-3
    assert abs(res.divergence_speed_m_s - sweep.divergence_speed_m_s) < 1e-3
