"""Read an aircraft description from a TOML file.

:func:`load_aircraft` reads a TOML file and :func:`parse_aircraft` an already-parsed dict;
both check the description strictly and return a validated
:class:`~flexbeam.model.aircraft.Aircraft`.  Every problem raises
:class:`~flexbeam.errors.ConfigError` naming the file (``source``), the dotted path of the
offending key (``key``, e.g. ``members[1].points_m`` or ``sections.wing.GJ_Nm2``) and what
to do about it (``hint``).  Unknown keys are errors, with the closest allowed key suggested.

Schema in brief (SI units; the README gives the full schema)::

    [aircraft]          name, description?, gravity_m_s2? = [gx, gy, gz], mass_lumping? (0..1)
    [sections.NAME]     GJ_Nm2, EI2_Nm2, EI3_Nm2, mass_per_length_kg_m, EA_N?, GA2_N?, GA3_N?,
                        i11_kg_m?, i22_kg_m?, i33_kg_m?, i23_kg_m?, cm_offset_m? = [xi2, xi3]
                        -- or -- mass_matrix and one of stiffness_matrix / compliance_matrix (6x6)
    [[members]]         name, section (a name or one per segment), normal? = [x, y, z], and
                        polyline: points_m, elements (total or one per segment), twist_rad?
                        -- or -- arc: start_m, tangent, length_m, curvature_1_m, elements,
                        twist_rad?
    [[joints]]          name?, nodes = [[member, node], ...] (or {member = , node = } entries)
    [[point_masses]]    name?, member, PLACE, mass_kg, offset_m?, inertia_kg_m2? (3 or 3x3)
    [[loads]]           name?, member, PLACE, force_N?, moment_Nm? (at least one), follower?
    [boundary]          type = "clamped" | "free", member, PLACE, root_angle_rad? (clamped only:
                        the whole model pitched nose-up about the file y axis through the
                        clamped node, the tunnel's pitch axis; :mod:`flexbeam.root_angle`)

Node numbers are 1-based integers within a member.  PLACE is one of ``node`` (the number),
``fraction`` (of the member's length from its first node, 0..1) or ``position_m`` (the node's
undeformed position, file frame, m, before a root angle); a fraction or a position must coincide with a node to
1e-6 of the member's length, and stays in place when the member's ``elements`` change
(:class:`NodeLocator`).  Engines take a PLACE too.
"""
from __future__ import annotations

import os
from typing import Any

import numpy as np

from ..errors import ConfigError
# the strict TOML reading every file shares (the underscored names are the readers' own)
from ..io.tomlcheck import (_REQUIRED, _closest, _describe_shape, _frozen, _has_shape, _is_number, _join,  # noqa: F401
                            _show, _suggest, _Table, _to_array, _to_bool, _to_float, _to_int, _to_str, _toml_type,
                            read_toml)
from .aircraft import (PYTHON_SOURCE, Aircraft, Arc, Boundary, Joint, Member, NodalLoad, NodeRef, PointMass, Polyline,
                       Section)
from .root_angle import pitch_aircraft

__all__ = ["load_aircraft", "parse_aircraft", "with_trim_controls"]

# Allowed keys of every kind of table.
_TOP_KEYS = ("aircraft", "sections", "members", "joints", "point_masses", "loads", "boundary",
             # aerodynamics, propulsion, controls, flight condition: see flexbeam.aero.reader
             "airfoils", "surfaces", "rigid_surfaces", "fuselages", "engines", "controls",
             "aerodynamics", "flight")
