"""The dynamic-stall model against oscillating NACA 0012 experiments (McAlister et al. 1982).

Source: K. W. McAlister, S. L. Pucci, W. J. McCroskey, L. W. Carr, NASA TM-84245 (1982),
[MPMC82] in docs/references.md: a NACA 0012 of 0.61 m chord pitching about its quarter chord at
M = 0.3 (Re ~ 4e6).  Its cl, cm loops, digitised point by point (tests/data/mpmc82_frame_*.csv,
each file's header gives the frame and the transcription), are compared with
:func:`flexbeam.aero.oscillating.oscillate_section`: one strip of flexbeam's strip model, Peters'
8-state inflow as the attached-flow lag, apparent mass, and the Beddoes-Leishman type model of
flexbeam.aero.stall with its default (not fitted) time constants.

The static input is the experiment's own: the quasi-static loops of frames 12102 and 12020
(k = 0.001, the same tunnel and Mach number) to 28 deg, upstroke branch, sampled at fixed
angles; the built-in Sheldahl & Klimas NACA 0012 beyond (:func:`quasi_static_table`).  So the
comparison isolates the dynamic model from the difference between static data sets (the
built-in, Re = 2e6 and incompressible, stalls at Cl = 1.22 and 13 deg against the tunnel's 1.39
and 13.5 deg; test_builtin_naca0012_against_the_tunnels_static_data).

Frames: 10221 (5 + 5 sin, k = 0.099: attached), 10208 (10 + 4.9 sin, k = 0.099: light stall),
10022 (12 + 9.9 sin, k = 0.098: deep stall).  Tolerances are stated per quantity; they are what
the model achieves with a margin, not what one would wish: it has no leading-edge vortex, so
in deep stall it underpredicts the lift peak and misses the moment stall, and it does not
reproduce the slow reattachment (the low lift of the downstrokes) -- docs/stall.md.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flexbeam.aero.airfoils import AirfoilTable, naca0012_sk1981
from flexbeam.aero.inflow import peters_matrices
from flexbeam.aero.oscillating import PitchOscillation, oscillate_section
from flexbeam.aero.stall import DynamicStall

DATA = Path(__file__).resolve().parents[1] / "data"
FRAMES = {10221: (5.0, 5.0, 0.099), 10208: (10.0, 4.9, 0.099), 10022: (12.0, 9.9, 0.098)}
"""Frame: mean (deg), amplitude (deg), reduced frequency k = omega b / U."""
U_M_S, B_M = 102.0, 0.305  # M = 0.3 in the tunnel; c = 0.61 m


def read_frame(frame: int) -> dict[str, np.ndarray]:
    """The digitised points of a frame: {"cl"|"cm"|"cd": (n, 2) [alpha_deg, value]} in the
    digitiser's order (round the loop: upstroke, then downstroke)."""
    out: dict[str, list] = {}
    for line in (DATA / f"mpmc82_frame_{frame}.csv").read_text().splitlines():
        if line.startswith("#") or line.startswith("coefficient"):
            continue
        c, a, v = line.split(",")
        out.setdefault(c, []).append((float(a), float(v)))
    return {k: np.array(v) for k, v in out.items()}


def _upstroke(points: np.ndarray) -> np.ndarray:
    return points[: int(np.argmax(points[:, 0])) + 1]


QS_NODES_DEG = np.array([0, 2, 4, 6, 8, 10, 11, 12, 13, 13.5, 14, 14.5, 15, 16, 17, 18, 20, 22, 24, 26, 28.0])


def quasi_static_table() -> AirfoilTable:
    """The tunnel's static NACA 0012: the upstrokes of frames 12102 (to 13.4 deg) and 12020
    (beyond) interpolated at :data:`QS_NODES_DEG`, Cl and Cm zero at 0 deg (the section is
    symmetric; the digitised loop is offset by -0.03), mirrored; the built-in Sheldahl & Klimas
    table from 30 deg on."""
    a, b = read_frame(12102), read_frame(12020)
    cols = []
    for c in ("cl", "cd", "cm"):
        ua, ub = _upstroke(a[c]), _upstroke(b[c])
        pts = np.vstack([ua[ua[:, 0] <= 13.4], ub[ub[:, 0] > 13.4]])
        pts = pts[np.argsort(pts[:, 0])]
        cols.append(np.interp(QS_NODES_DEG, pts[:, 0], pts[:, 1]))
    cl, cd, cm = cols
    cl[0] = cm[0] = 0.0
    sk = naca0012_sk1981()
    hi = sk.alpha >= np.radians(30.0) - 1e-9
    half = [np.concatenate([np.radians(QS_NODES_DEG), sk.alpha[hi]]), np.concatenate([cl, sk.Cl[hi]]),
            np.concatenate([cd, sk.Cd[hi]]), np.concatenate([cm, sk.Cm[hi]])]
    mirror = lambda y, s: np.concatenate([s * y[:0:-1], y])  # noqa: E731
    return AirfoilTable(mirror(half[0], -1), mirror(half[1], -1), mirror(half[2], 1), mirror(half[3], -1),
                        "McAlister et al. 1982 quasi-static (k = 0.001) to 28 deg, Sheldahl & Klimas beyond")


