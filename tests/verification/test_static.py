"""Nonlinear static solutions against analytic ones.

References
----------
- Tip moment: a cantilever bends into an arc of radius EI/M; at M = 2 pi EI / L it closes
  into a full circle (exact: the curvature M/EI is uniform; docs/references.md).
- Tip dead load: the elastica in elliptic integrals (Bisshopp & Drucker, Q. Appl. Math. 3,
  1945), computed here with scipy.special.
- Self-weight: tip deflection q L^4 / (8 EI) (Roark, Table 8.1 case 2a), linear range.
- L frame: w = P La^3/(3EI) + P Lb^3/(3EI) + P Lb^2 La / GJ (linear statics of a bent
  cantilever, superposition of bending of both legs and torsion of the first).
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import hale_section, straight_beam
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation
from scipy.special import ellipe, ellipeinc, ellipk, ellipkinc

import flexbeam as fb
from flexbeam.model.aircraft import Boundary, NodalLoad, NodeRef

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "verification"


def elastica(alpha2: float) -> tuple[float, float]:
    """(x_tip / L, v_tip / L) of a cantilever under a transverse dead tip load, P L^2/EI = alpha2."""
    a = np.sqrt(alpha2)

    def parts(theta):
        m = (1 + np.sin(theta)) / 2
        phi0 = np.arcsin(1 / np.sqrt(2 * m))
        return m, phi0

    def length_eq(theta):
        m, phi0 = parts(theta)
        return ellipk(m) - ellipkinc(phi0, m) - a

    theta = brentq(length_eq, 1e-12, np.pi / 2 - 1e-12)
    m, phi0 = parts(theta)
    return np.sqrt(2 * np.sin(theta)) / a, 1 - 2 / a * (ellipe(m) - ellipeinc(phi0, m))


def test_tip_moment_closes_the_circle():
    """Issue acceptance: the tip returns to the root within 0.5 % of the length."""
    ac = fb.load_aircraft(EXAMPLES / "tip_moment.toml")
    res = fb.solve_static(ac)
    pos = res.members["beam"].positions
    L = 16.0
    assert np.linalg.norm(pos[-1] - pos[0]) < 0.005 * L
    # every node on the circle of radius L / (2 pi) centred above the root
    rho = L / (2 * np.pi)
    centre = np.array([0.0, 0.0, rho])
    assert np.allclose(np.linalg.norm(pos - centre, axis=1), rho, rtol=1e-6)
    # the tip frame is back to the root orientation
    assert np.allclose(res.members["beam"].frames[-1], np.eye(3), atol=1e-6)


@pytest.mark.parametrize("fraction", [0.1, 0.37, 0.75])
def test_tip_moment_arc(fraction):
    """Partial roll-up: the tip is at (rho sin(L/rho), rho (1 - cos(L/rho))), rho = EI/M."""
    EI, L = 2e4, 16.0
    M = fraction * 2 * np.pi * EI / L
    ac = straight_beam(8, direction=(1, 0, 0),
                       loads=(NodalLoad(NodeRef("beam", 9), np.zeros(3), np.array([0, -M, 0.0]), True),))
    tip = fb.solve_static(ac).members["beam"].positions[-1]
    rho = EI / M
    assert np.allclose(tip, [rho * np.sin(L / rho), 0.0, rho * (1 - np.cos(L / rho))], atol=1e-6 * L)


def test_elastica_example():
    """Dead tip load with P L^2 / EI = 10: tip position within 0.2 % of L (40 elements)."""
    res = fb.solve_static(fb.load_aircraft(EXAMPLES / "tip_load_elastica.toml"))
    tip = res.members["beam"].positions[-1]
    x, v = elastica(10.0)
    assert abs(tip[0] / 10.0 - x) < 2e-3
    assert abs(-tip[2] / 10.0 - v) < 2e-3


@pytest.mark.parametrize("alpha2", [1.0, 3.0])
def test_elastica_converges_with_mesh(alpha2):
    """The error in the tip position falls by about 4x per halving of dl (second order)."""
    x, v = elastica(alpha2)
    errs = []
    for n in (10, 20, 40):
        load = NodalLoad(NodeRef("beam", n + 1), np.array([0, 0, -alpha2 * 1e4 / 100.0]), np.zeros(3), False)
        ac = straight_beam(n, 10.0, direction=(1, 0, 0), section=hale_section(EI2=1e4), loads=(load,))
        tip = fb.solve_static(ac).members["beam"].positions[-1]
        errs.append(np.hypot(tip[0] / 10 - x, -tip[2] / 10 - v))
    assert errs[2] < 1e-3
    assert 3.0 < errs[0] / errs[1] < 5.0 and 3.0 < errs[1] / errs[2] < 5.0


def test_self_weight_linear_range():
    res = fb.solve_static(fb.load_aircraft(EXAMPLES / "self_weight.toml"))
    q = 0.75 * 9.80665
    ref = q * 16.0 ** 4 / (8 * 2e6)
    tip = res.members["beam"].positions[-1]
    assert abs(-tip[2] / ref - 1) < 2e-3
    # support reaction: the weight and its moment about the root.  The scheme transports the
    # gravity vector and the forces with slightly different O((kappa dl)^2) maps, so the
    # reaction matches the weight to that order, not to rounding.
    assert np.isclose(res.reaction[2], q * 16.0, rtol=1e-6)
    assert np.isclose(abs(res.reaction[4]), q * 16.0 ** 2 / 2, rtol=1e-3)


def test_l_frame_against_linear_statics():
    res = fb.solve_static(fb.load_aircraft(EXAMPLES / "l_frame.toml"))
    P, La, Lb, EI, GJ = 10.0, 4.0, 3.0, 2e5, 1e5
    ref = P * La ** 3 / (3 * EI) + P * Lb ** 3 / (3 * EI) + P * Lb ** 2 * La / GJ
    tip = res.members["b"].positions[-1]
    # 8 + 6 elements: the O(dl^2) error of element-wise constant curvature is ~0.15 %
    assert abs(-tip[2] / ref - 1) < 2e-3
    # the corner node is shared: both members report the same position there
    assert np.allclose(res.members["a"].positions[-1], res.members["b"].positions[0])


def test_rigid_rotation_of_the_input():
    """Rotating every input vector rigidly rotates the solution and leaves frequencies alone."""
    ac = fb.load_aircraft(EXAMPLES / "l_frame.toml")
    ac = replace(ac, gravity=np.array([0.0, 0.0, -9.81]),
                 loads=ac.loads + (NodalLoad(NodeRef("b", 4), np.array([1.0, 2.0, -3.0]),
                                             np.array([5.0, 0.0, 1.0]), True),))
    R = Rotation.from_euler("xyz", [0.3, -0.7, 1.1]).as_matrix()

    def rotate(a):
        members = tuple(replace(m, geometry=replace(m.geometry, points=m.geometry.points @ R.T),
                                normal=R @ m.normal) for m in a.members)
        loads = tuple(replace(ld, force=R @ ld.force, moment=R @ ld.moment) for ld in a.loads)
        return replace(a, members=members, loads=loads, gravity=R @ a.gravity)

    r0 = fb.solve_static(ac)
    r1 = fb.solve_static(rotate(ac))
    for name in ("a", "b"):
        assert np.allclose(r1.members[name].positions, r0.members[name].positions @ R.T, atol=1e-9)
        assert np.allclose(r1.members[name].forces, r0.members[name].forces, atol=1e-8)
    f0 = fb.modes(ac, n=6, about=r0).frequencies_rad_s
    f1 = fb.modes(rotate(ac), n=6, about=r1).frequencies_rad_s
    assert np.allclose(f0, f1, rtol=1e-9)


def test_split_beam_equals_single_beam():
    """A free-free beam built as two members meeting at midspan, the second pointing back
    (a joint with C^{B1B2} = rotation by pi about b3), has the single beam's frequencies."""
    from flexbeam.model.aircraft import Aircraft, Joint, Member, Polyline

    sec = hale_section()
    one = straight_beam(16, kind="free", node=9, direction=(1, 0, 0))
    left = Member("left", Polyline(np.array([[0, 0, 0], [8.0, 0, 0]]), (8,), np.zeros(2)), (sec,))
    right = Member("right", Polyline(np.array([[16.0, 0, 0], [8.0, 0, 0]]), (8,), np.zeros(2)), (sec,))
    two = Aircraft("split", (left, right), Boundary("free", NodeRef("left", 9)),
                   joints=(Joint("mid", (NodeRef("left", 9), NodeRef("right", 9))),))
    f1 = fb.modes(one, n=12).frequencies_rad_s
    f2 = fb.modes(two, n=12).frequencies_rad_s
    assert np.allclose(f1, f2, rtol=1e-9, atol=1e-7)


