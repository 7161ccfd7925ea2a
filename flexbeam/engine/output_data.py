"""The data the compiled outputs and gust field need ("out.*" and "gust.*" arrays).

:func:`output_arrays` writes, from a :class:`flexbeam.System`, everything
``fmu_src/engine/outputs.c`` and ``gust.c`` need to evaluate the FMU's output signals and the
per-station 1-cos gust wind each step without Python: the mesh geometry for shape recovery
(:func:`flexbeam.analysis.shape.recover_shape`, with its traversal order precomputed here), the body
axes of :class:`flexbeam.timedomain.simulate._Outputs`, the state and input indices it reads, and the
output table of :func:`flexbeam.system.signals.output_signals` (which quantity, times which scale,
plus which offset).

The C side computes a fixed vector of *quantities* (:data:`QUANTITIES` then four per member:
file-frame position, quaternion, Euler angles in rad, body velocities and rates in the body
axes x forward, y left, z up, airspeed, alpha, beta in rad, load factor, tip deflection and
root moments); a table entry of an output is ``value = factor * quantity + offset``.  An output
entry with a ``source`` (today's :func:`flexbeam.system.signals.output_signals`: a key of
``flexbeam.timedomain.simulate._Outputs`` times a ``scale``) maps through :func:`sources`; an entry without
one (the signal already in its unit and NED sign, as the evaluator computes it under the
signal's own name) maps through :func:`signal_quantities`.  These two tables are the only places
that know the evaluator's keys.
"""
from __future__ import annotations

import numpy as np

from ..system.signals import (QUATERNION, SIDESLIP_LIMIT_RAD, _limits, output_signals, surface_names,
                              validity_signals)

RAD2DEG = 180.0 / np.pi
#: The global quantities the C engine computes, in order (then per member: tip_dz, M1, M2, M3).
QUANTITIES = ("x", "y", "z", "q_w", "q_x", "q_y", "q_z", "roll", "pitch", "yaw", "u", "v", "w",
              "p", "q", "r", "airspeed", "alpha", "beta", "load_factor")
N_GLOBAL = len(QUANTITIES)
PER_MEMBER = ("tip_dz", "M1", "M2", "M3")
#: Offset kinds of an output entry: none, or the initial altitude parameter.
OFFSET_NONE, OFFSET_ALTITUDE = 0, 1


def sources(system) -> dict[str, tuple[int, float]]:
    """Key of :class:`flexbeam.timedomain.simulate._Outputs` -> (index into the C quantity vector, factor).

    The factor converts the C quantity (SI, radians) to the unit of that key (degrees for the
    ``*_deg`` keys).  Repoint this one table when the evaluator's keys change.

    Parameters
    ----------
    system : flexbeam.System

    Returns
    -------
    dict
    """
    q = {name: i for i, name in enumerate(QUANTITIES)}
    table = {"x_m": (q["x"], 1.0), "y_m": (q["y"], 1.0), "z_m": (q["z"], 1.0),
             "q_w": (q["q_w"], 1.0), "q_x": (q["q_x"], 1.0), "q_y": (q["q_y"], 1.0), "q_z": (q["q_z"], 1.0),
             "roll_deg": (q["roll"], RAD2DEG), "pitch_deg": (q["pitch"], RAD2DEG), "yaw_deg": (q["yaw"], RAD2DEG),
             "u_m_s": (q["u"], 1.0), "v_m_s": (q["v"], 1.0), "w_m_s": (q["w"], 1.0),
             "p_rad_s": (q["p"], 1.0), "q_rad_s": (q["q"], 1.0), "r_rad_s": (q["r"], 1.0),
             "airspeed_m_s": (q["airspeed"], 1.0), "alpha_deg": (q["alpha"], RAD2DEG),
             "beta_deg": (q["beta"], RAD2DEG), "load_factor": (q["load_factor"], 1.0)}
    for k, name in enumerate(system.mesh.member_nodes):
        base = N_GLOBAL + len(PER_MEMBER) * k
        table[f"tip_dz_{name}_m"] = (base, 1.0)
        for j in (1, 2, 3):
            table[f"root_M{j}_{name}_Nm"] = (base + j, 1.0)
    return table


