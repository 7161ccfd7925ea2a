"""Modifiers of the flight condition, payload, loads, stiffness and tail of an aircraft.

Each is a pure function ``(Aircraft, value, options) -> Aircraft``, registered as a
parameter kind in :data:`flexbeam.sweep.parameters.PARAMETERS`.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..errors import ConfigError
from ..model.aircraft import Aircraft, NodalLoad, NodeRef, PointMass, Section
from .members import _frozen, _sections_scaled
from .options import VALUES_KEY, _member_or_error, _Options, _positive


def set_airspeed(aircraft: Aircraft, value: float, options: dict | None = None) -> Aircraft:
    """Set the trim airspeed (``[flight] airspeed_m_s``); the structure is unchanged.

    Parameters
    ----------
    aircraft : Aircraft
    value : float
        Airspeed, m/s (> 0).
    options : dict, optional
        None are used.

    Returns
    -------
    Aircraft
    """
    U = _positive(value, "airspeed (m/s)", None)
    return replace(aircraft, flight=replace(aircraft.flight, airspeed=U))


def payload_weights(n_nodes: int, centre: int, value: float) -> np.ndarray:
    """Weights of a symmetric payload spread (seed Eq. 29, generalised to fractional widths).

    The half-width is ``h = value * s`` nodes, with ``s`` the number of nodes on the shorter
    side of ``centre``.  Nodes with ``|i - centre| <= floor(h)`` weigh 1, the next node on
    each side ``h - floor(h)``, the others 0.  ``value = 0`` puts everything at the centre,
    ``value = 1`` (centre in the middle) spreads it evenly over every node, and an integer
    ``h`` gives the seed's equal masses ``M / (2 h + 1)`` on nodes ``centre - h .. centre + h``.

    Parameters
    ----------
    n_nodes : int
        Nodes of the member.
    centre : int
        1-based centre node.
    value : float
        Spread, 0..1.

    Returns
    -------
    ndarray, shape (n_nodes,)
        Weights (not normalised); node ``i`` (1-based) is entry ``i - 1``.
    """
    side = min(centre - 1, n_nodes - centre)
    h = float(value) * side
    k = math.floor(h + 1e-9)
    frac = h - k if h - k > 1e-9 else 0.0
    d = np.abs(np.arange(1, n_nodes + 1) - centre)
    w = np.where(d <= k, 1.0, 0.0)
    w[d == k + 1] = frac
    return w


def spread_payload(aircraft: Aircraft, value: float, options: dict | None = None) -> Aircraft:
    """Redistribute the payload symmetrically about a node (parameter ``payload_spread``).

    The point masses named in option ``names`` (default: every point mass whose name starts
    with "payload") are removed and their total mass is put on the nodes of member
    ``member`` (default "wing") with the weights of :func:`payload_weights` about node
    ``centre`` (default the middle node).  Their mass-weighted mean offset is kept and their
    summed rotary inertia is shared in proportion to the mass.  The new point masses are
    named ``payload<node>`` (``<first name><node>`` when ``names`` is given).

    Parameters
    ----------
    aircraft : Aircraft
    value : float
        Spread, 0 (all at the centre, seed payload case 2) .. 1 (evenly on every node,
        case 1).
    options : dict, optional
        ``names`` (list of str), ``member`` (str), ``centre`` (int, 1-based node).

    Returns
    -------
    Aircraft

    Raises
    ------
    ConfigError
        If no point mass matches, a name or member is unknown, or ``value`` is outside 0..1.
    """
    opts = _Options(options, None)
    names = opts.strings("names", None)
    if names is None:
        chosen = [p for p in aircraft.point_masses if p.name.startswith("payload")]
        label = "payload"
        if not chosen:
            raise opts.error("names", "no point mass has a name starting with 'payload'",
                             "name the payload point masses in names = [...]")
    else:
        known = [p.name for p in aircraft.point_masses]
        for n in names:
            if n not in known:
                raise opts.error("names", f"no point mass named {n!r}; point masses are {known}")
        chosen = [p for p in aircraft.point_masses if p.name in names]
        label = names[0]
    member = _member_or_error(aircraft, opts.string("member", "wing"), opts)
    n = member.n_nodes
    centre = opts.integer("centre", (n + 1) // 2)
    if not 1 <= centre <= n:
        raise opts.error("centre", f"centre node {centre} is outside 1..{n} of member {member.name!r}")
    v = float(value)
    if not (np.isfinite(v) and -1e-12 <= v <= 1.0 + 1e-12):
        raise ConfigError(f"payload spread must be in 0..1, got {value!r}", key=VALUES_KEY,
                          hint="0 puts the payload at the centre node, 1 spreads it over every node")
    w = payload_weights(n, centre, min(max(v, 0.0), 1.0))
    total = float(sum(p.mass for p in chosen))
    offset = sum(p.mass * np.asarray(p.offset, float) for p in chosen) / total
    inertia = sum(np.asarray(p.inertia, float) for p in chosen)
    new = tuple(PointMass(at=NodeRef(member.name, int(i) + 1), mass=total * w[i] / w.sum(), offset=_frozen(offset),
                          inertia=_frozen(inertia * w[i] / w.sum()), name=f"{label}{int(i) + 1}")
                for i in np.flatnonzero(w > 0))
    ids = {id(p) for p in chosen}
    kept = tuple(p for p in aircraft.point_masses if id(p) not in ids)
    return replace(aircraft, point_masses=kept + new)


def apply_moments(aircraft: Aircraft, value: float, options: dict | None = None) -> Aircraft:
    """Add a pair of opposite follower moments (parameter ``applied_moment``).

    A moment ``+value * axis`` at the first of ``nodes`` and ``-value * axis`` at the
    second, both follower loads (they turn with their nodes), named "sweep_moment+" and
    "sweep_moment-" and added to the file's loads.  For the flying wing (left tip first,
    axis +x forward) a positive value bends the outer wings up: the U deepens.

    Parameters
    ----------
    aircraft : Aircraft
    value : float
        Moment, N m.
    options : dict, optional
        ``axis`` (3 numbers, file frame, normalised; default [1, 0, 0]), ``member`` (default
        "wing"), ``nodes`` (two 1-based nodes, default [7, 17]).

    Returns
    -------
    Aircraft
    """
    opts = _Options(options, None)
    axis = opts.vector("axis", [1.0, 0.0, 0.0])
    axis = axis / np.linalg.norm(axis)
    member = _member_or_error(aircraft, opts.string("member", "wing"), opts)
    nodes = opts.integers("nodes", [7, 17], 2)
    for nd in nodes:
        if not 1 <= nd <= member.n_nodes:
            raise opts.error("nodes", f"node {nd} is outside 1..{member.n_nodes} of member {member.name!r}")
    M = float(value)
    if not np.isfinite(M):
        raise ConfigError(f"moment must be a finite number of N m, got {value!r}", key=VALUES_KEY)
    loads = tuple(NodalLoad(at=NodeRef(member.name, nd), force=_frozen(np.zeros(3)),
                            moment=_frozen(sign * M * axis), follower=True, name=f"sweep_moment{tag}")
                  for nd, sign, tag in ((nodes[0], 1.0, "+"), (nodes[1], -1.0, "-")))
    return replace(aircraft, loads=tuple(aircraft.loads) + loads)


def scale_stiffness(aircraft: Aircraft, value: float, options: dict | None = None) -> Aircraft:
    """Multiply every stiffness of some members by a factor (parameter ``stiffness_scale``).

    The compliance matrix of every section of the members in option ``members`` (default
    all) is divided by ``value``; masses are unchanged.

    Parameters
    ----------
    aircraft : Aircraft
    value : float
        Stiffness factor (> 0).
    options : dict, optional
        ``members`` (list of member names).

    Returns
    -------
    Aircraft
    """
    opts = _Options(options, None)
    k = _positive(value, "stiffness factor", None)
    names = opts.strings("members", None)
    if names is not None:
        for n in names:
            _member_or_error(aircraft, n, opts, "members")
    chosen = set(names) if names is not None else {m.name for m in aircraft.members}
    cache: dict[int, Section] = {}
    members = tuple(replace(m, sections=_sections_scaled(m.sections, cache, compliance=1.0 / k))
                    if m.name in chosen else m for m in aircraft.members)
    return replace(aircraft, members=members)


def scale_tail_area(aircraft: Aircraft, value: float, options: dict | None = None) -> Aircraft:
    """Scale the chord of the lifting surfaces on a member (parameter ``tail_area``).

    The area changes in proportion to the chord; the chordwise positions (elastic axis,
    aerodynamic centre) stay the same fractions of the chord, and the structure (mass,
    stiffness) is unchanged.

    Parameters
    ----------
    aircraft : Aircraft
    value : float
        Fraction of the file's chord (> 0).
    options : dict, optional
        ``member`` (default "horizontal_tail").

    Returns
    -------
    Aircraft
    """
    opts = _Options(options, None)
    f = _positive(value, "tail-area fraction", None)
    name = _member_or_error(aircraft, opts.string("member", "horizontal_tail"), opts).name
    surfaces = aircraft.aero.surfaces
    if not any(s.member == name for s in surfaces):
        raise opts.error("member", f"member {name!r} carries no lifting surface",
                         "name the member of the [[surfaces]] entry to scale")
    new = tuple(replace(s, chord=s.chord * f) if s.member == name else s for s in surfaces)
    return replace(aircraft, aero=replace(aircraft.aero, surfaces=new))
