"""The flutter sweep's followed set: a window from the wing's own modes, and no mode missed.

References
----------
- Goland (1945), "The flutter of a uniform cantilever wing", J. Appl. Mech. 12(4) [G45]: the
  Goland wing (examples/goland_wing.toml) flutters at 137.2 m/s and 70.7 rad/s in sea-level
  air (Theodorsen strip theory).  Tolerance 3 % on both: strip theory with Peters' inflow
  (6 states) and 16 intrinsic beam elements against Goland's modal solution with
  Theodorsen's function (the tolerance of the HALE wing's comparison with [PHC01]).
- The HALE wing's in-vacuo frequencies [PHC01] (analytic, docs/references.md): 2nd flatwise
  14.056, 1st torsion 31.046, 1st chordwise 31.718 rad/s; 16 elements give them within 0.4 %.
- The hump-mode wing (tests/data/hump_wing.toml) is constructed; its reference is
  method="full" (every root below the guard radius at every speed).
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import flexbeam as fb
from flexbeam.analysis.flutter_window import WINDOW_FACTOR, reference_modes, structural_window

ROOT = Path(__file__).resolve().parents[2]
GOLAND = ROOT / "examples" / "goland_wing.toml"
HUMP = ROOT / "tests" / "data" / "hump_wing.toml"
HALE = ROOT / "examples" / "hale_wing.toml"


@pytest.fixture(scope="module")
def goland():
    return fb.System(fb.load_aircraft(GOLAND))


@pytest.fixture(scope="module")
def goland_sweep(goland):
    return fb.flutter(goland, np.linspace(100, 180, 17))


@pytest.fixture(scope="module")
def hump():
    return fb.System(fb.load_aircraft(HUMP))


def same_crossings(a, b, tol=1e-3):
    """The two results' crossings (kind, direction) and speeds agree to ``tol`` m/s."""
    assert [(c.kind, c.destabilising) for c in a.crossings] == [(c.kind, c.destabilising) for c in b.crossings]
    for ca, cb in zip(a.crossings, b.crossings):
        assert abs(ca.speed_m_s - cb.speed_m_s) < tol
        assert abs(ca.frequency_rad_s - cb.frequency_rad_s) < tol


def test_reference_modes_of_the_hale_wing_give_the_window():
    """The window's reference modes are the wing's in-vacuo modes, classified by kind: the HALE
    wing's analytic 14.056, 31.046, 31.718 rad/s within 0.5 %; R = 2 x the highest."""
    system = fb.System(fb.load_aircraft(HALE))
    ref = reference_modes(system)
    assert set(ref) == {"2nd flatwise bending", "1st torsion", "1st chordwise bending"}
    for name, exact in (("2nd flatwise bending", 14.056), ("1st torsion", 31.046), ("1st chordwise bending", 31.718)):
        assert abs(ref[name] / exact - 1) < 5e-3, name
    w = structural_window(system)
    assert w.source == "structure" and w.radius_rad_s == pytest.approx(WINDOW_FACTOR * ref["1st chordwise bending"])
    assert w.guard_rad_s == pytest.approx(2 * w.radius_rad_s)
    # the same frequencies as the modal analysis of the structure alone
    md = fb.modes(system, n=6)
    for name, f in ref.items():
        assert min(abs(m.frequency_rad_s - f) for m in md.modes) <= 1e-6 * f, name


def test_goland_wing_with_default_settings_against_goland_1945(goland, goland_sweep):
    """[G45]: 137.2 m/s and 70.7 rad/s (3 %).  The default window comes from the wing's modes
    (first torsion 95.7 rad/s, above the fixed 60 1/s of earlier releases, which reported no
    flutter here) and nothing needed widening."""
    res = goland_sweep
    assert res.method == "fast" and not res.warnings and not res.window.extensions
    assert abs(res.flutter_speed_m_s / 137.2 - 1) < 0.03
    assert abs(res.flutter_frequency_rad_s / 70.7 - 1) < 0.03
    assert res.divergence_speed_m_s is None and not res.unstable_at_lowest_speed
    ref = res.window.reference_rad_s
    assert 90 < ref["1st torsion"] < 100 and res.window.radius_rad_s == pytest.approx(2 * max(ref.values()))