_AIRCRAFT_KEYS = ("name", "description", "gravity_m_s2", "mass_lumping")
_PROPERTY_KEYS = {  # file key -> keyword of Section.from_properties
    "GJ_Nm2": "GJ", "EI2_Nm2": "EI2", "EI3_Nm2": "EI3",
    "mass_per_length_kg_m": "mass_per_length",
    "EA_N": "EA", "GA2_N": "GA2", "GA3_N": "GA3",
    "i11_kg_m": "i11", "i22_kg_m": "i22", "i33_kg_m": "i33", "i23_kg_m": "i23",
}
_REQUIRED_PROPERTIES = ("GJ_Nm2", "EI2_Nm2", "EI3_Nm2", "mass_per_length_kg_m")
_MATRIX_KEYS = ("mass_matrix", "stiffness_matrix", "compliance_matrix")
_SECTION_KEYS = (*_PROPERTY_KEYS, "cm_offset_m", *_MATRIX_KEYS)
_ARC_KEYS = ("start_m", "tangent", "length_m", "curvature_1_m")
_MEMBER_KEYS = ("name", "section", "normal", "points_m", "elements", "twist_rad", *_ARC_KEYS)
_JOINT_KEYS = ("name", "nodes")
_NODE_KEYS = ("member", "node")
_PLACE_KEYS = ("node", "fraction", "position_m")  # one of them says where on the member
_POINT_MASS_KEYS = ("name", "member", *_PLACE_KEYS, "mass_kg", "offset_m", "inertia_kg_m2")
_LOAD_KEYS = ("name", "member", *_PLACE_KEYS, "force_N", "moment_Nm", "follower")
_BOUNDARY_KEYS = ("type", "member", *_PLACE_KEYS, "root_angle_rad")
PLACE_TOL = 1e-6  # a fraction or position names a node within this times the member's length
_BOUNDARY_TYPES = ("clamped", "free")

# --------------------------------------------------------------------------- readers

def _read_sections(top: _Table) -> dict[str, Section]:
    table = top.table("sections", None)
    if not table.data:
        raise table.error("no sections are defined", hint="add a [sections.NAME] table")
    return {name: _read_section(_Table(value, table.sub(name), top.source, _SECTION_KEYS), name)
            for name, value in table.data.items()}


def _read_section(t: _Table, name: str) -> Section:
    matrices = [k for k in _MATRIX_KEYS if k in t]
    properties = [k for k in t.data if k not in _MATRIX_KEYS]
    both_forms = ("give either GJ_Nm2, EI2_Nm2, EI3_Nm2 and mass_per_length_kg_m, or mass_matrix "
                  "with one of stiffness_matrix and compliance_matrix")
    if matrices and properties:
        raise t.error(f"section {name!r} mixes engineering properties ({', '.join(properties)}) "
                      f"with matrices ({', '.join(matrices)})", hint=both_forms + ", not both")
    if matrices:
        mass = t.array("mass_matrix", (6, 6))
        given = [k for k in ("stiffness_matrix", "compliance_matrix") if k in t]
        if len(given) != 1:
            raise t.error(f"section {name!r} must give exactly one of stiffness_matrix and "
                          f"compliance_matrix, got {len(given)}",
                          hint="the other one follows by inversion")
        return Section.from_matrices(name, mass_matrix=mass,
                                     stiffness=t.array("stiffness_matrix", (6, 6), None),
                                     compliance=t.array("compliance_matrix", (6, 6), None),
                                     source=t.source, key=t.key)
    for k in _REQUIRED_PROPERTIES:
        if k not in t:
            raise t.error(f"section {name!r} is missing required key {k!r}", k, hint=both_forms)
    kwargs = {arg: t.number(k, None) for k, arg in _PROPERTY_KEYS.items()}
    kwargs = {arg: v for arg, v in kwargs.items() if v is not None}
    for k in ("i22_kg_m", "i33_kg_m"):  # here, as the model checks the derived i11 first
        if kwargs.get(_PROPERTY_KEYS[k], 0.0) < 0.0:
            raise t.error(f"sectional inertia must be >= 0 (kg m), got {kwargs[_PROPERTY_KEYS[k]]!r}",
                          k, hint="give a non-negative inertia per unit length")
    cm_offset = t.array("cm_offset_m", (2,), None)
    if cm_offset is not None:
        kwargs["cm_offset"] = (float(cm_offset[0]), float(cm_offset[1]))
    try:
        return Section.from_properties(name, **kwargs, source=t.source, key=t.key)
    except ConfigError as err:
        raise _file_key(err, t.key) from None


