"""Named input and output signals of a free aircraft: the one vocabulary of the project.

One table, shared by :func:`flexbeam.simulate`, the FMU, the linear models and the
co-simulation, so that a controller designed on :func:`flexbeam.linearize` plugs into the FMU and
the co-simulation without renaming, and a simulation's CSV reads like the FMU's.  Axes: inputs
and outputs use NED conventions (north along the initial heading, east, down; body x forward,
y right, z down); flexbeam's own vectors are in the file frame (x forward, y left, z up), hence
the signs.

Each input is a dict with ``name``, ``unit``, ``description``, ``start`` and how it maps into
flexbeam's input vector (``kind``: control, thrust, density, wind; ``index``, ``sign``; see
:func:`input_slot`).  Each output is a dict with ``name``, ``unit``, ``description`` and
``variability``; :class:`flexbeam.timedomain.outputs.OutputEvaluator` computes them under these names.
"""
from __future__ import annotations

import re

import numpy as np

#: Outputs of the reference node's attitude quaternion [w, x, y, z] (node frame -> inertial file
#: frame), after the signals of :func:`output_signals` in a time history and the engine's table.
QUATERNION = ("node_quat_w", "node_quat_x", "node_quat_y", "node_quat_z")
SIDESLIP_LIMIT_RAD = float(np.radians(20.0))
"""Sideslip beyond which a run is reported: 20 deg, a judgement (not a published bound) of
where the independence principle of strip theory and a cross-flow drag stop describing a
yawed aircraft."""


def identifier(name: str) -> str:
    """A variable-name-safe version of a name from the aircraft file (letters, digits, _).

    Parameters
    ----------
    name : str

    Returns
    -------
    str
    """
    out = re.sub(r"[^A-Za-z0-9_]", "_", str(name))
    return out if out and not out[0].isdigit() else f"_{out}"


def input_signals(system, u_trim: np.ndarray) -> list[dict]:
    """The named inputs of ``system``: controls, thrust per engine, density, wind (NED).

    Parameters
    ----------
    system : flexbeam.System
    u_trim : ndarray
        Input vector of the operating point (the start values).

    Returns
    -------
    list of dict
    """
    ac, L = system.aircraft, system.layout
    tr_u = np.asarray(u_trim, float)
    inputs = []
    for i, c in enumerate(ac.controls):
        lo, hi = map(float, c.limits)
        inputs.append(dict(name=f"{identifier(c.name)}_rad", kind="control", index=i, control=c.name, unit="rad",
                           start=float(tr_u[L.u_controls.start + i]),
                           description=f"Deflection of control {c.name!r}, within [{lo:g}, {hi:g}] rad "
                                       "(default: the trim value)"))
    for k, e in enumerate(ac.engines):
        inputs.append(dict(name=f"thrust_{identifier(e.name)}_N", kind="thrust", index=k, unit="N",
                           start=float(tr_u[L.u_thrust.start + k]),
                           description=f"Thrust of engine {e.name!r} along its (turning) thrust line "
                                       "(default: the trim value)"))
    inputs.append(dict(name="density_kg_m3", kind="density", unit="kg/m3", start=float(tr_u[L.u_density]),
                       description="Air density, >= 0 (default: the trim density)"))
    for comp, k, sign in (("north", 0, 1.0), ("east", 1, -1.0), ("down", 2, -1.0)):
        inputs.append(dict(name=f"wind_{comp}_m_s", kind="wind", index=k, sign=sign, unit="m/s", start=0.0,
                           description=f"Uniform wind velocity, {comp} component (NED axes of the start: "
                                       "north along the initial heading), a gust added to the start's wind "
                                       "(still air in flight, the tunnel flow of a clamped wing)"))
    return inputs


def input_slot(spec: dict, layout) -> tuple[int, float]:
    """Where an input of :func:`input_signals` goes in flexbeam's input vector.

    Parameters
    ----------
    spec : dict
        An entry of :func:`input_signals`.
    layout : flexbeam.structure.state.Layout

    Returns
    -------
    (int, float)
        Index in the input vector and the sign from the signal to it (NED to file axes).
    """
    kind, k = spec["kind"], spec.get("index", 0)
    if kind == "control":
        return layout.u_controls.start + k, 1.0
    if kind == "thrust":
        return layout.u_thrust.start + k, 1.0
    if kind == "density":
        return layout.u_density, 1.0
    if kind == "wind":
        return layout.u_wind.start + k, float(spec["sign"])
    raise ValueError(f"input {spec['name']!r} has kind {kind!r}, which has no place in the input vector")


def output_entry(name, unit, description, variability="continuous", **extra) -> dict:
    """One output-table entry (see :func:`output_signals`).

    Parameters
    ----------
    name, unit, description : str
    variability : str
        FMI variability ("continuous" or "discrete").
    **extra
        Further keys (e.g. ``offset_parameter``).

    Returns
    -------
    dict
    """
    return dict(name=name, unit=unit, description=description, variability=variability, **extra)