def test_goland_wing_fast_equals_full(goland, goland_sweep):
    """Default settings, both methods: the same crossings to 1e-3 m/s."""
    full = fb.flutter(goland, np.linspace(100, 180, 17), method="full")
    assert full.method == "full"
    same_crossings(goland_sweep, full)


def test_goland_wing_with_a_window_below_its_flutter_mode_is_widened(goland, goland_sweep):
    """max_frequency = 30 1/s (guard 60): the flutter root (near 70 rad/s) is outside the
    followed set and unstable at 180 m/s; the window is widened and the answer is the same."""
    res = fb.flutter(goland, np.linspace(100, 180, 17), max_frequency=30.0)
    assert res.window.extensions and res.window.radius_rad_s > 70.0
    assert abs(res.flutter_speed_m_s - goland_sweep.flutter_speed_m_s) < 1e-3


def test_a_hump_mode_inside_the_range_is_found(hump):
    """The constructed hump: the bending root goes unstable near 131 m/s and stable again near
    361 m/s at about 97 rad/s, stable at both ends of the sweep (so the end checks alone cannot
    see it).  Default settings, fast and full: both crossings, and the divergence, agree to
    1e-3 m/s; the flutter speed is the hump's onset."""
    speeds = np.linspace(80, 420, 35)
    fast = fb.flutter(hump, speeds)
    full = fb.flutter(hump, speeds, method="full")
    assert fast.method == "fast" and not fast.warnings and full.method == "full"
    same_crossings(fast, full)
    on, off = [c for c in fast.crossings if c.kind == "flutter"]
    assert on.destabilising and not off.destabilising and on.branch == off.branch
    assert 125 < on.speed_m_s < 140 and 350 < off.speed_m_s < 370 and 90 < on.frequency_rad_s < 105
    assert fast.flutter_speed_m_s == on.speed_m_s and 270 < fast.divergence_speed_m_s < 285
    b = fast.branches[on.branch]
    assert b.eigenvalues[0].real < 0 and b.eigenvalues[-1].real < 0  # stable at both ends
    # with the fixed 60 1/s of earlier releases the mode (about 98 rad/s) is outside the disk
    # but inside the guard band (structural roots below 120 1/s): followed, the same crossings
    old = fb.flutter(hump, speeds, max_frequency=60.0)
    assert abs(fast.branches[on.branch].eigenvalues[0]) > 60.0
    same_crossings(old, full)


def test_cli_goland_default_settings():
    """The issue's command: exit code 0, the flutter speed, and what the window covers."""
    out = subprocess.run([sys.executable, "-m", "flexbeam.cli", "flutter", str(GOLAND), "--speeds", "100:180:17"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "flutter speed     136." in out.stdout
    assert "followed roots" in out.stdout and "2 x the 1st chordwise bending" in out.stdout
    js = subprocess.run([sys.executable, "-m", "flexbeam.cli", "flutter", str(GOLAND), "--speeds", "100:180:9",
                         "--json"], capture_output=True, text=True, timeout=300)
    data = json.loads(js.stdout)
    assert data["window"]["source"] == "structure" and data["window"]["guard_rad_s"] > 1000
    assert abs(data["flutter_speed_m_s"] / 137.2 - 1) < 0.03


def test_a_pitched_flexible_wing_about_its_static_equilibrium():
    """The HALE wing at a root angle of 0.02 rad, about its static aeroelastic equilibrium (the
    issue's tunnel case: the deflection grows with the speed, and a root goes unstable and
    stable again inside the range): fast and full give the same crossings to 1e-3 m/s."""
    import tomllib

    doc = tomllib.loads(HALE.read_text())
    doc["boundary"]["root_angle_rad"] = 0.02
    system = fb.System(fb.parse_aircraft(doc, "HALE wing at 0.02 rad"))
    speeds = np.linspace(15, 35, 21)  # 1 m/s: on a 2 m/s grid a branch is lost and check 3 recomputes
    fast = fb.flutter(system, speeds, about="static")
    full = fb.flutter(system, speeds, about="static", method="full")
    assert fast.method == "fast" and not fast.warnings
    same_crossings(fast, full)
    on, off = [c for c in fast.crossings if c.kind == "flutter"]
    assert on.destabilising and not off.destabilising and on.speed_m_s < off.speed_m_s
