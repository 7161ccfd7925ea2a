"""A member's built-in twist turns its aerodynamic strips with the cross-section.

Seed section III.A: the strip's aerodynamic frame is fixed to the cross-section frame B, so a
built-in twist (``twist_rad``, which turns b2 and b3 about b1) turns the chord too, while
``incidence_rad`` is an aerodynamic-only setting angle on top of it.  Checks: a wing twisted
by theta carries the lift of the same wing with theta given as incidence, and a stiff wing's
lift matches rigid strip theory, L = q c Cl_alpha integral(theta) (thin-airfoil lift slope).
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import hale_section

import flexbeam as fb
from flexbeam.aero.build import build_aero, member_twist
from flexbeam.model.config import load_aircraft

HALE = Path(__file__).resolve().parents[2] / "examples" / "hale_wing.toml"


def _wing(twist=(0.0, 0.0), incidence=0.0, airspeed=10.0, stiff=False):
    ac = load_aircraft(HALE)
    m = ac.members[0]
    m = replace(m, geometry=replace(m.geometry, twist=np.array(twist, float)))
    if stiff:  # torsion 100 x stiffer: the aeroelastic twist is negligible
        m = replace(m, sections=(hale_section(GJ=1e6),))
    s = replace(ac.aero.surfaces[0], incidence=incidence)
    return replace(ac, members=(m,), aero=replace(ac.aero, surfaces=(s,)),
                   flight=replace(ac.flight, airspeed=airspeed))


def _lift_N(ac) -> float:
    """Vertical (file z) aerodynamic force on the clamped wing: minus the root reaction."""
    st = fb.solve_static(ac)
    s = st.system
    F = s.mesh.node_frame[s.root] @ s.reaction(st.x, st.u)[0:3]
    return -float(F[2])


def test_twist_turns_the_strip_frame():
    am0 = build_aero(_wing(), fb.System(_wing()).mesh)
    ac = _wing(twist=(0.1, 0.1))
    am = build_aero(ac, fb.System(ac).mesh)
    # in its (twisted) host frame the strip frame is the untwisted one: it turned with the section
    np.testing.assert_allclose(am.strips.R, am0.strips.R, atol=1e-12)
    np.testing.assert_allclose(member_twist(ac.members[0]), 0.1, rtol=1e-14)


@pytest.mark.parametrize("stiff, rel", [(True, 2e-3), (False, 5e-3)])
def test_twisted_wing_lifts_like_incidence(stiff, rel):
    theta = 0.05
    twisted = _lift_N(_wing(twist=(theta, theta), stiff=stiff))
    incidence = _lift_N(_wing(incidence=theta, stiff=stiff))
    # same aerodynamics; the structures differ by the turned stiffness axes (EI2 << EI3: twisted
    # by 0.05 rad the flatwise stiffness grows by half), which changes the bent wing's lift
    # by parts in a thousand
    assert twisted == pytest.approx(incidence, rel=rel)
    assert twisted > 20.0  # (without the twist reaching the strips the wing would carry no lift)


@pytest.mark.parametrize("twist", [(0.05, 0.05), (0.06, 0.0)])
def test_stiff_twisted_wing_against_strip_theory(twist):
    ac = _wing(twist=twist, stiff=True)
    q = 0.5 * ac.flight.density * ac.flight.airspeed ** 2
    rigid = q * 1.0 * 2 * np.pi * 16.0 * 0.5 * (twist[0] + twist[1])  # chord 1 m, span 16 m
    assert _lift_N(ac) == pytest.approx(rigid, rel=0.01)