def _file_key(err: ConfigError, section_key: str) -> ConfigError:
    """Re-key an error of Section.from_properties from its argument names to the file's keys."""
    prefix = section_key + "."
    if not (err.key or "").startswith(prefix):
        return err
    label = err.key[len(prefix):]
    by_argument = {arg: k for k, arg in _PROPERTY_KEYS.items()}
    if label in by_argument:
        key = _join(section_key, by_argument[label])
    elif label in _SECTION_KEYS:
        key = err.key
    else:  # e.g. the mass matrix built from the properties: blame the section
        key = section_key
    return ConfigError(err.message, source=err.source, key=key, hint=err.hint)


def _read_member(t: _Table, sections: dict[str, Section]) -> Member:
    name = t.string("name")
    arc_keys = [k for k in _ARC_KEYS if k in t]
    if "points_m" in t and arc_keys:
        raise t.error(f"member {name!r} mixes points_m (polyline) with arc keys "
                      f"({', '.join(arc_keys)})",
                      hint="give either points_m or start_m, tangent, length_m and curvature_1_m")
    if "points_m" not in t and not arc_keys:
        raise t.error(f"member {name!r} has no geometry",
                      hint="give points_m for a polyline, or start_m, tangent, length_m and "
                           "curvature_1_m for an arc")
    geometry = _read_polyline(t) if "points_m" in t else _read_arc(t)
    normal = t.array("normal", (3,), None)
    return Member(name=name, geometry=geometry,
                  sections=_member_sections(t, sections, geometry.n_segments),
                  normal=_frozen([0.0, 0.0, 1.0]) if normal is None else normal)


def _read_polyline(t: _Table) -> Polyline:
    points = t.array("points_m", (None, 3), what="an array of [x, y, z] key points")
    if len(points) < 2:
        raise t.error(f"points_m needs at least two [x, y, z] key points, got {len(points)}",
                      "points_m", hint="give the first and last point of the member at least")
    n_seg = len(points) - 1
    elements = t.raw("elements")
    if isinstance(elements, list):
        counts = tuple(_to_int(v, f"{t.sub('elements')}[{i}]", t.source)
                       for i, v in enumerate(elements))
        if len(counts) != n_seg:
            raise t.error(f"elements gives {len(counts)} counts for {n_seg} segments", "elements",
                          hint="give one count per segment, or a single total")
    else:
        total = t.integer("elements")
        if total < n_seg:
            raise t.error(f"elements = {total} is less than the number of segments ({n_seg})",
                          "elements", hint="every segment needs at least one element")
        counts = _distribute(total, np.linalg.norm(np.diff(points, axis=0), axis=1))
    k = len(points)
    twist = t.raw("twist_rad", 0.0)
    if _is_number(twist):
        twist = _frozen(np.full(k, t.number("twist_rad", 0.0)))
    else:
        twist = t.array("twist_rad", (k,), what=f"a number or an array of {k} numbers "
                                                f"(one per key point)")
    return Polyline(points=points, elements=counts, twist=twist)


def _distribute(total: int, lengths: np.ndarray) -> tuple[int, ...]:
    """Split ``total`` elements over segments in proportion to their lengths.

    Largest-remainder rounding, with at least one element per segment (``total`` must be at
    least the number of segments).
    """
    weights = lengths if lengths.sum() > 0 else np.ones_like(lengths)
    share = total * weights / weights.sum()
    counts = np.maximum(np.floor(share).astype(int), 1)
    remainder = share - counts
    while counts.sum() < total:  # hand out the rest by largest remainder
        i = int(np.argmax(remainder))
        counts[i] += 1
        remainder[i] -= 1.0
    while counts.sum() > total:  # taken back where the minimum of one overshot the share
        i = int(np.argmin(np.where(counts > 1, remainder, np.inf)))
        counts[i] -= 1
        remainder[i] += 1.0
    return tuple(int(c) for c in counts)