def run(frame: int, table: AirfoilTable, stall: DynamicStall | None):
    """The model's last cycle for a frame."""
    mean, amp, k = FRAMES[frame]
    return oscillate_section(table, PitchOscillation(np.radians(mean), np.radians(amp), k, U_M_S, B_M), stall)


def model_branches(alpha_deg: np.ndarray, y: np.ndarray):
    """(upstroke, downstroke) of a model loop, each (alpha increasing, value)."""
    i, j = int(np.argmax(alpha_deg)), int(np.argmin(alpha_deg))
    n = len(alpha_deg)
    up = np.arange(j, i + 1) if j < i else np.r_[np.arange(j, n), np.arange(0, i + 1)]
    dn = np.arange(i, j + 1) if i < j else np.r_[np.arange(i, n), np.arange(0, j + 1)]
    return (alpha_deg[up], y[up]), (alpha_deg[dn][::-1], y[dn][::-1])


def loop_rms(points: np.ndarray, alpha_deg: np.ndarray, y: np.ndarray) -> float:
    """RMS difference between measured points and the model loop, each measured point against
    the model's branch (upstroke or downstroke) at its angle."""
    i = int(np.argmax(points[:, 0]))
    (ua, uy), (da, dy) = model_branches(alpha_deg, y)
    e = np.concatenate([np.interp(points[: i + 1, 0], ua, uy) - points[: i + 1, 1],
                        np.interp(points[i:, 0], da, dy) - points[i:, 1]])
    return float(np.sqrt(np.mean(e * e)))


def loop_area(alpha_deg: np.ndarray, y: np.ndarray) -> float:
    """The loop integral of y d(alpha), alpha in rad (positive: the upstroke above)."""
    a = np.radians(np.r_[alpha_deg, alpha_deg[:1]])
    return float(np.trapezoid(np.r_[y, y[:1]], a))


@pytest.fixture(scope="module")
def qs_table():
    return quasi_static_table()


def test_driver_reproduces_theodorsen_in_attached_flow():
    """The 2D driver itself: a 0.5 deg pitch oscillation about the quarter chord at k = 0.1
    gives the lift of Theodorsen's theory with Peters' C(k) and the table's slope,
    Cl / alpha = Cl_a [C(k) (1 + i k) + i k / 2 - k^2 / 4] ([T35], a = -1/2), to 0.2 % in
    amplitude and 0.002 rad in phase (it is 2e-5 and 1e-4: the drag, the 3-cycle start-up)."""
    tab = naca0012_sk1981()
    k, amp = 0.1, np.radians(0.5)
    loop = oscillate_section(tab, PitchOscillation(0.0, amp, k, U_M_S, B_M), None, points_per_cycle=721)
    w = 2 * np.pi / (loop.t_s[-1] - loop.t_s[0])
    t = loop.t_s[:-1]
    c1 = 2 * np.mean(loop.Cl[:-1] * np.exp(-1j * w * t))  # first harmonic, Cl = Re(c1 e^{i w t})
    C = peters_matrices(8).lift_deficiency(k)
    expected = tab.lift_slope() * (C * (1 + 1j * k) + 0.5j * k - 0.25 * k * k) * amp / 1j  # sin input
    assert abs(abs(c1) / abs(expected) - 1) < 0.002
    assert abs(np.angle(c1 / expected)) < 0.002


def test_builtin_naca0012_against_the_tunnels_static_data(qs_table):
    """Two published static NACA 0012 data sets: Sheldahl & Klimas' Re = 2e6 table (the
    built-in) and McAlister et al.'s quasi-static loops (M = 0.3, Re ~ 4e6).  Attached slope
    within 6 %, stall angle within 1 deg, Cl max within 15 % (the built-in lower: half the
    Reynolds number), the moment break (first Cm below -0.03) within 1.5 deg."""
    sk = naca0012_sk1981()
    assert abs(sk.lift_slope() / qs_table.lift_slope() - 1) < 0.06
    assert abs(np.degrees(sk.stall_alpha() - qs_table.stall_alpha())) < 1.0
    grid = np.radians(np.linspace(0, 25, 501))
    (cl_sk, _, cm_sk), _ = sk.evaluate(grid)
    (cl_qs, _, cm_qs), _ = qs_table.evaluate(grid)
    assert 0.85 < cl_sk.max() / cl_qs.max() < 1.0
    brk = lambda cm: np.degrees(grid[int(np.argmax(cm < -0.03))])  # noqa: E731
    assert abs(brk(cm_sk) - brk(cm_qs)) < 1.5


