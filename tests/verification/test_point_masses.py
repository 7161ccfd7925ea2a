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

from dataclasses import replace

import numpy as np
import pytest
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


def _nodal_mass_beam(n: int, lumping_limit: bool):
    """The HALE cantilever (16 m, n elements) with all its inertia at the nodes: the section
    has zero mass and rotary inertia, and a point mass at every node but the clamped one
    carries what the lumping scheme would put there (mu dl with i11, i22, i33 dl; half of
    it at the tip).  With ``lumping_limit`` instead the distributed section with
    mass_lumping = 1 - 1e-6, which moves all but a millionth of it to the same nodes."""
    mu, i11, i22, i33 = 0.75, 0.1, 0.0375, 0.0625
    dl = 16.0 / n
    if lumping_limit:
        return straight_beam(n, mass_lumping=1.0 - 1e-6)
    # the beam runs along -y with b3 = z: b1 = -y, b2 = +x, so the file-frame inertia is
    # diag(i22, i11, i33) per unit length
    masses = tuple(PointMass(NodeRef("beam", k), (0.5 if k == n + 1 else 1.0) * mu * dl, np.zeros(3),
                             (0.5 if k == n + 1 else 1.0) * dl * np.diag([i22, i11, i33]), name=f"m{k}")
                   for k in range(2, n + 2))
    empty = hale_section(mass_per_length=0.0, i11=0.0, i22=0.0, i33=0.0)
    return straight_beam(n, section=empty, point_masses=masses)


def test_a_nodal_mass_model_equals_the_lumped_mass_limit():
    """A section with zero distributed mass and rotary inertia is accepted when point masses
    give every moving node its inertia (a model derived from a finite-element one), and its
    modes are those of the same beam with its distributed inertia lumped at the nodes (the
    limit mass_lumping -> 1: 1e-6 of the inertia left distributed, frequencies equal to
    1e-5).  Against the analytic cantilever [B79] (flatwise 2.243, 14.056, torsion 31.046
    rad/s, lumped mass converging like dl^2): within 0.5 % at 32 elements."""
    nodal = fb.modes(_nodal_mass_beam(32, False), n=4)
    limit = fb.modes(_nodal_mass_beam(32, True), n=4)
    for a, b in zip(nodal.modes, limit.modes):
        assert a.description == b.description
        assert abs(a.frequency_rad_s / b.frequency_rad_s - 1) < 1e-5, (a, b)
    freq = {m.description: m.frequency_rad_s for m in nodal.modes}
    for name, exact in (("1st flatwise bending", 2.243), ("2nd flatwise bending", 14.056), ("1st torsion", 31.046)):
        assert abs(freq[name] / exact - 1) < 5e-3, name


def test_a_node_without_any_mass_is_named():
    """Zero distributed mass and point masses at some nodes only: the assembled mass matrix is
    singular, and the error names the nodes that carry nothing (the clamped node may)."""
    ac = _nodal_mass_beam(8, False)
    partial = replace(ac, point_masses=tuple(p for p in ac.point_masses if p.at.node not in (4, 7)))
    with pytest.raises(fb.ConfigError, match=r"2 node\(s\) carry no mass \(beam:4, beam:7\)") as err:
        fb.System(partial)
    assert err.value.key == "point_masses" and "mass_per_length_kg_m" in err.value.hint
    fb.System(ac)  # every node but the clamped root has its point mass: accepted