def signal_quantities(system) -> dict[str, tuple[int, float]]:
    """Signal name of :func:`flexbeam.system.signals.output_signals` -> (index into the C quantity
    vector, factor to the signal's NED sign and unit), for table entries without a ``source``.

    Parameters
    ----------
    system : flexbeam.System

    Returns
    -------
    dict
    """
    from ..system.signals import identifier

    q = {name: i for i, name in enumerate(QUANTITIES)}
    table = {"north_m": (q["x"], 1.0), "east_m": (q["y"], -1.0), "down_m": (q["z"], -1.0),
             "altitude_m": (q["z"], 1.0), "roll_rad": (q["roll"], 1.0), "pitch_rad": (q["pitch"], 1.0),
             "yaw_rad": (q["yaw"], 1.0), "u_m_s": (q["u"], 1.0), "v_m_s": (q["v"], -1.0), "w_m_s": (q["w"], -1.0),
             "p_rad_s": (q["p"], 1.0), "q_rad_s": (q["q"], -1.0), "r_rad_s": (q["r"], -1.0),
             "airspeed_m_s": (q["airspeed"], 1.0), "alpha_rad": (q["alpha"], 1.0), "beta_rad": (q["beta"], -1.0),
             "load_factor": (q["load_factor"], 1.0),
             "node_quat_w": (q["q_w"], 1.0), "node_quat_x": (q["q_x"], 1.0), "node_quat_y": (q["q_y"], 1.0),
             "node_quat_z": (q["q_z"], 1.0)}
    for k, name in enumerate(system.mesh.member_nodes):
        base, m = N_GLOBAL + len(PER_MEMBER) * k, identifier(name)
        table[f"tip_dz_{m}_m"] = (base, 1.0)
        for j in (1, 2, 3):
            table[f"root_M{j}_{m}_Nm"] = (base + j, 1.0)
    base = N_GLOBAL + len(PER_MEMBER) * len(system.mesh.member_nodes)
    for v in validity_signals(system):
        table[v["name"]] = (base + v["surface"], 1.0)
    return table


def validity_arrays(system) -> dict[str, np.ndarray]:
    """The validity monitoring's "out.*" arrays (``fmu_src/engine/outputs.h``): the surfaces of
    :func:`flexbeam.system.signals.surface_names` with their ranges of angle of attack (an
    airfoil table's range, else the attached range alpha_stall_rad; +-inf for a table over the
    whole circle), the surface of each strip and the sideslip limit.  Nothing without
    aerodynamics.

    Parameters
    ----------
    system : flexbeam.System

    Returns
    -------
    dict of str -> ndarray
    """
    if system.aero is None:
        return {}
    ac, am = system.aircraft, system.aero.am
    names = surface_names(ac)
    airfoils = [s.airfoil for s in ac.aero.surfaces] + [r.airfoil for r in ac.aero.rigid_surfaces]
    lims = [_limits(af) for af in airfoils]
    n_strips = len(am.strip_elems)
    strip_surface = (np.asarray(am.strip_surface, np.int32) if am.strip_surface is not None
                     else np.zeros(n_strips, np.int32))
    return {
        "out.n_surfaces": np.int32(len(names)),
        "out.n_rigid": np.int32(len(ac.aero.rigid_surfaces)),
        "out.strip_surface": strip_surface.reshape(n_strips),
        "out.alpha_low": np.array([lo for lo, _, _ in lims], float).reshape(len(names)),
        "out.alpha_high": np.array([hi for _, hi, _ in lims], float).reshape(len(names)),
        "out.alpha_bound": np.array([af.table is not None for af in airfoils], np.int32).reshape(len(names)),
        "out.sideslip_limit_rad": np.float64(SIDESLIP_LIMIT_RAD),
        "out.surface_names": _name_codes(names),
    }


def body_axes(system) -> tuple[np.ndarray, np.ndarray, float]:
    """Body axes B (columns x forward, y left, z up, file frame), the up unit vector and |g|,
    as :class:`flexbeam.timedomain.simulate._Outputs` derives them from the gravity vector."""
    g = np.asarray(system.aircraft.gravity, float)
    gn = float(np.linalg.norm(g))
    down = g / gn if gn > 0 else np.array([0.0, 0.0, -1.0])
    fwd = np.array([1.0, 0.0, 0.0]) - down[0] * down
    fwd = fwd / np.linalg.norm(fwd)
    up = -down
    left = np.cross(up, fwd)
    return np.column_stack([fwd, left, up]), up, gn


def member_roots(system) -> dict[str, int]:
    """Per member, the local index of its node nearest the reference node (as ``_Outputs``)."""
    m = system.mesh
    out = {}
    for name, nodes in m.member_nodes.items():
        d = np.linalg.norm(m.node_pos[nodes] - m.node_pos[system.root], axis=1)
        out[name] = int(np.argmin(d))
    return out