def _read_arc(t: _Table) -> Arc:
    start = t.array("start_m", (3,))
    tangent = t.array("tangent", (3,))
    length = t.number("length_m")
    curvature = t.array("curvature_1_m", (3,))
    if isinstance(t.raw("elements"), list):
        raise t.error(f"an arc has one segment: elements must be one integer, "
                      f"got {_show(t.raw('elements'))}", "elements",
                      hint="give the number of elements, e.g. elements = 20")
    return Arc(start=start, tangent=tangent, length=length, curvature=curvature,
               elements=t.integer("elements"), twist=t.number("twist_rad", 0.0))


def _member_sections(t: _Table, sections: dict[str, Section], n_seg: int) -> tuple[Section, ...]:
    raw = t.raw("section")
    if isinstance(raw, list):
        if not raw:
            raise t.error("section is an empty array", "section",
                          hint="give a section name, or one name per segment")
        named = [(_to_str(v, f"{t.sub('section')}[{i}]", t.source), f"{t.sub('section')}[{i}]")
                 for i, v in enumerate(raw)]
    else:
        named = [(t.string("section"), t.sub("section"))] * n_seg
    result = []
    for name, key in named:
        if name not in sections:
            raise ConfigError(f"unknown section {name!r}; known sections are "
                              f"{', '.join(map(repr, sections))}", source=t.source, key=key,
                              hint=_suggest(name, sections, "define it in a [sections.NAME] table"))
        result.append(sections[name])
    return tuple(result)


def _to_node_ref(value: Any, key: str, source: str) -> NodeRef:
    """A ``[member, node]`` pair or a ``{member = , node = }`` table."""
    if isinstance(value, dict):
        t = _Table(value, key, source, _NODE_KEYS)
        return NodeRef(t.string("member"), t.integer("node"))
    if isinstance(value, list) and len(value) == 2:
        return NodeRef(_to_str(value[0], f"{key}[0]", source), _to_int(value[1], f"{key}[1]", source))
    raise ConfigError(f"expected a [member, node] pair, got {_show(value)}", source=source, key=key,
                      hint='write e.g. ["wing", 12] or {member = "wing", node = 12}')


def _read_joint(t: _Table, index: int) -> Joint:
    name = t.string("name", f"joint{index + 1}")
    nodes = t.raw("nodes")
    if not isinstance(nodes, list):
        raise t.error(f"expected an array of [member, node] pairs, got {_show(nodes)}", "nodes",
                      hint='write e.g. nodes = [["wing", 12], ["fuselage", 4]]')
    return Joint(name=name, nodes=tuple(_to_node_ref(v, f"{t.sub('nodes')}[{i}]", t.source)
                                        for i, v in enumerate(nodes)))


class NodeLocator:
    """The node a table names: ``member`` and one of ``node`` (1-based), ``fraction`` (of the
    member's arc length from its first node) or ``position_m`` (undeformed, file frame, m).

    Parameters
    ----------
    members : sequence of Member
        The model's members (their geometry places the nodes).
    """

    def __init__(self, members):
        self._members = {m.name: m for m in members}
        self._along: dict = {}

    def __call__(self, t: _Table) -> NodeRef:
        """The NodeRef of table ``t``; ConfigError for no or several of the place keys, an
        unknown member (left to the model's check when ``node`` is given) or a place that
        is not a node."""
        member = t.string("member")
        given = [k for k in _PLACE_KEYS if k in t]
        hint = ('e.g. node = 12, or fraction = 0.5 (midway along the member), or position_m = [0, 0, 0]; '
                'a fraction or a position stays in place when the member is refined')
        if not given:
            raise t.error("missing required key 'node' (or 'fraction' or 'position_m')", "node", hint=hint)
        if len(given) > 1:
            raise t.error(f"give exactly one of node, fraction and position_m, got {', '.join(given)}", None,
                          hint=hint)
        if given[0] == "node":
            return NodeRef(member, t.integer("node"))
        if member not in self._members:
            raise t.error(f"unknown member {member!r}; members are {list(self._members)}", "member",
                          hint=_suggest(member, self._members, "check the member's name"))
        if member not in self._along:
            from ..structure.geometry import member_nodes_along  # the mesh's own node placement

            self._along[member] = member_nodes_along(self._members[member])
        pos, arc = self._along[member]
        length = float(arc[-1])
        if given[0] == "fraction":
            f = t.number("fraction")
            if not 0.0 <= f <= 1.0:
                raise t.error(f"fraction must be between 0 and 1 (of the member's length), got {f!r}", "fraction",
                              hint="0 is the member's first node, 1 its last")
            dist = np.abs(arc - f * length)
            where = f"fraction {f:g} of member {member!r} ({f * length:.6g} m from its first node)"
        else:
            p = t.array("position_m", (3,))
            dist = np.linalg.norm(pos - p, axis=1)
            where = f"position {np.round(p, 6).tolist()} m"
        k = int(np.argmin(dist))
        if dist[k] > PLACE_TOL * max(length, 1e-300):
            near = ", ".join(f"node {j + 1} at {arc[j] / length:.6g} of its length" for j in
                             sorted(np.argsort(dist)[:2]))
            raise t.error(f"{where} is not a node of member {member!r} (nearest: {near})", given[0],
                          hint="choose the member's elements so that a node lies there, or give node")
        return NodeRef(member, k + 1)