def output_signals(system) -> list[dict]:
    """The named outputs of ``system`` (NED body axes, SI units).

    Parameters
    ----------
    system : flexbeam.System

    Returns
    -------
    list of dict
        ``name``, ``unit``, ``description``, ``variability`` and for the altitude
        ``offset_parameter`` (the FMU parameter added to the climb since the start).
    """
    out = output_entry
    outputs = [
        out("north_m", "m", "Reference node position, north (initial heading)"),
        out("east_m", "m", "Reference node position, east"),
        out("down_m", "m", "Reference node position, down"),
        out("altitude_m", "m", "Altitude of the reference node (in the FMU initial_altitude_m + climb; "
                                "elsewhere the climb since the start)",
            offset_parameter="initial_altitude_m"),
        out("roll_rad", "rad", "Roll angle (aerospace z-y-x Euler angles, body x forward, y right, z down, "
                               "relative to NED)"),
        out("pitch_rad", "rad", "Pitch angle (nose up positive)"),
        out("yaw_rad", "rad", "Yaw (heading) angle relative to the initial heading"),
        out("u_m_s", "m/s", "Inertial velocity of the reference node, body x (forward)"),
        out("v_m_s", "m/s", "Inertial velocity of the reference node, body y (right)"),
        out("w_m_s", "m/s", "Inertial velocity of the reference node, body z (down)"),
        out("p_rad_s", "rad/s", "Angular velocity of the reference node, body x (roll rate)"),
        out("q_rad_s", "rad/s", "Angular velocity of the reference node, body y right (pitch rate)"),
        out("r_rad_s", "rad/s", "Angular velocity of the reference node, body z down (yaw rate)"),
        out("airspeed_m_s", "m/s", "Airspeed at the reference node"),
        out("alpha_rad", "rad", "Angle of attack at the reference node"),
        out("beta_rad", "rad", "Sideslip angle at the reference node (wind from the right positive)"),
        out("load_factor", None, "Load factor: specific force over g, signed by its body-up component "
                                 "(1 in steady level flight)"),
    ]
    for name in system.mesh.member_nodes:
        m = identifier(name)
        outputs.append(out(f"tip_dz_{m}_m", "m",
                           f"Tip deflection of member {name!r}, body up, relative to the undeformed shape"))
        for j in (1, 2, 3):
            outputs.append(out(f"root_M{j}_{m}_Nm", "N.m",
                               f"Internal moment M{j} (beam frame) at the root of member {name!r} "
                               "(its node nearest the reference node)"))
    return outputs


def validity_signals(system) -> list[dict]:
    """The validity outputs of ``system``: ``max_alpha_<surface>_rad`` per lifting surface, then
    per rigid surface (:mod:`flexbeam.timedomain.validity`), none without aerodynamics.

    Each is the signed angle of attack of largest magnitude among the surface's strips, as their
    loads see it (effective wind, inflow, pitch rate), rad; ``surface`` is its index in
    :func:`flexbeam.timedomain.validity.surface_names`.

    Parameters
    ----------
    system : flexbeam.System

    Returns
    -------
    list of dict
    """
    if system.aero is None:
        return []

    return [output_entry(f"max_alpha_{n}_rad", "rad",
                         f"Angle of attack of largest magnitude (signed) among the strips of surface {n!r}, "
                         "as their loads see it; compare with the range its airfoil data describe "
                         "(validity monitoring)", surface=k)
            for k, n in enumerate(surface_names(system.aircraft))]


def surface_names(aircraft) -> list[str]:
    """Output names of the lifting surfaces, then of the rigid surfaces, of ``aircraft``."""
    surfaces = aircraft.aero.surfaces
    count: dict[str, int] = {}
    for s in surfaces:
        count[s.member] = count.get(s.member, 0) + 1
    seen: dict[str, int] = {}
    names = []
    for s in surfaces:
        if count[s.member] == 1:
            names.append(identifier(s.member))
        else:
            seen[s.member] = seen.get(s.member, 0) + 1
            names.append(f"{identifier(s.member)}_{seen[s.member]}")
    return names + [identifier(r.name) for r in aircraft.aero.rigid_surfaces]


def _limits(airfoil) -> tuple[float, float, str]:
    """(low, high) angle of attack the airfoil's model describes, rad, and what bounds it."""
    if airfoil.table is not None:
        lo, hi = airfoil.table.alpha_range
        return lo, hi, "its airfoil table's range"
    return -airfoil.alpha_stall, airfoil.alpha_stall, "the attached range alpha_stall_rad (no stall model)"


def validity_limits(aircraft) -> dict:
    """Per surface name of ``aircraft`` (:func:`surface_names`): ``(low_rad, high_rad, bound)``,
    the range of angle of attack its model describes and what sets it."""
    airfoils = [s.airfoil for s in aircraft.aero.surfaces] + [r.airfoil for r in aircraft.aero.rigid_surfaces]
    return dict(zip(surface_names(aircraft), map(_limits, airfoils)))
