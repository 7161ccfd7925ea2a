"""Point masses with offsets, and slope discontinuities inside one member.

References
----------
- Cantilever with a heavy tip mass M: omega = sqrt(3 EI / ((M + 33/140 m L) L^3))
  (Rayleigh's method with the static deflection shape; Blevins 1979, Table 8-8 case 5),
  accurate to well under 1 % for M >> m L.
- Statics: a point mass M offset by r from the tip under gravity g loads the root with the
  force M g and the moment (r_tip + r) x M g (rigid-body statics, linear range).
"""
from __future__ import annotations

import numpy as np
from conftest import hale_section, straight_beam

import flexbeam as fb
from flexbeam.model.aircraft import Aircraft, Boundary, Member, NodalLoad, NodeRef, PointMass, Polyline


def test_tip_mass_frequency():
    M, L, EI, m = 50.0, 16.0, 2e4, 0.75
    tip = PointMass(NodeRef("beam", 33), M, np.zeros(3), np.zeros((3, 3)))
    res = fb.modes(straight_beam(32, point_masses=(tip,)), n=3)
    ref = np.sqrt(3 * EI / ((M + 33 / 140 * m * L) * L ** 3))
    assert abs(res.modes[0].frequency_rad_s / ref - 1) < 5e-3
    assert res.modes[0].description == "1st flatwise bending"


def test_offset_point_mass_statics():
    """Gravity on a mass offset forward of the tip twists the wing: root torque M g r."""
    M, g, r = 20.0, 9.80665, np.array([0.3, 0.0, 0.0])  # 0.3 m forward of the tip (file frame)
    sec = hale_section(GJ=1e7, EI2=2e7, EI3=4e9)  # stiff: linear range
    tip = PointMass(NodeRef("beam", 9), M, r, np.zeros((3, 3)))
    ac = straight_beam(8, section=sec, point_masses=(tip,), gravity=np.array([0, 0, -g]))
    res = fb.solve_static(ac)
    frame = res.system.mesh.node_frame[res.system.root]
    F = frame @ res.reaction[:3]
    Mr = frame @ res.reaction[3:]
    weight = 0.75 * 16.0 * g + M * g
    assert np.allclose(F, [0, 0, weight], rtol=1e-6)
    # root moment: beam weight at mid-span plus the offset point mass
    lever_tip = np.array([0.0, -16.0, 0.0]) + r
    expected = -(np.cross([0.0, -8.0, 0.0], [0, 0, -0.75 * 16.0 * g]) + np.cross(lever_tip, [0, 0, -M * g]))
    assert np.allclose(Mr, expected, rtol=1e-4, atol=1e-6 * np.abs(expected).max())


def test_kinked_member_equals_two_joined_members():
    """A polyline with a kink (slope discontinuity, seed Eq. 3-4) equals two members joined."""
    sec = hale_section(GJ=1e5, EI2=2e5, EI3=2e5)
    load = NodalLoad(NodeRef("bent", 15), np.array([0.0, 0.0, -10.0]), np.zeros(3), False)
    bent = Member("bent", Polyline(np.array([[0, 0, 0], [4.0, 0, 0], [4.0, 3.0, 0]]), (8, 6), np.zeros(3)),
                  (sec, sec))
    one = Aircraft("kink", (bent,), Boundary("clamped", NodeRef("bent", 1)), loads=(load,))
    a = Member("a", Polyline(np.array([[0, 0, 0], [4.0, 0, 0]]), (8,), np.zeros(2)), (sec,))
    b = Member("b", Polyline(np.array([[4.0, 0, 0], [4.0, 3.0, 0]]), (6,), np.zeros(2)), (sec,))
    two = Aircraft("joined", (a, b), Boundary("clamped", NodeRef("a", 1)),
                   joints=(fb.Joint("c", (NodeRef("a", 9), NodeRef("b", 1))),),
                   loads=(NodalLoad(NodeRef("b", 7), np.array([0.0, 0.0, -10.0]), np.zeros(3), False),))
    p1 = fb.solve_static(one).members["bent"].positions
    r2 = fb.solve_static(two).members
    p2 = np.concatenate([r2["a"].positions, r2["b"].positions[1:]])
    assert np.allclose(p1, p2, atol=1e-12)
    f1 = fb.modes(one, n=6).frequencies_rad_s
    f2 = fb.modes(two, n=6).frequencies_rad_s
    assert np.allclose(f1, f2, rtol=1e-9)