def test_attached_frame_10221(qs_table):
    """5 + 5 sin, k = 0.099 (to 10 deg: attached): the model does nothing (the same loop as
    the table alone, 1e-6), and the loop is the measured one within RMS 0.07 in Cl and 0.01 in
    Cm; its peak Cl within 12 % (the model's 1.02 against 1.12: the linear unsteady
    aerodynamics, not stall, is 9 % low here)."""
    d = read_frame(10221)
    bl, tab = run(10221, qs_table, DynamicStall()), run(10221, qs_table, None)
    assert np.abs(bl.Cl - tab.Cl).max() < 1e-6 and np.abs(bl.Cm - tab.Cm).max() < 1e-6
    a = np.degrees(bl.alpha_rad)
    assert loop_rms(d["cl"], a, bl.Cl) < 0.07
    assert loop_rms(d["cm"], a, bl.Cm) < 0.01
    assert abs(bl.Cl.max() / d["cl"][:, 1].max() - 1) < 0.12


def test_light_stall_frame_10208(qs_table):
    """10 + 4.9 sin, k = 0.099 (to 14.9 deg, just past the static stall at 13.5): Cl max
    within 10 % of the measured 1.53 (the model 1.44, above the table alone, 1.39: delayed
    separation), at the measured angle within 0.5 deg; the loop's RMS Cl error below 0.17 and
    below the table alone's.  Cm: RMS below 0.045 (the measured moment stall at the top, to
    -0.08, is not reproduced: the model's stays above -0.02)."""
    d = read_frame(10208)
    bl, tab = run(10208, qs_table, DynamicStall()), run(10208, qs_table, None)
    a = np.degrees(bl.alpha_rad)
    meas = d["cl"]
    i = int(np.argmax(meas[:, 1]))
    assert abs(bl.Cl.max() / meas[i, 1] - 1) < 0.10 and bl.Cl.max() > tab.Cl.max() + 0.03
    assert abs(a[np.argmax(bl.Cl)] - meas[i, 0]) < 0.5
    e_bl, e_tab = loop_rms(meas, a, bl.Cl), loop_rms(meas, a, tab.Cl)
    assert e_bl < 0.17 and e_bl < e_tab
    assert loop_rms(d["cm"], a, bl.Cm) < 0.045
    assert bl.Cm.min() > -0.02  # the documented miss: no moment stall


def test_deep_stall_frame_10022(qs_table):
    """12 + 9.9 sin, k = 0.098 (to 21.9 deg): Cl max underpredicted (no vortex lift) but within
    20 % of the measured 1.89 (the model 1.61, the table alone 1.41), lift stall (the angle of
    Cl max) within 2.5 deg of the measured 19.2 deg; the loop's RMS Cl error below 0.30 and
    below 0.6 of the table alone's (0.51); the lift loop clockwise (area > 0) like the
    measured one, at least a third of its area.  Cm: the measured moment stall (-0.30 at 19.8
    deg) is missed (the model's minimum above -0.10); the moment RMS stays below 0.10."""
    d = read_frame(10022)
    bl, tab = run(10022, qs_table, DynamicStall()), run(10022, qs_table, None)
    a = np.degrees(bl.alpha_rad)
    meas = d["cl"]
    i = int(np.argmax(meas[:, 1]))
    assert abs(bl.Cl.max() / meas[i, 1] - 1) < 0.20 and bl.Cl.max() > tab.Cl.max() + 0.1
    assert abs(a[np.argmax(bl.Cl)] - meas[i, 0]) < 2.5
    e_bl, e_tab = loop_rms(meas, a, bl.Cl), loop_rms(meas, a, tab.Cl)
    assert e_bl < 0.30 and e_bl < 0.6 * e_tab
    area, area_meas = loop_area(a, bl.Cl), loop_area(meas[:, 0], meas[:, 1])
    assert area > area_meas / 3 and area_meas > 0
    assert loop_rms(d["cm"], a, bl.Cm) < 0.10
    assert bl.Cm.min() > -0.10