def output_arrays(system, outputs: list[dict] | None = None, constants: dict | None = None,
                  initial_altitude_m: float = 0.0) -> dict[str, np.ndarray]:
    """The "out.*" and "gust.*" arrays of ``system`` for the compiled outputs and gust field.

    Parameters
    ----------
    system : flexbeam.System
    outputs : list of dict, optional
        Output table (entries with ``name``, optionally ``source`` and ``scale``, and
        ``offset_parameter``); default :func:`flexbeam.system.signals.output_signals`.  Entries whose
        source or name is a key of ``constants`` (e.g. ``"trim:thrust"``) are constants.
    constants : dict, optional
        Values of constant outputs by source or name (e.g. ``{"trim:thrust": 3.2}``), times the
        entry's ``scale`` if it has one.
    initial_altitude_m : float
        Start value of the parameter added to the outputs whose ``offset_parameter`` is
        ``initial_altitude_m`` (the C side can change it: ``fb_outputs_set_altitude``).

    Returns
    -------
    dict of str -> ndarray
        Frames are C^{iB} matrices (columns b1 b2 b3, file frame); indices are 0-based into
        the state x, its rate xdot and the inputs u (the layout of :mod:`flexbeam.structure.state`).

    Raises
    ------
    ValueError
        An output's source is neither a key of ``_Outputs`` nor a given constant, or an
        ``offset_parameter`` other than ``initial_altitude_m``.
    """
    s, m, L = system, system.mesh, system.layout
    outputs = output_signals(system) if outputs is None else outputs
    constants = constants or {}
    r = s.root
    B, up, g = body_axes(system)
    ev, nv = L.elem_vars(), L.node_vars()
    order, forward = system.walk()
    roots = member_roots(system)
    tip, root_M = [], []
    for name, nodes in m.member_nodes.items():
        und = B.T @ (m.node_pos[nodes] - m.node_pos[r]).T
        tip.append(int(nodes[int(np.argmax(np.linalg.norm(und, axis=0)))]))
        k, elems = roots[name], m.member_elements[name]
        root_M.append(ev[elems[k], 3:6] if k < len(elems) else ev[elems[-1], 9:12])
    src, by_name = sources(system), signal_quantities(system)
    qty, scale, offset, kind = [], [], [], []
    for o in outputs:
        key = o.get("source")
        if key is None and o["name"] in by_name:
            i, f = by_name[o["name"]]
            qty.append(i)
            scale.append(f)
            offset.append(0.0)
        elif key in src:
            i, f = src[key]
            qty.append(i)
            scale.append(f * float(o.get("scale", 1.0)))
            offset.append(0.0)
        elif key in constants or o["name"] in constants:
            qty.append(-1)
            scale.append(0.0)
            offset.append(float(o.get("scale", 1.0)) * float(constants[key if key in constants else o["name"]]))
        else:
            raise ValueError(f"output {o['name']!r} (source {key!r}) is not a quantity of the compiled outputs "
                             f"({sorted(src) if key else sorted(by_name)}) nor a given constant "
                             f"({sorted(constants)})")
        par = o.get("offset_parameter")
        if par is None:
            kind.append(OFFSET_NONE)
        elif par == "initial_altitude_m":
            kind.append(OFFSET_ALTITUDE)
        else:
            raise ValueError(f"output {o['name']!r}: offset parameter {par!r} is not supported by the compiled "
                             "outputs (only initial_altitude_m)")
    n_members = len(m.member_nodes)
    validity = validity_arrays(system)
    n_surfaces = int(validity.get("out.n_surfaces", 0))
    arrays = {
        "out.n_x": np.int32(L.n_x), "out.n_u": np.int32(L.n_u),
        "out.n_nodes": np.int32(m.n_nodes), "out.n_elements": np.int32(m.n_elements),
        "out.root": np.int32(r), "out.n_members": np.int32(n_members),
        "out.n_quantities": np.int32(N_GLOBAL + len(PER_MEMBER) * n_members + n_surfaces),
        "out.C_ref": m.node_frame[r], "out.B": B, "out.g": np.float64(g),
        "out.g_vec": -up * g,  # gravity in the file frame at zero attitude, as _Outputs forms it
        "out.V_idx": nv[r, 0:3], "out.W_idx": nv[r, 3:6], "out.Vdot_idx": nv[r, 0:3],
        "out.u_wind": np.arange(L.u_wind.start, L.u_wind.stop),
        "out.elem_vars": ev, "out.elem_nodes": m.elem_nodes, "out.T": m.T, "out.k": m.k, "out.dl": m.dl,
        "out.compliance": m.compliance, "out.node_pos": m.node_pos, "out.node_frame": m.node_frame,
        "out.walk_order": order, "out.walk_forward": forward.astype(np.int32),
        "out.tip_node": np.array(tip, dtype=np.int32).reshape(n_members),
        "out.root_M_idx": np.array(root_M, dtype=np.int32).reshape(n_members, 3),
        "out.table_quantity": np.array(qty, dtype=np.int32).reshape(len(outputs)),
        "out.table_scale": np.array(scale, dtype=float).reshape(len(outputs)),
        "out.table_offset": np.array(offset, dtype=float).reshape(len(outputs)),
        "out.table_offset_kind": np.array(kind, dtype=np.int32).reshape(len(outputs)),
        "out.initial_altitude_m": np.float64(initial_altitude_m),
        "out.names": _name_codes([o["name"] for o in outputs]),
    }
    arrays.update(validity)
    arrays.update(gust_arrays(system))
    return arrays


