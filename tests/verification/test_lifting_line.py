"""The lifting line (``induced_flow = "lifting-line"``, flexbeam/aero/lifting_line.py) on rigid
wings against published lifting-line theory and an independent vortex lattice.

References (docs/references.md):

* Prandtl's lifting line, elliptic wing: C_L_alpha = 2 pi / (1 + 2 / AR), uniform downwash,
  e = 1 (Anderson 2017 [A17] sec. 5.3.1; Katz & Plotkin 2001 [KP01] sec. 8.1).  The kernel with
  its control point on the bound vortex (``control_offset = 0``) is Prandtl's discrete lifting
  line; Prandtl's equation for any planform by Glauert's Fourier series ([A17] sec. 5.3.2,
  Glauert 1926 [G26] ch. XI) is the classical table these are checked against.
* The model itself puts the angle of attack at the three-quarter chord (Weissinger 1947
  [W47]; DeYoung & Harper 1948 [DH48]): with a 2 pi airfoil it is Weissinger's method, whose
  lift lies below Prandtl's at low aspect ratio and near lifting-surface theory.  Its reference
  here is a vortex lattice written in this file's helper (lifting_line_wings.vlm, [KP01] sec.
  12.3: 8 chordwise panels, the same spanwise strips).
* Induced drag from the span load (the strips' forces, tilted by the flow at their quarter
  chord) and from the Trefftz plane ([KP01] sec. 8.2) must agree; the elliptic wing's e = 1.
* Downwash far behind an elliptic wing: 2 C_L / (pi AR) on the wake's sheet ([A17] sec. 5.3.1),
  off the sheet the flow of a flat plate moving normal to itself (the Trefftz-plane potential,
  [KP01] sec. 8.2): epsilon(y, h) = 2 C_L / (pi AR) Re[1 - zeta / sqrt(zeta^2 - s^2)], zeta = y + i h.

Every wing is a clamped half wing on a tunnel wall (the wall's image vortices complete it),
stiff, quasi-steady, with Cl_alpha = 2 pi and half-cosine spanwise stations (``n`` strips on
the half span).  Tolerances are per quantity below; the figures they were set from are in
docs/lifting_line.md.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from flexbeam.system.system import ReferenceSystem
from flexbeam.aero.data import Airfoil, LiftingSurface
from flexbeam.aero.lifting_line import LiftingLine
from flexbeam.model.aircraft import Joint, Member, NodeRef, Polyline
from flexbeam.analysis.static import solve_static

from lifting_line_wings import (STIFF, cosine_stations, glauert, half_wing, lift_coefficient, strip_force,
                                trefftz_drag, vlm)

ALPHA = 0.02  # rad
U = 10.0  # m/s


def elliptic(AR, s=1.0):
    c0 = 8 * s / (np.pi * AR)
    return lambda y: c0 * np.sqrt(np.maximum(1 - (y / s) ** 2, 0.0))


def tapered(AR, taper, s=1.0):
    cr = 4 * s / (AR * (1 + taper))
    return lambda y: cr * (1 - (1 - taper) * np.abs(y) / s)


def solve(ac, control_offset=0.5, u=None):
    """Steady state of ``ac`` on the numpy reference; ``control_offset = 0`` swaps in Prandtl's
    lifting line."""
    s = ReferenceSystem(ac)
    if control_offset != 0.5:
        s.aero.lifting_line = LiftingLine(s, control_offset=control_offset)
    r = solve_static(s, u=u)
    assert r.converged
    return r.system, r.x, r.u


def wing_coefficients(chord, n, control_offset=0.5, s=1.0, **kw):
    """C_L_alpha, e from the span load, e from the Trefftz plane, the circulations and stations."""
    y = cosine_stations(n, s)
    sy, x, u = solve(half_wing(y, chord, alpha_rad=ALPHA, speed=U, **kw), control_offset)
    CL = lift_coefficient(sy, x, U)
    area = 2 * float(np.sum(chord(0.5 * (y[1:] + y[:-1])) * np.diff(y)))
    AR = 4 * s * s / area
    q = 0.5 * U * U
    drag = -strip_force(sy, x, u)[0]  # the wind blows along -x
    gam = sy.layout.lifting_line(x)[0]
    CD_loads = 2 * drag / (q * area)
    CD_trefftz = 2 * trefftz_drag(y, gam) / (q * area)
    return CL / ALPHA, CL ** 2 / (np.pi * AR * CD_loads), CL ** 2 / (np.pi * AR * CD_trefftz), gam, y


@pytest.mark.parametrize("AR", [4, 6, 8, 10, 20])
def test_elliptic_wing_prandtl_limit(AR):
    """Prandtl's limit of the kernel: C_L_alpha within 1 % of 2 pi / (1 + 2/AR) at 30 strips
    ([A17] eq. 5.69; measured 0.18-0.67 %, tip-resolution bound)."""
    cla, *_ = wing_coefficients(elliptic(AR), 30, control_offset=0.0)
    assert cla == pytest.approx(2 * np.pi / (1 + 2 / AR), rel=0.01)


@pytest.mark.parametrize("AR", [4, 6, 8, 10, 20])
def test_elliptic_wing_against_vortex_lattice(AR):
    """The model (Weissinger's three-quarter chord): C_L_alpha within 0.6 % of the 8-panel
    vortex lattice at 30 strips (measured 0.02-0.47 %); at AR 20 within 1 % of Prandtl's
    2 pi / (1 + 2/AR), below it by more at low AR (Weissinger's lift is the lifting surface's)."""
    cla, *_ = wing_coefficients(elliptic(AR), 30)
    y = cosine_stations(30, 1.0)
    ref, _ = vlm(np.stack([0 * y, y, 0 * y], 1), elliptic(AR)(0.5 * (y[1:] + y[:-1])), 8, ALPHA)
    assert cla == pytest.approx(ref / ALPHA, rel=0.006)
    prandtl = 2 * np.pi / (1 + 2 / AR)
    if AR >= 20:
        assert cla == pytest.approx(prandtl, rel=0.01)
    else:
        assert cla < prandtl


@pytest.mark.parametrize("AR,taper", [(6, 1.0), (8, 0.5), (10, 0.3)])
def test_rectangular_and_tapered_wings_prandtl_limit_against_glauert(AR, taper):
    """Prandtl's limit against Glauert's Fourier solution of Prandtl's equation ([A17] sec. 5.3.2;
    e.g. the rectangular AR 6 wing: C_L_alpha = 4.530, e = 0.954, delta = 0.048): lift slope
    and e Richardson-extrapolated from 20 and 40 strips within 0.2 % and 0.3 % (measured 0.01
    and 0.05 %); the span load at 40 strips within 1 % of its peak inboard of 80 % semispan
    (measured up to 0.7 %; toward the tips, where a rectangle's load falls as a square root, the
    difference grows to 3 % of the peak in the last strip: first order in the strip width)."""
    chord = tapered(AR, taper)
    c20 = wing_coefficients(chord, 20, control_offset=0.0)
    c40 = wing_coefficients(chord, 40, control_offset=0.0)
    cla_g, e_g, load = glauert(chord, 1.0, ALPHA)
    assert 2 * c40[0] - c20[0] == pytest.approx(cla_g, rel=0.002)
    assert 2 * c40[2] - c20[2] == pytest.approx(e_g, rel=0.003)
    gam, y = c40[3], c40[4]
    mid = 0.5 * (y[1:] + y[:-1])
    ref = load(mid) * U
    inner = mid < 0.8
    assert np.abs(gam - ref)[inner].max() <= 0.01 * ref.max()


@pytest.mark.parametrize("AR,taper", [(4, 1.0), (6, 1.0), (8, 0.5), (10, 0.3)])
def test_rectangular_and_tapered_wings_against_vortex_lattice(AR, taper):
    """The model against the vortex lattice on the same strips (40): C_L_alpha within 1.5 %
    (measured 0.2-1.1 %, lowest for the AR 4 rectangle: one chordwise vortex against eight),
    e within 1 % (measured 0.1-0.2 %), the span load shape within 2 % of its peak."""
    chord = tapered(AR, taper)
    cla, e_loads, e_trefftz, gam, y = wing_coefficients(chord, 40)
    CLv, Gv = vlm(np.stack([0 * y, y, 0 * y], 1), chord(0.5 * (y[1:] + y[:-1])), 8, ALPHA)
    area = 2 * float(np.sum(chord(0.5 * (y[1:] + y[:-1])) * np.diff(y)))
    e_v = CLv ** 2 / (np.pi * 4 / area * 2 * trefftz_drag(y, Gv * U) / (0.5 * U * U * area))
    assert cla == pytest.approx(CLv / ALPHA, rel=0.015)
    assert e_trefftz == pytest.approx(e_v, rel=0.01)
    shape, ref = gam / gam.max(), Gv / Gv.max()
    assert np.abs(shape - ref).max() < 0.02


@pytest.mark.parametrize("planform", ["elliptic", "rectangular", "tapered"])
def test_induced_drag_from_span_load_equals_trefftz_plane(planform):
    """C_Di = C_L^2 / (pi e AR) from the strips' forces (their lift tilted by the flow at their
    quarter chord) and from the Trefftz plane agree within 0.2 % (measured 0.01-0.02 %); the
    elliptic wing's e, Richardson-extrapolated from 20 and 40 strips, is 1 within 0.5 %.  Taking
    the force's direction from the three-quarter-chord flow too (one point for both, the
    'LL-3/4' of Li et al. 2022 [LGPH22]) would overstate the rectangle's induced drag by over
    10 % (checked here, the reason for the split)."""
    chord = {"elliptic": elliptic(8), "rectangular": tapered(6, 1.0), "tapered": tapered(8, 0.4)}[planform]
    c40 = wing_coefficients(chord, 40)
    assert c40[1] == pytest.approx(c40[2], rel=0.002)
    if planform == "elliptic":
        c20 = wing_coefficients(chord, 20)
        assert 2 * c40[2] - c20[2] == pytest.approx(1.0, abs=0.005)
    if planform == "rectangular":
        y = cosine_stations(40, 1.0)
        sy, x, u = solve(half_wing(y, chord, alpha_rad=ALPHA, speed=U))
        gam, w, nu = sy.layout.lifting_line(x)
        a3 = sy.aero.am.strips.R[:, :, 2]
        dy = np.diff(y)
        at_quarter = -np.sum(gam * np.sum(a3 * w, axis=1) * dy)
        at_three_quarter = -np.sum(gam * (np.sum(a3 * w, axis=1) + nu - gam / (np.pi * 2 * sy.aero.am.strips.b)) * dy)
        assert at_three_quarter > 1.1 * at_quarter > 0


def test_downwash_behind_an_elliptic_wing_at_a_tail():
    """A small tail 10 semispans behind an elliptic AR 8 wing and 0.15 semispans above its wake
    (joined by a stiff boom): the wing's induced normalwash at the tail's strips is the far
    wake's, 2 C_L / (pi AR) times the flat-plate factor of the module docstring, within 1 %
    per strip (measured 0.1-0.6 %)."""
    s, AR, h, dist = 1.0, 8, 0.15, 10.0
    y = cosine_stations(30, s)
    wing = half_wing(y, elliptic(AR), alpha_rad=0.03, speed=U)
    boom = Member("boom", Polyline(np.array([[0.0, 0, 0], [-dist, 0, h]]), (1,), np.zeros(2)), (STIFF,))
    tail = Member("tail", Polyline(np.array([[-dist, 0, h], [-dist, -0.3, h]]), (6,), np.zeros(2)), (STIFF,))
    ts = LiftingSurface("tail", Airfoil("flat", Cl_alpha=2 * np.pi), 0.02, elastic_axis=0.25, aerodynamic_center=0.25)
    ac = replace(wing, members=wing.members + (boom, tail),
                 joints=(Joint("root", (NodeRef("wing", 1), NodeRef("boom", 1))),
                         Joint("tail", (NodeRef("boom", 2), NodeRef("tail", 1)))),
                 aero=replace(wing.aero, surfaces=wing.aero.surfaces + (ts,)))
    sy, x, u = solve(ac)
    nw = 30
    am = sy.aero.am
    gam = sy.layout.lifting_line(x)[0]
    dl = sy.mesh.dl[am.strip_elems[:nw]]
    CL = 2 * float(np.sum(gam[:nw] * dl)) / (U * float(np.sum(2 * am.strips.b[:nw] * dl)))
    inf = sy.influence(x, u)
    w_tail = np.einsum("jak,k->ja", inf.w[nw:, :, :nw], gam[:nw])  # the wing's vortices only
    eps = -np.sum(am.strips.R[nw:, :, 2] * w_tail, axis=1) / U
    yt = -sy.lifting_line_geometry(x, u).quarter[nw:, 1]
    zeta = yt + 1j * h
    ref = 2 * CL / (np.pi * AR) * np.real(1 - zeta / (np.sqrt(zeta - s) * np.sqrt(zeta + s)))
    assert eps == pytest.approx(ref, rel=0.01)


@pytest.mark.parametrize("sweep_deg", [30.0, 45.0])
def test_swept_wing_against_vortex_lattice(sweep_deg):
    """A swept-back tapered wing (AR 6, taper 0.5, quarter chord swept 30 or 45 deg; strips normal
    to the swept axis, incidence alpha / cos(sweep) about it, i.e. alpha streamwise): C_L_alpha
    within 1 % of the vortex lattice at 20 strips (measured 0.3-0.6 %) and converging with the
    strips (Weissinger's rule converges on swept wings, where Prandtl's bound vortex at a kink
    does not, [W47]): the change from 20 to 40 strips is below the change from 10 to 20."""
    lam, chord = np.radians(sweep_deg), tapered(6, 0.5)
    out = []
    for n in (10, 20, 40):
        y = cosine_stations(n, 1.0)
        ac = half_wing(y, lambda yy: chord(yy) * np.cos(lam), sweep_rad=lam, alpha_rad=ALPHA / np.cos(lam), speed=U)
        sy, x, u = solve(ac)
        F = strip_force(sy, x, u)
        area = float(np.sum(chord(0.5 * (y[1:] + y[:-1])) * np.diff(y)))
        out.append(2 * F[2] / (0.5 * U * U * 2 * area) / ALPHA)
    y = cosine_stations(20, 1.0)
    CLv, _ = vlm(np.stack([np.abs(y) * np.tan(lam), y, 0 * y], 1), chord(0.5 * (y[1:] + y[:-1])), 8, ALPHA)
    assert out[1] == pytest.approx(CLv / ALPHA, rel=0.01)
    assert abs(out[2] - out[1]) < abs(out[1] - out[0])


def test_convergence_with_the_number_of_strips():
    """Elliptic AR 8: C_L_alpha at 10, 20, 40, 80 strips converges at first order (each
    doubling halves the change, ratio 1.7-2.3); extrapolated, within 0.1 % of the vortex lattice
    with one chordwise panel extrapolated alike (Weissinger's method written independently) and
    within 0.7 % of the 8-panel lattice (the chordwise resolution; measured 0.03 % and 0.5 %)."""
    cla = [wing_coefficients(elliptic(8), n)[0] for n in (10, 20, 40, 80)]
    d = np.diff(cla)
    assert np.all(np.abs(d[:-1] / d[1:]) > 1.7) and np.all(np.abs(d[:-1] / d[1:]) < 2.3)

    def lattice(n, m):
        y = cosine_stations(n, 1.0)
        return vlm(np.stack([0 * y, y, 0 * y], 1), elliptic(8)(0.5 * (y[1:] + y[:-1])), m, ALPHA)[0] / ALPHA

    model = 2 * cla[-1] - cla[-2]
    assert model == pytest.approx(2 * lattice(80, 1) - lattice(40, 1), rel=0.001)
    assert model == pytest.approx(2 * lattice(80, 8) - lattice(40, 8), rel=0.007)


def test_bent_wing_against_vortex_lattice():
    """A rectangular AR 8 half wing bent up along a circular arc (radius 2 semispans, tip 0.24
    semispans up, as a flexible wing in flight) in a wind inclined by 0.03 rad: its lift normal
    to the wind within 0.5 % of the non-planar vortex lattice on the same strips (measured
    0.2 % at 10-40 strips)."""
    n, R, c, a = 20, 2.0, 0.25, 0.03
    phi = (1.0 / R) * np.sin(0.5 * np.pi * np.arange(n + 1) / n)
    y, z = R * np.sin(phi), R * (1 - np.cos(phi))
    ac = half_wing(y, lambda yy: c + 0 * yy, alpha_rad=0.0, speed=U, z=z)
    s = ReferenceSystem(ac)
    u = s.default_inputs()
    u[s.layout.u_wind] = [-U * np.cos(a), 0.0, U * np.sin(a)]
    sy, x, u = solve(ac, u=u)
    F = strip_force(sy, x, u)
    area = float(np.sum(c * np.diff(y)))  # projected
    CL = 2 * (F[2] * np.cos(a) + F[0] * np.sin(a)) / (0.5 * U * U * 2 * area)
    CLv, _ = vlm(np.stack([0 * y, y, z], 1), c + 0 * y[:-1], 8, a)
    assert CL == pytest.approx(CLv, rel=0.005)


def test_very_high_aspect_ratio_is_strip_theory():
    """AR 1000: every strip's loads are the two-dimensional strips' within 0.5 % (the induced
    angle is C_L / (pi AR) there; Prandtl's 2/AR = 0.2 % lift loss) and the induced velocity
    small; the default ``induced_flow = "none"`` adds no unknowns."""
    y = np.linspace(0, 1.0, 21)
    chord = lambda yy: 0.002 + 0 * yy  # noqa: E731
    sy, x, u = solve(half_wing(y, chord, alpha_rad=ALPHA, speed=U))
    s0, x0, u0 = solve(half_wing(y, chord, alpha_rad=ALPHA, speed=U, induced="none"))
    assert s0.layout.n_ll == 0 and s0.layout.n_x == sy.layout.n_x - 5 * sy.layout.n_ll
    F, F0 = strip_force(sy, x, u), strip_force(s0, x0, u0)
    assert F[2] == pytest.approx(F0[2], rel=0.005)
    assert F[2] < F0[2]
