"""Initial curvature, built-in twist, and the gravity-direction states.

References
----------
- Quarter-circle cantilever of radius R under an out-of-plane tip force P (linear):
  w = P R^3 [pi / (4 EI) + (3 pi / 4 - 2) / GJ]  (Castigliano; Roark, Formulas for Stress
  and Strain, Table 9.3 / Young & Budynas ch. 9, out-of-plane loading of curved beams).
- Arc of initial curvature k under a tip moment M about the curvature axis: the curvature
  becomes k + M/EI everywhere, so the tip lies on the arc of that curvature (exact).
- An axisymmetric section (EI2 = EI3, i22 = i33) is unaffected by built-in twist.
"""
from __future__ import annotations

import numpy as np
import pytest
from conftest import hale_section, straight_beam

import flexbeam as fb
from flexbeam.model.aircraft import Aircraft, Arc, Boundary, Member, NodalLoad, NodeRef, Polyline
from flexbeam.structure.rotations import rotvec_exp, rotvec_exp_integral


def arc_model(n, R, angle, loads, section):
    m = Member("arc", Arc(np.zeros(3), np.array([1.0, 0, 0]), R * angle, np.array([0.0, 0.0, 1.0 / R]), n),
               (section,), normal=np.array([0.0, 0.0, 1.0]))
    return Aircraft("arc", (m,), Boundary("clamped", NodeRef("arc", 1)), loads=loads)


def test_arc_geometry_is_on_the_circle():
    R = 10.0
    ac = arc_model(12, R, np.pi / 2, (), hale_section())
    mesh = fb.System(ac).mesh
    # k3 > 0 turns b1 toward b2 = z x x = +y: centre at (0, R, 0)
    assert np.allclose(np.linalg.norm(mesh.node_pos - [0, R, 0], axis=1), R, rtol=1e-12)
    assert np.allclose(mesh.node_pos[-1], [R, R, 0], atol=1e-12)
    assert np.allclose(mesh.C_end[-1][:, 0], [0, 1, 0], atol=1e-12)


def test_quarter_circle_out_of_plane_load():
    R, P, EI, GJ = 10.0, 1.0, 2e5, 1e5
    sec = hale_section(EI2=EI, EI3=EI, GJ=GJ)
    load = NodalLoad(NodeRef("arc", 41), np.array([0, 0, -P]), np.zeros(3), False)
    res = fb.solve_static(arc_model(40, R, np.pi / 2, (load,), sec))
    w = -res.members["arc"].positions[-1][2]
    ref = P * R ** 3 * (np.pi / (4 * EI) + (3 * np.pi / 4 - 2) / GJ)
    assert abs(w / ref - 1) < 2e-3


@pytest.mark.parametrize("moment", [500.0, -1500.0])
def test_arc_under_tip_moment_stays_an_arc(moment):
    R, EI = 10.0, 2e4
    L = R * np.pi / 2
    sec = hale_section(EI3=EI, EI2=EI)
    # moment about b3 (= z here, constant for an in-plane arc): follower so it stays on b3
    load = NodalLoad(NodeRef("arc", 17), np.zeros(3), np.array([0, 0, moment]), True)
    res = fb.solve_static(arc_model(16, R, np.pi / 2, (load,), sec))
    k = np.array([0, 0, 1 / R + moment / EI])
    tip = rotvec_exp_integral(k, L) @ np.array([1.0, 0, 0])
    assert np.allclose(res.members["arc"].positions[-1], tip, atol=1e-6 * L)
    assert np.allclose(res.members["arc"].frames[-1], rotvec_exp(k, L), atol=1e-6)


def test_twist_is_irrelevant_for_an_axisymmetric_section():
    """Built-in twist (2 rad over the span) on an axisymmetric section changes nothing in the
    continuum; discretely the difference is O((k1 dl)^2) and shrinks 4x per refinement."""
    sec = hale_section(EI2=2e4, EI3=2e4, i22=0.05, i33=0.05)

    def pair(n):
        tip = NodalLoad(NodeRef("beam", n + 1), np.array([0.0, 0.0, -50.0]), np.zeros(3), False)
        straight = straight_beam(n, section=sec, loads=(tip,))
        m = straight.members[0]
        twisted = Aircraft("twisted", (Member("beam", Polyline(m.geometry.points, (n,), np.array([0.0, 2.0])),
                                              m.sections),), straight.boundary, loads=(tip,))
        return straight, twisted

    diffs = []
    for n in (16, 32):
        a, b = pair(n)
        pa, pb = fb.solve_static(a).members["beam"].positions, fb.solve_static(b).members["beam"].positions
        diffs.append(np.abs(pa[-1] - pb[-1]).max())
    assert diffs[1] < 0.002 * 16.0 and 3.0 < diffs[0] / diffs[1] < 5.0
    a, b = pair(32)
    assert np.allclose(fb.modes(a, n=6).frequencies_rad_s, fb.modes(b, n=6).frequencies_rad_s, rtol=2e-3)


def test_constant_twist_equals_rotated_normal():
    """A constant built-in twist theta is the same beam as one with its normal rotated by theta."""
    th = 0.4
    sec = hale_section()
    load = NodalLoad(NodeRef("beam", 9), np.array([0.0, 10.0, -50.0]), np.zeros(3), False)
    a = straight_beam(8, section=sec, loads=(load,))
    pts = a.members[0].geometry.points
    tw = Aircraft("t", (Member("beam", Polyline(pts, (8,), np.array([th, th])), (sec,)),), a.boundary, loads=(load,))
    # b1 = -y, b2 = x, b3 = z; twisting by th turns b3 toward -b2 => normal (-sin th, 0, cos th)
    rn = Aircraft("r", (Member("beam", Polyline(pts, (8,), np.zeros(2)), (sec,),
                               normal=np.array([-np.sin(th), 0.0, np.cos(th)])),), a.boundary, loads=(load,))
    pa, pb = fb.solve_static(tw).members["beam"].positions, fb.solve_static(rn).members["beam"].positions
    assert np.allclose(pa, pb, atol=1e-12)


def test_gravity_states_match_the_recovered_shape():
    """The carried gravity direction at every node equals C^T g_hat from the recovered shape,
    up to the scheme's O((kappa dl)^2)."""
    ac = straight_beam(16, gravity=np.array([0, 0, -9.80665]))
    res = fb.solve_static(ac)
    *_, D = res.system.layout.split(res.x)
    from_shape = np.einsum("nji,j->ni", res.shape.node_frame, np.array([0, 0, -1.0]))
    assert np.allclose(D[:, 0], from_shape, atol=1e-4)
    assert np.allclose(np.linalg.norm(D[:, 0], axis=1), 1.0, atol=1e-12)  # Cayley maps keep |d|


def test_unit_length_condition_in_free_flight():
    """Free structure with gravity: one component of g' + Omega~ g = 0 at the reference node is
    replaced by (|g|^2 - 1)/2 = 0 (seed Eq. 15)."""
    ac = straight_beam(8, kind="free", node=5, gravity=np.array([0, 0, -9.81]))
    s = fb.System(ac)
    assert s.norm_row == 2  # g is along -b3 at the reference node
    x = s.initial_state()
    *_, D = s.layout.split(x)
    D[:] *= 2.0
    r = s.f(x, s.default_inputs())
    assert np.isclose(r[s.layout.root_eqs()[s.norm_row]], 1.5)
    assert s.rate_jacobian().toarray()[s.layout.root_eqs()[s.norm_row]].any() == False  # noqa: E712