def _name_codes(names: list[str]) -> np.ndarray:
    """Names as int32 character codes, each followed by a 0 (the data file holds numbers only)."""
    raw = b"".join(n.encode("ascii") + b"\0" for n in names)
    return np.frombuffer(raw, dtype=np.uint8).astype(np.int32) if raw else np.zeros(0, np.int32)


def output_names(system, outputs: list[dict] | None = None) -> list[str]:
    """Names of the compiled output vector's entries, in order (the table's ``name``s)."""
    return [o["name"] for o in (output_signals(system) if outputs is None else outputs)]


def gust_arrays(system) -> dict[str, np.ndarray]:
    """The "gust.*" arrays: the aerodynamic stations (strips, fuselage elements, rigid surfaces,
    in the order of the per-station wind inputs) and where their wind goes in u.

    Station positions are those of :func:`flexbeam.timedomain.simulate._station_positions`: element
    mid-points, and rigid surfaces' node plus their aerodynamic centre offset ``r_ac`` (node
    frame), relative to the reference node, file frame.  With the Kuessner gust model the strips
    sit at their leading edges: ``gust.leading_edge`` = 1 and ``gust.strip_r_le`` (n_strips, 3),
    the offset r_mc + b a2 from the strip's host point to its leading edge in the element's
    mid-length frame.
    """
    L = system.layout
    am = system.aero.am if system.aero is not None else None
    if am is None:
        elems, rnodes, r_ac, n_strip, n_fus = np.zeros(0, int), np.zeros(0, int), np.zeros((0, 3)), 0, 0
    else:
        n_strip, n_fus = len(am.strip_elems), len(am.fus_elems)
        elems = np.concatenate([am.strip_elems, am.fus_elems]).astype(int)
        rnodes = np.asarray(am.rigid_nodes, int) if am.rigid.n else np.zeros(0, int)
        r_ac = np.asarray(am.rigid.r_ac, float).reshape(-1, 3) if am.rigid.n else np.zeros((0, 3))
    # (the condition of flexbeam.timedomain.simulate._station_positions)
    leading = bool(am is not None and am.strips.n and system.aircraft.aero.gust_model == "kuessner")
    r_le = (np.asarray(am.strips.r_mc + am.strips.b[:, None] * am.strips.R[:, :, 1], float).reshape(-1, 3)
            if leading else np.zeros((0, 3)))
    n = len(elems) + len(rnodes)
    if n != L.n_stations:
        raise ValueError(f"{n} aerodynamic stations but the layout has {L.n_stations} per-station winds")
    return {
        "gust.n_stations": np.int32(n),
        "gust.kind_offsets": np.array([0, n_strip, n_strip + n_fus], dtype=np.int32),
        "gust.u_offset": np.int32(L.u_station_wind.start),
        "gust.elems": elems.astype(np.int32),
        "gust.rigid_nodes": rnodes.astype(np.int32),
        "gust.rigid_r_ac": r_ac,
        "gust.C_ref": system.mesh.node_frame[system.root],
        "gust.leading_edge": np.int32(leading),
        "gust.strip_r_le": r_le,
    }


def signal_table(system) -> list[dict]:
    """The engine's output table: the signals of :func:`flexbeam.system.signals.output_signals` then the
    quaternion ``node_quat_w/x/y/z``, in the order of :meth:`flexbeam.timedomain.outputs.OutputEvaluator.names`,
    then the validity outputs ``max_alpha_<surface>_rad`` (:func:`flexbeam.system.signals.validity_signals`)
    (entries without a ``source``: they map through :func:`signal_quantities`).

    Parameters
    ----------
    system : flexbeam.System

    Returns
    -------
    list of dict
    """
    return (list(output_signals(system)) + [{"name": q} for q in QUATERNION]
            + [{"name": v["name"]} for v in validity_signals(system)])