def _read_point_mass(t: _Table, locate: NodeLocator) -> PointMass:
    name = t.string("name", "")
    at = locate(t)
    mass = t.number("mass_kg")
    offset = t.array("offset_m", (3,), _frozen(np.zeros(3)))
    inertia = t.raw("inertia_kg_m2", None)
    if inertia is None:
        inertia = _frozen(np.zeros((3, 3)))
    elif _has_shape(inertia, (3,)):
        inertia = _frozen(np.diag(t.array("inertia_kg_m2", (3,))))
    else:
        inertia = t.array("inertia_kg_m2", (3, 3),
                          what="3 numbers (the diagonal) or a 3x3 array of numbers")
    return PointMass(at=at, mass=mass, offset=offset, inertia=inertia, name=name)


def _read_load(t: _Table, locate: NodeLocator) -> NodalLoad:
    name = t.string("name", "")
    at = locate(t)
    if "force_N" not in t and "moment_Nm" not in t:
        raise t.error("a load needs force_N, moment_Nm or both",
                      hint="add force_N = [Fx, Fy, Fz] and/or moment_Nm = [Mx, My, Mz]")
    zeros = _frozen(np.zeros(3))
    return NodalLoad(at=at, force=t.array("force_N", (3,), zeros),
                     moment=t.array("moment_Nm", (3,), zeros),
                     follower=t.boolean("follower", False), name=name)


def _read_boundary(t: _Table, locate: NodeLocator) -> Boundary:
    kind = t.string("type")
    if kind not in _BOUNDARY_TYPES:
        raise t.error(f"boundary type must be 'clamped' or 'free', got {kind!r}", "type",
                      hint=_suggest(kind, _BOUNDARY_TYPES, 'write type = "clamped" or "free"'))
    return Boundary(kind=kind, at=locate(t))


def _parse(data: Any, source: str) -> Aircraft:
    top = _Table(data, "", source, _TOP_KEYS)
    head = top.table("aircraft", _AIRCRAFT_KEYS)
    name = head.string("name")
    description = head.string("description", "")
    gravity = head.array("gravity_m_s2", (3,), _frozen(np.zeros(3)))
    mass_lumping = head.number("mass_lumping", 0.0)
    sections = _read_sections(top)
    members = tuple(_read_member(t, sections) for t in top.tables("members", _MEMBER_KEYS, True))
    joints = tuple(_read_joint(t, i) for i, t in enumerate(top.tables("joints", _JOINT_KEYS)))
    locate = NodeLocator(members)
    point_masses = tuple(_read_point_mass(t, locate) for t in top.tables("point_masses", _POINT_MASS_KEYS))
    loads = tuple(_read_load(t, locate) for t in top.tables("loads", _LOAD_KEYS))
    bt = top.table("boundary", _BOUNDARY_KEYS)
    boundary = _read_boundary(bt, locate)
    root_angle = bt.number("root_angle_rad", 0.0)
    from ..aero.reader import read_aero  # the aero reader builds on this module's helpers

    aero = read_aero(top, {m.name: m.n_nodes for m in members}, locate)
    ac = Aircraft(name=name, members=members, boundary=boundary, joints=joints,
                  point_masses=point_masses, loads=loads, gravity=gravity,
                  mass_lumping=mass_lumping, description=description, source=source, **aero).validate()
    if "root_angle_rad" in bt:
        ac = pitch_aircraft(ac, root_angle, key=bt.sub("root_angle_rad"))
    return ac


