"""The lifting line in unsteady flow (issue item 2): its lift build-up after a step in plunge
velocity against Wagner's function and an independent unsteady vortex lattice.

The lifting line's wake is quasi-steady: the trailing legs are the steady horseshoe's, their
induced flow set by the instantaneous circulations; the shed wake is each strip's two-dimensional
Peters inflow (8 states), which the induced normalwash's rate forces as the strip's own motion
does (flexbeam/aero/lifting_line.py).  So a very slender wing follows the two-dimensional
indicial function and a finite wing reaches the three-dimensional steady lift, but at
moderate aspect ratio the finite wing's faster approach to it (its shed wake is weaker than the
endless two-dimensional one and the trailing wake builds as it convects, Jones 1940 [J40]) is
missing: this module measures that unsteady deficit against a convected lattice, it does not
claim it small.

References: Wagner's function in R. T. Jones' approximation phi(s) = 1 - 0.165 e^(-0.0455 s) -
0.335 e^(-0.3 s), s in semichords ([J40]; docs/references.md); the unsteady vortex lattice of
tests/verification/lifting_line_wings.py (Katz & Plotkin 2001 [KP01] sec. 13.8-13.10: 16 x 8
rings on the half span with the wall's image, a flat wake convected at U, one-panel time steps,
lift by the unsteady Bernoulli equation), whose own accuracy on a slender wing is checked first.
"""
from __future__ import annotations

import numpy as np
import pytest

from lifting_line_wings import indicial, uvlm_indicial

S = np.array([1.0, 2.0, 5.0, 10.0, 20.0, 30.0])  # semichords


def wagner(s):
    return 1 - 0.165 * np.exp(-0.0455 * s) - 0.335 * np.exp(-0.3 * s)


def at(s, curve, points):
    return np.interp(points, s, curve)


@pytest.fixture(scope="module")
def lattice_ar6():
    return uvlm_indicial(6.0, 16, 8, 30.0)


def test_the_strips_follow_wagner():
    """Strip theory (induced_flow = "none", Peters' 8 states): C_L(s) / 2 pi within 1.5 % of
    Jones' approximation of Wagner's function at s = 1 and 1 % from s = 2 to 30 (measured 1.4 %
    and 0.1-0.5 %: Peters' finite states and Jones' two exponentials differ most early on)."""
    s, CL = indicial(6.0, 12, induced="none")
    got = at(s, CL / (2 * np.pi), S)
    assert got[0] == pytest.approx(wagner(S[0]), rel=0.015)
    assert got[1:] == pytest.approx(wagner(S[1:]), rel=0.01)


@pytest.mark.slow
def test_lattice_reference_on_a_slender_wing():
    """The vortex lattice's own accuracy: at aspect ratio 100 its lift follows Wagner's function
    times the steady three-dimensional slope (0.974 x 2 pi, the rectangle's) within 10 % at s = 1,
    6 % at s = 2 and 2 % from s = 5 on (measured +8 %, +4 % and +0.9-1.3 %: one-panel time steps
    and eight chordwise panels resolve the first semichords coarsely)."""
    s, CL = uvlm_indicial(100.0, 16, 8, 30.0)
    ratio = at(s, CL, S) / (0.974 * 2 * np.pi * wagner(S))
    assert 1.0 < ratio[0] < 1.10 and 1.0 < ratio[1] < 1.06
    assert ratio[2:] == pytest.approx(1.0, abs=0.02)


def test_very_high_aspect_ratio_reduces_to_the_strips():
    """Aspect ratio 400: the lifting line's lift history is the two-dimensional strips' within
    1 % from s = 1 to 30 (measured 0.5-0.8 %, the steady loss of a rectangle of that slenderness);
    at aspect ratio 100 the difference is 2.0 % at s = 1 growing to 2.9 % at s = 30, the
    rectangle's steady loss (checked between 1.5 and 3.5 %)."""
    s, CL = indicial(400.0, 12)
    s0, CL0 = indicial(400.0, 12, induced="none")
    assert at(s, CL, S) == pytest.approx(at(s0, CL0, S), rel=0.01)
    s, CL = indicial(100.0, 12)
    ratio = at(s, CL, S) / at(s0, CL0, S)
    assert np.all(ratio < 0.985) and np.all(ratio > 0.965)


@pytest.mark.slow
def test_unsteady_deficit_at_aspect_ratio_6(lattice_ar6):
    """The measured deficit of the quasi-steady trailing wake, rectangular wing of aspect ratio 6
    (12 strips on each half): the lifting line's lift over the lattice's is 0.86, 0.89, 0.92,
    0.94, 0.96, 0.97 at s = 1, 2, 5, 10, 20, 30 (the lattice itself reads 8 % and 4 % high at
    s = 1 and 2 on the slender wing), i.e. the finite wing's early lift is under-predicted by some
    5-14 % and it takes about 20 semichords to come within 4 %; both settle at their steady
    slopes (the lifting line's Weissinger value 1.5 % under the 8-panel lattice, as in steady
    flow).  Checked to +-0.03 around these figures, and that the lifting line stays below the
    lattice and rises monotonically."""
    s, CL = indicial(6.0, 12)
    sl, CLl = lattice_ar6
    ratio = at(s, CL, S) / at(sl, CLl, S)
    measured = np.array([0.86, 0.89, 0.92, 0.94, 0.96, 0.97])
    assert ratio == pytest.approx(measured, abs=0.03)
    assert np.all(ratio < 1.0)
    assert np.all(np.diff(CL[s >= 1.0]) > 0)
