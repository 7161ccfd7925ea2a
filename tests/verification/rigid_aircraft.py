"""An independent rigid-aircraft model for the maneuver checks (tests/verification/test_maneuvers.py).

It reads the aircraft description (geometry, sections, surfaces, the fin, the fuselage, the
engines), never flexbeam's mesh, system or trim, and writes the six equations of a rigid
aircraft in steady flight about its reference node:

    sum of aerodynamic, thrust and gravity forces = sum over the mass of m (omega x v_i)
    sum of their moments about the node = sum of r_i x m (omega x v_i) + omega x (I omega)

with v_i = v + omega x r_i (a rigid body turning at constant omega, no mass flow).  The loads
are the seed's strip theory in steady flow (Chang, Hodges & Patil 2008, Eqs. 24-25, after
Peters' finite-state theory with the inflow at rest: lambda_0 = 0 in steady flight) at the
mid-length of every element, the rigid surfaces' as one strip times their span at their
aerodynamic centre, and the slender-body fuselage of their Eq. 28 (Drela's ASWING form).

Axes: FRD body axes at the reference node and NED; the wind axes turned by (gamma, mu) and
the body from them by (beta, alpha) (Stevens, Lewis & Johnson, Aircraft Control and
Simulation, 3rd ed., sec. 2.4-2.5; Etkin & Reid, Dynamics of Flight, ch. 4).
"""
from __future__ import annotations

import numpy as np

FLU = np.diag([1.0, -1.0, -1.0])  # FRD <-> file (forward, left, up) components


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def wind_to_body(alpha, beta):
    """C_bw: wind-axis components -> body (Stevens & Lewis Eq. 2.3-2), columns x_w, y_w, z_w."""
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    return np.array([[ca * cb, -ca * sb, -sa], [sb, cb, 0.0], [sa * cb, -sa * sb, ca]])


def attitude(alpha, beta, gamma, mu):
    """Body FRD -> NED: the wind axes' Euler angles (heading 0, gamma, mu) times C_wb."""
    R_nw = _ry(gamma) @ _rx(mu)  # z-y-x Euler rotation with zero heading
    return R_nw @ wind_to_body(alpha, beta).T


def _frame(span, forward, incidence=0.0):
    """Columns a1 (span), a2 (leading edge), a3 = a1 x a2, turned about a1 by the incidence."""
    a1 = span / np.linalg.norm(span)
    f = forward - (forward @ a1) * a1
    a2 = f / np.linalg.norm(f)
    a3 = np.cross(a1, a2)
    c, s = np.cos(incidence), np.sin(incidence)
    return np.column_stack([a1, c * a2 + s * a3, -s * a2 + c * a3])


def _line(member):
    """A straight member's first point, unit direction, element length and element count."""
    p0, p1 = (np.asarray(p, float) for p in member.geometry.points[[0, -1]])
    n = int(np.sum(member.geometry.elements))
    return p0, (p1 - p0) / np.linalg.norm(p1 - p0), np.linalg.norm(p1 - p0) / n, n


def _strip(R, b, r_mc, r_ac, coeff, delta, v_ref, w, r, rho):
    """Force and moment (file frame, about the reference node) of one strip per unit span:
    seed Eqs. 24-25 in steady flow (no inflow, no apparent mass)."""
    Cl0, Cla, Cd0, Cm0, Cma, Cld, Cmd, Cdd2 = coeff
    v = R.T @ (v_ref + np.cross(w, r + r_mc))
    om1 = R[:, 0] @ w
    v2, v3 = v[1], v[2]
    VT = np.hypot(v2, v3)
    cl, cm, cd = Cl0 + Cld * delta, Cm0 + Cmd * delta, Cd0 + Cdd2 * delta ** 2
    fa2 = rho * b * (-cl * VT * v3 + Cla * v3 * v3 - cd * VT * v2)
    fa3 = rho * b * (cl * VT * v2 - Cla * v2 * (v3 - om1 * b / 2) - cd * VT * v3)
    ma1 = 2 * rho * b * b * (cm * VT * VT - Cma * VT * v3 - b * Cla / 8 * v2 * om1)
    f = R @ np.array([0.0, fa2, fa3])
    m = R @ np.array([ma1, 0.0, 0.0]) + np.cross(r + r_ac, f)
    return f, m