def test_load_stepping_and_convergence_error():
    """A large follower tip force needs load steps; an impossible budget raises with history."""
    load = NodalLoad(NodeRef("beam", 21), np.array([0, 0, -60000.0]), np.zeros(3), True)
    ac = straight_beam(20, 10.0, direction=(1, 0, 0), section=hale_section(EI2=1e4), loads=(load,))
    res = fb.solve_static(ac, max_iter=8)
    assert res.converged and res.load_steps[-1] == 1.0
    assert len(res.load_steps) > 1
    with pytest.raises(fb.ConvergenceError) as err:
        fb.solve_static(ac, max_iter=2, min_step=0.2)
    assert err.value.residual_history and err.value.load_factor < 1.0
    assert "load factor" in str(err.value)


def test_free_structure_static_is_supported_at_reference_node():
    """Without aerodynamics a free aircraft is solved on a support at its reference node;
    the reaction balances the weight."""
    ac = fb.load_aircraft(EXAMPLES.parent / "flying_wing.toml")
    res = fb.solve_static(ac)
    assert res.supported
    weight = (0.75 * 66.0 + 17.75) * 9.80665
    assert np.isclose(res.reaction[2], weight, rtol=1e-4)  # O((kappa dl)^2), see self-weight test
    pos = res.members["wing"].positions
    assert np.allclose(pos[:, 2], pos[::-1, 2], atol=1e-9)  # symmetric droop
    assert pos[0, 2] < -3.0  # tips droop (cantilever estimate q L^4 / 8 EI = 3.6 m)
