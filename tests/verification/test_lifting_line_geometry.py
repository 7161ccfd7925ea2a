"""What holding the lifting line's geometry fixed in its Jacobian costs (issue item 3).

The residual reads the deformed geometry (quarter-chord lines, frames, leg directions) from
the state at every evaluation; the analytic Jacobian (and a complex step, which reads the
geometry from the real part) leaves out the geometry's own derivative
(flexbeam/aero/lifting_line.py).  Measured here on the Patil-Hodges-Cesnik HALE wing
(examples/hale_wing.toml, semispan 16 m, with a tunnel wall: aspect ratio 32) under gravity at
4 deg incidence and 25 m/s, its tip 4.6 m up (29 % of the span): against central differences
of the full residual,

* the difference is confined to the lifting line's own velocity equations (the rows that hold
  the influence coefficients), every other row exact to the differences' accuracy;
* the aeroelastic roots of the pencil (dR/dx, dR/dxdot) below 130 rad/s move by at most 0.8 %
  (the heavily damped first bending root; the others by 4e-4 or less) and the lightly damped
  chordwise root's damping by 8 % of itself (4e-4 of the root);
* Newton's method on the frozen Jacobian still converges, linearly at a rate of about 0.01 in
  its last steps, in 6 iterations from the undeformed state.

On the flutter of the same wing at 2 deg (the unstable root near 28 m/s), the growth rate
changes by 1.3 %, the flutter speed by under 0.1 % (docs/lifting_line.md).  The time march's
hold of the coefficients over each step (at the step's start geometry) is measured against
coefficients that follow every Newton iterate: 1.4e-4 of a gust's root-moment change.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

import flexbeam as fb

EX = Path(__file__).resolve().parents[2] / "examples"


def _deformed_hale():
    ac = fb.load_aircraft(EX / "hale_wing.toml")
    surf = tuple(replace(s, incidence=np.radians(4.0)) for s in ac.aero.surfaces)
    ac = replace(ac, gravity=np.array([0.0, 0.0, -9.81]),
                 aero=replace(ac.aero, surfaces=surf, induced_flow="lifting-line"))
    r = fb.solve_static(ac)
    assert r.converged
    return r


def _full_jacobian(s, x, u):
    """Central differences of the residual, the geometry following the state."""
    xs, _ = s.scales(u)
    J = np.zeros((len(x), len(x)))
    for k in range(len(x)):
        h = 1e-6 * xs[k]
        xp, xm = x.copy(), x.copy()
        xp[k] += h
        xm[k] -= h
        J[:, k] = (s.f(xp, u) - s.f(xm, u)) / (2 * h)
    return J


@pytest.mark.slow
def test_frozen_geometry_against_the_full_jacobian():
    r = _deformed_hale()
    s, x, u = r.system, r.x, r.u
    assert r.members["wing"].positions[-1][2] > 4.0  # a large deflection
    assert r.iterations <= 8
    J = s.jacobian(0 * x, x, u).toarray()
    Jf = _full_jacobian(s, x, u)
    rows = s.layout.ll_eqs()[:, 1:].ravel()  # the velocity equations
    others = np.setdiff1d(np.arange(len(x)), rows)
    scale = np.abs(J).max()
    assert np.abs(Jf - J)[others].max() < 1e-9 * scale
    assert np.abs(Jf - J)[rows].max() > 1e-6 * scale  # the geometry's derivative is really left out
    E = s.rate_jacobian(u).toarray()

    def roots(A):
        w = sla.eigvals(-A, E)
        w = w[np.isfinite(w) & (w.imag > 1e-3) & (np.abs(w) < 130.0)]
        return w[np.argsort(np.abs(w))]

    a, b = roots(J), roots(Jf)
    assert len(a) == len(b) >= 6
    rel = np.abs(a - b) / np.abs(b)
    assert rel.max() < 0.01 and np.sort(rel)[-2] < 1e-3
    light = np.argmin(np.abs(b.real) / np.abs(b))  # the lightly damped root
    assert abs(a[light].real - b[light].real) < 0.1 * abs(b[light].real)


@pytest.mark.slow
def test_per_step_hold_against_the_geometry_following_every_iterate():
    """Time marching holds the influence coefficients over a step at the start geometry (rounded
    to 1e-6 mean chords): through a 1 s, 5 m/s 1-cos updraft on the deformed wing (dt = 10 ms),
    its root bending moment against a march whose coefficients follow every Newton iterate
    differs by 1.4e-4 of the moment's largest change (measured; asserted below 2e-3)."""
    r = _deformed_hale()
    s = r.system

    def gust(t):
        return -2.5 * (1 - np.cos(2 * np.pi * t)) if t < 1.0 else 0.0

    runs = {}
    for mode in ("hold", "follow"):
        if mode == "follow":
            s.hold_lifting_line = lambda x, u: False  # the residual then reads the iterate's geometry
        h = fb.simulate(s, r, t_end=2.0, dt=0.01, inputs={"wind_down_m_s": gust}, engine="python")
        runs[mode] = np.asarray(h.outputs["root_M2_wing_Nm"])
    change = runs["follow"] - runs["follow"][0]
    assert np.abs(change).max() > 500.0
    assert np.abs(runs["hold"] - runs["follow"]).max() < 2e-3 * np.abs(change).max()