# --------------------------------------------------------------------------- public API

def parse_aircraft(data: dict, source: str = PYTHON_SOURCE) -> Aircraft:
    """Build and validate an aircraft from an already-parsed TOML document.

    Parameters
    ----------
    data : dict
        The document, as returned by :func:`tomllib.load` (see the module docstring and the
        README for the schema).
    source : str, optional
        Where the document came from; used as the ``source`` of errors and of the result.

    Returns
    -------
    Aircraft
        The validated model, with ``source`` set to `source`.

    Raises
    ------
    ConfigError
        If the document does not follow the schema or the model is inconsistent; the error
        names `source`, the dotted key at fault (e.g. ``members[1].points_m``) and a hint.
    """
    try:
        return _parse(data, source)
    except ConfigError as err:
        if err.source != source:
            raise err.with_source(source) from None
        raise


def load_aircraft(path: str | os.PathLike) -> Aircraft:
    """Read an aircraft description from a TOML file.

    Parameters
    ----------
    path : str or path-like
        The TOML file (UTF-8).  See the module docstring and the README for the schema.

    Returns
    -------
    Aircraft
        The validated model, with ``source`` set to ``str(path)``.

    Raises
    ------
    ConfigError
        If the file cannot be read, is not valid TOML, does not follow the schema or
        describes an inconsistent model.  ``err.source`` is ``str(path)``, ``err.key`` the
        dotted key at fault (e.g. ``sections.wing.GJ_Nm2``) and ``err.hint`` what to do.

    Examples
    --------
    >>> aircraft = load_aircraft("examples/verification/cantilever.toml")  # doctest: +SKIP
    >>> aircraft.member("beam").n_nodes  # doctest: +SKIP
    17
    """
    data = read_toml(path)
    return parse_aircraft(data, str(path))


def with_trim_controls(aircraft: Aircraft, trim_controls, source: str = PYTHON_SOURCE) -> Aircraft:
    """The aircraft with other trim axes than its file's (``[flight] trim_controls``): which
    control trims pitch, roll and yaw in :func:`flexbeam.trim` and the analyses about a trim.

    The result is a new aircraft (its own :class:`flexbeam.System`): make it once for a series of
    trims.

    Parameters
    ----------
    aircraft : Aircraft
    trim_controls : list of str or dict
        As in the file: ``["elevator"]`` (the pitch control) or ``{"pitch": "elevator", "roll":
        "aileron", "yaw": "rudder"}``; an axis may mix controls (``{"elevon_left": 1.0,
        "elevon_right": -1.0}``, deflection per unit of the axis, rad/rad) and yaw may be
        ``"differential_thrust"``.
    source : str
        Where ``trim_controls`` came from, for the errors.

    Returns
    -------
    Aircraft

    Raises
    ------
    ConfigError
        If the value is malformed or names a control the aircraft does not have.
    """
    import dataclasses

    from ..aero.reader import parse_trim_controls

    names, axes = parse_trim_controls(trim_controls, source)
    flight = dataclasses.replace(aircraft.flight, trim_controls=names, trim_axes=axes)
    try:
        return dataclasses.replace(aircraft, flight=flight).validate()
    except ConfigError as exc:  # the value is the caller's, not the file's
        raise ConfigError(exc.message, source=source, key=exc.key, hint=exc.hint) from None
