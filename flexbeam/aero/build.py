"""Discretise an aircraft's aerodynamics onto its mesh: strips, rigid surfaces, fuselage elements.

Strip elements use the element's mid-length frame as host frame (the element averages of the
intrinsic unknowns live there to second order); rigid surfaces use their node's frame.

A strip's aerodynamic frame turns with the section: a2 is the surface's ``forward`` direction
made normal to the span, then turned about a1 by the member's built-in twist at the element's
mid-length (``twist_rad``, the same rotation that turns the cross-section frame b2, b3 about
b1) plus the surface's ``incidence_rad`` (an aerodynamic-only setting angle).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..model.aircraft import Aircraft, Arc, Member, Polyline
from ..structure.geometry import Mesh
from ..structure.rotations import cross, rotvec_exp
from .data import Airfoil, ControlEffect
from .params import StripParams
from .stall_model import moment_coefficients, separation_table


@dataclass(frozen=True, eq=False)
class AeroMesh:
    """Aerodynamic data attached to a mesh.

    Attributes
    ----------
    strip_elems : ndarray of int
        Element of each strip.
    strips : StripParams
        Host frame: the element's mid-length frame.
    rigid_nodes : ndarray of int
        Node of each rigid surface.
    rigid : StripParams
        Host frame: the node frame; loads are per unit span, times ``rigid_span``.
    rigid_span : ndarray
    fus_elems : ndarray of int
    fus_radius, fus_dradius, fus_cdf, fus_cdp : ndarray
        Mid-element radius (m), its slope along b1, and the drag coefficients.
    strip_surface : ndarray of int
        Index in ``aircraft.aero.surfaces`` of each strip's surface.
    """

    strip_elems: np.ndarray
    strips: StripParams
    rigid_nodes: np.ndarray
    rigid: StripParams
    rigid_span: np.ndarray
    fus_elems: np.ndarray
    fus_radius: np.ndarray
    fus_dradius: np.ndarray
    fus_cdf: np.ndarray
    fus_cdp: np.ndarray
    strip_surface: np.ndarray | None = None


def _aero_frame(C_host: np.ndarray, span: np.ndarray, forward: np.ndarray, incidence: float, key: str,
                source: str) -> np.ndarray:
    """Columns a1, a2, a3 in the host frame."""
    a1 = span / np.linalg.norm(span)
    f = forward - (forward @ a1) * a1
    if np.linalg.norm(f) < 1e-6:
        raise ConfigError("the forward direction is along the span; the leading edge is undefined",
                          source=source, key=key, hint="give a forward direction across the span")
    a2 = f / np.linalg.norm(f)
    a3 = cross(a1, a2)
    c, s = np.cos(incidence), np.sin(incidence)
    A = np.column_stack([a1, c * a2 + s * a3, -s * a2 + c * a3])
    return C_host.T @ A


def member_twist(m: Member) -> np.ndarray:
    """Built-in twist of every element of ``m`` at its mid-length, rad (about b1, right hand).

    Polyline: ``twist_rad`` interpolated linearly along each segment.  Arc: the start twist
    plus the twist rate k1 times the arc length to the element's mid-point.
    """
    g = m.geometry
    if isinstance(g, Polyline):
        out = []
        for s, n in enumerate(g.elements):
            th0, th1 = float(g.twist[s]), float(g.twist[s + 1])
            out += [th0 + (th1 - th0) * (j + 0.5) / n for j in range(n)]
        return np.array(out)
    assert isinstance(g, Arc)
    dl = g.length / g.elements
    return float(g.twist) + float(np.asarray(g.curvature, float)[0]) * dl * (np.arange(g.elements) + 0.5)


def _params(rows: list[dict]) -> StripParams:
    if not rows:
        z = np.zeros(0)
        return StripParams(R=np.zeros((0, 3, 3)), b=z, r_mc=np.zeros((0, 3)), r_ac=np.zeros((0, 3)),
                           Cl0=z, Cla=z, Cd0=z, Cm0=z, Cma=z, Cld=z, Cmd=z, Cdd2=z,
                           ctrl=np.zeros(0, dtype=int), gain=z)
    get = lambda k: np.array([r[k] for r in rows])  # noqa: E731
    tables, itab = [], []
    for r in rows:  # one entry per distinct table object; -1: the linear model
        tab = r["table"]
        if tab is None:
            itab.append(-1)
            continue
        ids = [id(t) for t in tables]
        if id(tab) not in ids:
            tables.append(tab)
            ids.append(id(tab))
        itab.append(ids.index(id(tab)))
    extra = {"tables": tuple(tables), "itab": np.array(itab, dtype=int)} if tables else {}
    stall = [r.get("stall") for r in rows]
    if any(st is not None for st in stall):  # dynamic stall: per table its separation data
        a0 = np.zeros(len(rows))
        seps = [None] * len(tables)
        K = np.zeros((len(rows), 2))  # moment-term coefficients, fitted to each table
        for j, r in enumerate(rows):
            if stall[j] is None:
                continue
            k = extra["itab"][j]
            a0[j] = tables[k].zero_lift_alpha()
            if seps[k] is None:
                seps[k] = separation_table(tables[k], r["Cla"], a0[j])
            K[j] = moment_coefficients(tables[k], seps[k], a0[j])
        extra.update(sep_tables=tuple(seps), bl=np.array([st is not None for st in stall]),
                     Tp=np.array([st.Tp if st is not None else 1.0 for st in stall]),
                     Tf=np.array([st.Tf if st is not None else 1.0 for st in stall]), alpha0=a0,
                     K1=K[:, 0].copy(), K2=K[:, 1].copy())
    return StripParams(R=get("R"), b=get("b"), r_mc=get("r_mc"), r_ac=get("r_ac"), Cl0=get("Cl0"),
                       Cla=get("Cla"), Cd0=get("Cd0"), Cm0=get("Cm0"), Cma=get("Cma"), Cld=get("Cld"),
                       Cmd=get("Cmd"), Cdd2=get("Cdd2"), ctrl=get("ctrl").astype(int), gain=get("gain"), **extra)


def _coefficients(af: Airfoil, ctl: ControlEffect | None, controls: list[str]) -> dict:
    out = {"Cl0": af.Cl0, "Cla": af.Cl_alpha, "Cd0": af.Cd0, "Cm0": af.Cm0, "Cma": af.Cm_alpha,
           "Cld": 0.0, "Cmd": 0.0, "Cdd2": 0.0, "ctrl": -1, "gain": 0.0, "table": af.table}
    if ctl is not None:
        out.update(Cld=ctl.Cl_delta, Cmd=ctl.Cm_delta, Cdd2=ctl.Cd_delta2, ctrl=controls.index(ctl.control),
                   gain=ctl.gain)
    return out


def build_aero(ac: Aircraft, mesh: Mesh) -> AeroMesh:
    """Strip, rigid-surface and fuselage data of ``ac`` on ``mesh``."""
    aero = ac.aero
    controls = [c.name for c in ac.controls]
    C_mid = mesh.C_start @ rotvec_exp(mesh.k, 0.5 * mesh.dl)
    strip_rows, strip_elems, strip_surface = [], [], []
    seen = set()
    members = {mb.name: mb for mb in ac.members}
    for i, s in enumerate(aero.surfaces):
        elems = mesh.member_elements[s.member]
        twist = member_twist(members[s.member])
        lo, hi = s.elements or (1, len(elems))
        for j in range(lo - 1, hi):
            e = elems[j]
            if e in seen:
                raise ConfigError(f"element {e} of member {s.member!r} is covered by two surfaces",
                                  source=ac.source, key=f"surfaces[{i}].elements",
                                  hint="give each surface its own element range")
            seen.add(e)
            # the section's built-in twist turns the strip with it; incidence adds to it
            R = _aero_frame(C_mid[e], C_mid[e][:, 0], np.asarray(s.forward, float), s.incidence + twist[j],
                            f"surfaces[{i}].forward", ac.source)
            a2 = R[:, 1]
            row = {"R": R, "b": 0.5 * s.chord, "r_mc": (s.elastic_axis - 0.5) * s.chord * a2,
                   "r_ac": (s.elastic_axis - s.aerodynamic_center) * s.chord * a2}
            row.update(_coefficients(s.airfoil, s.control, controls))
            if s.dynamic_stall is not None:
                if s.airfoil.table is None:
                    raise ConfigError(f"dynamic stall needs an airfoil table; airfoil {s.airfoil.name!r} has none",
                                      source=ac.source, key=f"surfaces[{i}].dynamic_stall",
                                      hint='give the airfoil a table (data = "naca0015_sk1981_re1e6" or alpha_rad, '
                                           "Cl, Cd arrays)")
                if aero.inflow_states == 0:
                    raise ConfigError("dynamic stall needs the unsteady strip model (its attached-flow lag is "
                                      "Peters' inflow)", source=ac.source, key=f"surfaces[{i}].dynamic_stall",
                                      hint="set [aerodynamics] inflow_states = 6 (or more)")
                row["stall"] = s.dynamic_stall
            strip_rows.append(row)
            strip_elems.append(e)
            strip_surface.append(i)
    rigid_rows, rigid_nodes, spans = [], [], []
    for i, r in enumerate(aero.rigid_surfaces):
        n = mesh.node(r.at)
        C = mesh.node_frame[n]
        R = _aero_frame(C, np.asarray(r.span_direction, float), np.asarray(r.forward, float), r.incidence,
                        f"rigid_surfaces[{i}].forward", ac.source)
        r_ac = C.T @ np.asarray(r.offset, float)
        row = {"R": R, "b": 0.5 * r.chord, "r_ac": r_ac, "r_mc": r_ac - 0.25 * r.chord * R[:, 1]}
        row.update(_coefficients(r.airfoil, r.control, controls))
        rigid_rows.append(row)
        rigid_nodes.append(n)
        spans.append(r.span)
    fe, fr, fdr, fcf, fcp = [], [], [], [], []
    for f in aero.fuselages:
        elems = mesh.member_elements[f.member]
        rad = np.asarray(f.radius, float)
        for j, e in enumerate(elems):
            fe.append(e)
            fr.append(0.5 * (rad[j] + rad[j + 1]))
            fdr.append((rad[j + 1] - rad[j]) / mesh.dl[e])
            fcf.append(f.friction_drag)
            fcp.append(f.crossflow_drag)
    return AeroMesh(strip_elems=np.array(strip_elems, dtype=int), strips=_params(strip_rows),
                    rigid_nodes=np.array(rigid_nodes, dtype=int), rigid=_params(rigid_rows),
                    rigid_span=np.array(spans, dtype=float), fus_elems=np.array(fe, dtype=int),
                    fus_radius=np.array(fr), fus_dradius=np.array(fdr), fus_cdf=np.array(fcf),
                    fus_cdp=np.array(fcp), strip_surface=np.array(strip_surface, dtype=int))