class RigidAircraft:
    """The rigid aircraft of an :class:`flexbeam.model.aircraft.Aircraft` (straight members,
    uniform sections per member, no cm offsets; what the examples use).

    Parameters
    ----------
    ac : Aircraft
    """

    def __init__(self, ac):
        self.ac = ac
        self.g = float(np.linalg.norm(ac.gravity))
        members = {m.name: m for m in ac.members}
        self.members = members
        ref_member = members[ac.boundary.at.member]
        self.ref = self._node_pos(ref_member, ac.boundary.at.node)
        self.mass_items = []  # (mass kg, position rel. ref, file frame; rotary inertia (3, 3) kg m^2)
        for m in ac.members:
            p0, b1, dl, n = _line(m)
            sec = m.sections[0]
            mpl = sec.mass_matrix[0, 0]
            C = self._member_frame(m, b1)
            for e in range(n):
                mid = p0 + (e + 0.5) * dl * b1
                I = C @ sec.mass_matrix[3:6, 3:6] @ C.T * dl
                self.mass_items.append((mpl * dl, mid - self.ref, I))
        for pm in ac.point_masses:
            self.mass_items.append((pm.mass, self._node_pos(members[pm.at.member], pm.at.node) - self.ref
                                    + np.asarray(pm.offset, float), np.asarray(pm.inertia, float)))
        self.mass = sum(it[0] for it in self.mass_items)
        controls = [c.name for c in ac.controls]
        self.controls = controls
        self.strips = []  # (R, b, r_mc, r_ac, coeff, (control index, gain), r, span)
        for s in ac.aero.surfaces:
            p0, b1, dl, n = _line(members[s.member])
            R = _frame(b1, np.asarray(s.forward, float), s.incidence)
            lo, hi = s.elements or (1, n)
            for e in range(lo - 1, hi):
                mid = p0 + (e + 0.5) * dl * b1 - self.ref
                self.strips.append((R, 0.5 * s.chord, (s.elastic_axis - 0.5) * s.chord * R[:, 1],
                                    (s.elastic_axis - s.aerodynamic_center) * s.chord * R[:, 1],
                                    self._coeff(s), self._ctrl(s), mid, dl))
        for rs in ac.aero.rigid_surfaces:
            R = _frame(np.asarray(rs.span_direction, float), np.asarray(rs.forward, float), rs.incidence)
            node = self._node_pos(members[rs.at.member], rs.at.node) - self.ref
            r_ac = np.asarray(rs.offset, float)
            self.strips.append((R, 0.5 * rs.chord, r_ac - 0.25 * rs.chord * R[:, 1], r_ac, self._coeff(rs),
                                self._ctrl(rs), node, rs.span))
        self.fuselage = []  # (position, b1, dl, radius, cdf, cdp)
        for f in ac.aero.fuselages:
            p0, b1, dl, n = _line(members[f.member])
            rad = np.asarray(f.radius, float)
            assert np.ptp(rad) == 0, "constant radius only (no slender-body lift)"
            for e in range(n):
                self.fuselage.append((p0 + (e + 0.5) * dl * b1 - self.ref, b1, dl, rad[0], f.friction_drag,
                                      f.crossflow_drag))
        self.engines = [(self._node_pos(members[e.at.member], e.at.node) - self.ref,
                         np.asarray(e.direction, float) / np.linalg.norm(e.direction)) for e in ac.engines]

    @staticmethod
    def _member_frame(m, b1):
        hint = np.asarray(m.normal, float) if getattr(m, "normal", None) is not None else np.array([0, 0, 1.0])
        if abs(hint @ b1) > 0.99:
            hint = np.array([1.0, 0, 0])
        b2 = np.cross(hint, b1)
        b2 /= np.linalg.norm(b2)
        return np.column_stack([b1, b2, np.cross(b1, b2)])

    @staticmethod
    def _node_pos(m, node):
        p0, b1, dl, _n = _line(m)
        return p0 + (node - 1) * dl * b1

    @staticmethod
    def _coeff(s):
        af, c = s.airfoil, s.control
        return (af.Cl0, af.Cl_alpha, af.Cd0, af.Cm0, af.Cm_alpha, c.Cl_delta if c else 0.0, c.Cm_delta if c else 0.0,
                c.Cd_delta2 if c else 0.0)

    def _ctrl(self, s):
        c = s.control
        return (self.controls.index(c.control), c.gain) if c else (-1, 0.0)

    def loads(self, v, w, rho, controls, thrusts, g_file):
        """Total external force and moment about the reference node (file frame) of the aircraft
        moving at v, turning at w (file-frame body components), with gravity g_file (m/s^2)."""
        F, M = np.zeros(3), np.zeros(3)
        for R, b, r_mc, r_ac, coeff, (ci, gain), r, span in self.strips:
            delta = gain * controls[ci] if ci >= 0 else 0.0
            f, m = _strip(R, b, r_mc, r_ac, coeff, delta, v, w, r, rho)
            F += span * f
            M += span * m
        for r, b1, dl, rad, cdf, cdp in self.fuselage:
            ve = v + np.cross(w, r)
            vp = ve - (ve @ b1) * b1
            f = -rho * (rad * cdf * np.linalg.norm(ve) * ve + rad * cdp * np.linalg.norm(vp) * vp) * dl
            F += f
            M += np.cross(r, f)
        for (r, d), T in zip(self.engines, thrusts):
            F += T * d
            M += np.cross(r, T * d)
        for mass, r, _ in self.mass_items:
            F += mass * g_file
            M += np.cross(r, mass * g_file)
        return F, M

    def inertial(self, v, w):
        """Sum of m a and of the moments of m a (+ omega x I omega) in steady rotation, file frame."""
        F, M = np.zeros(3), np.zeros(3)
        for mass, r, I in self.mass_items:
            a = np.cross(w, v + np.cross(w, r))
            F += mass * a
            M += np.cross(r, mass * a) + np.cross(w, I @ w)
        return F, M

    def residual(self, alpha, beta, gamma, mu, chi_dot, gamma_dot, U, rho, controls, thrusts):
        """The six equations (force N, moment N m, file frame)."""
        R_nb = attitude(alpha, beta, gamma, mu)
        v = FLU @ (U * wind_to_body(alpha, beta)[:, 0])
        w_ned = np.array([0.0, gamma_dot, chi_dot])
        w = FLU @ (R_nb.T @ w_ned)
        g = FLU @ (R_nb.T @ np.array([0.0, 0.0, self.g]))
        F, M = self.loads(v, w, rho, controls, thrusts, g)
        Fi, Mi = self.inertial(v, w)
        return np.concatenate([F - Fi, M - Mi])
