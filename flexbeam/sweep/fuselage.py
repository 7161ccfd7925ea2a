"""Modifiers of the fuselage: its mass distribution and its length.

Pure functions ``(Aircraft, value, options) -> Aircraft``, registered as parameter kinds in
:data:`flexbeam.sweep.parameters.PARAMETERS`.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import ConfigError
from ..model.aircraft import Aircraft, Polyline
from .members import (_components, _frozen, _node_position, _polyline_nodes, _section_scaled, _sections_scaled,
                      _translated)
from .options import VALUES_KEY, _member_or_error, _Options, _positive


def set_fuselage_mass(aircraft: Aircraft, value: float, options: dict | None = None) -> Aircraft:
    """Give each element of a member its own mass (parameter ``fuselage_mass``).

    The member (option ``member``, default "fuselage") is re-described with one segment per
    element (same nodes, same geometry) and element ``i`` gets a copy of its section whose
    whole mass matrix is scaled to the mass per length ``masses[i] / dl_i``, with ``masses``
    the entry ``value`` of option ``distributions``.

    Parameters
    ----------
    aircraft : Aircraft
    value : float
        0-based index into ``distributions`` (an integer value).
    options : dict
        ``distributions`` (list of lists of element masses, kg; required), ``member``.

    Returns
    -------
    Aircraft
    """
    opts = _Options(options, None)
    member = _member_or_error(aircraft, opts.string("member", "fuselage"), opts)
    dist = opts.get("distributions")
    ne = member.n_elements
    if not (isinstance(dist, list) and dist and all(
            isinstance(d, list) and len(d) == ne and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                         and x > 0 for x in d) for d in dist)):
        raise opts.error("distributions", f"expected a non-empty array of arrays of {ne} positive element "
                                          f"masses (kg) for member {member.name!r}, got {dist!r}",
                         "write e.g. distributions = [[4, 4, 4, 4, 4], [1, 1, 16, 1, 1]]")
    v = float(value)
    if not (np.isfinite(v) and v == round(v) and 0 <= v < len(dist)):
        raise ConfigError(f"fuselage_mass values are 0-based indices into sweep.options.distributions "
                          f"(0..{len(dist) - 1}), got {value!r}", key=VALUES_KEY)
    masses = dist[int(round(v))]
    g = member.geometry
    if not isinstance(g, Polyline):
        raise opts.error("member", f"member {member.name!r} is an arc; fuselage_mass needs a polyline member")
    pos, twist = _polyline_nodes(g)
    dl = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    elem_sec = [sec for sec, n in zip(member.sections, g.elements) for _ in range(n)]
    sections = tuple(_section_scaled(sec, f"{sec.name}_e{i + 1}", mass=(masses[i] / dl[i]) / sec.mass_per_length)
                     for i, sec in enumerate(elem_sec))
    geometry = Polyline(points=_frozen(pos), elements=(1,) * ne, twist=_frozen(twist))
    new = replace(member, geometry=geometry, sections=sections)
    return replace(aircraft, members=tuple(new if m is member else m for m in aircraft.members))


def scale_fuselage_length(aircraft: Aircraft, value: float, options: dict | None = None) -> Aircraft:
    """Stretch a member to a new element length (parameter ``fuselage_length``).

    The member (option ``member``, default "fuselage") is scaled along itself by
    ``s = value / dl`` (``dl`` its mean element length) about the node where the member
    ``about`` (default "wing") is attached, directly or through other members.  Its mass per
    length (the whole mass matrix of each section) is divided by ``s`` so its total mass
    stays the same; stiffness is unchanged.  Every other member is moved rigidly with the
    node of the stretched member through which it is attached (the horizontal tail with the
    tail end); members on the ``about`` side stay in place.  Point masses, loads, engines and
    rigid surfaces are given at nodes and move with them.  The structure must be a tree (as
    every flexbeam model is); fuselage radii are kept per node.

    Parameters
    ----------
    aircraft : Aircraft
    value : float
        New mean element length of the member, m (> 0).
    options : dict, optional
        ``member`` (default "fuselage"), ``about`` (default "wing").

    Returns
    -------
    Aircraft
    """
    opts = _Options(options, None)
    member = _member_or_error(aircraft, opts.string("member", "fuselage"), opts)
    about = _member_or_error(aircraft, opts.string("about", "wing"), opts, "about").name
    if about == member.name:
        raise opts.error("about", "about must name another member than the one stretched")
    new_dl = _positive(value, "element length (m)", None)
    g = member.geometry
    length = (float(np.sum(np.linalg.norm(np.diff(np.asarray(g.points), axis=0), axis=1)))
              if isinstance(g, Polyline) else float(g.length))
    s = new_dl / (length / member.n_elements)
    comps = _components(aircraft, member.name)
    anchor = next(node for names, node in comps if about in names)
    if anchor == 0:
        raise opts.error("about", f"member {about!r} is not connected to {member.name!r}")
    p_a = _node_position(member, anchor)
    if isinstance(g, Polyline):
        geom = replace(g, points=_frozen(p_a + s * (np.asarray(g.points) - p_a)))
    else:
        geom = replace(g, start=_frozen(p_a + s * (np.asarray(g.start) - p_a)), length=g.length * s,
                       curvature=_frozen(np.asarray(g.curvature) / s))
    stretched = replace(member, geometry=geom, sections=_sections_scaled(member.sections, {}, mass=1.0 / s))
    shift = {}
    for names, node in comps:
        delta = (s - 1.0) * (_node_position(member, node) - p_a) if node else np.zeros(3)
        for n in names:
            shift[n] = delta
    members = tuple(stretched if m is member else (_translated(m, shift[m.name]) if np.any(shift[m.name])
                                                   else m) for m in aircraft.members)
    return replace(aircraft, members=members)
