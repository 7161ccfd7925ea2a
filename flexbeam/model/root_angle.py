"""The root angle of a clamped wind-tunnel model: the whole structure pitched about the clamp.

The wind-tunnel convention of flexbeam (a clamped structure with aerodynamics): the air blows
along -x of the file frame (x forward, into the wind; y left; z up).  A root angle theta
pitches the model nose-up about the file frame's y axis through the clamped node: the
rotation R = [[cos, 0, -sin], [0, 1, 0], [sin, 0, cos]](theta) takes the leading-edge
direction +x to (cos theta, 0, sin theta), so a positive angle is a positive angle of attack
of the root chord.

Everything that is part of the model turns with it: member key points and arc starts
(about the clamped node), arc tangents, member normals, point-mass offsets and inertia tensors
(R I R^T), follower loads (given in the node's undeformed orientation), engine directions, the
``forward`` direction of lifting surfaces (which defines their chord) and the offset, span
direction and ``forward`` of rigid surfaces.  What belongs to the tunnel does not: gravity,
dead loads (fixed in the inertial frame) and the wind.  The result is exactly the file one
would write with every such coordinate rotated by hand (tests/verification/test_root_angle.py).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import ConfigError
from .aircraft import Aircraft, Arc, Polyline


def pitch_matrix(angle_rad: float) -> np.ndarray:
    """The nose-up pitch rotation about +y by ``angle_rad`` (x toward z for a positive angle)."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def pitch_aircraft(ac: Aircraft, angle_rad: float, key: str = "boundary.root_angle_rad") -> Aircraft:
    """``ac`` pitched nose-up by ``angle_rad`` about the file y axis through its clamped node.

    Parameters
    ----------
    ac : Aircraft
        A clamped model (validated).
    angle_rad : float
        Root angle, rad (positive: leading edge up, a positive angle of attack in the tunnel
        flow along -x).
    key : str
        The key named by errors.

    Returns
    -------
    Aircraft
        The pitched model (validated); ``ac`` itself when the angle is zero.

    Raises
    ------
    ConfigError
        The model is not clamped, or the angle is not a finite number.
    """
    if not np.isfinite(angle_rad):
        raise ConfigError(f"the root angle must be a finite number of rad, got {angle_rad!r}", source=ac.source,
                          key=key)
    if ac.boundary.kind != "clamped":
        raise ConfigError("a root angle pitches a clamped (wind-tunnel) model; this one is free", source=ac.source,
                          key=key, hint="fly a free aircraft at an attitude with trim (flight_path_angle_rad)")
    if angle_rad == 0.0:
        return ac
    from ..structure.geometry import _member_node_position  # the mesh's node placement (it builds on the model)

    R = pitch_matrix(angle_rad)
    pivot = _member_node_position(ac.member(ac.boundary.at.member), ac.boundary.at.node)

    def turn(v):
        return _frozen(R @ np.asarray(v, dtype=float))

    def place(p):
        return _frozen(pivot + (np.asarray(p, dtype=float) - pivot) @ R.T)

    members = []
    for m in ac.members:
        g = m.geometry
        if isinstance(g, Polyline):
            g = replace(g, points=place(g.points))
        else:
            assert isinstance(g, Arc)
            g = replace(g, start=place(g.start), tangent=turn(g.tangent))
        members.append(replace(m, geometry=g, normal=turn(m.normal)))
    masses = tuple(replace(p, offset=turn(p.offset), inertia=_frozen(R @ np.asarray(p.inertia, float) @ R.T))
                   for p in ac.point_masses)
    loads = tuple(replace(ld, force=turn(ld.force), moment=turn(ld.moment)) if ld.follower else ld
                  for ld in ac.loads)
    engines = tuple(replace(e, direction=turn(e.direction)) for e in ac.engines)
    aero = ac.aero
    aero = replace(aero, surfaces=tuple(replace(s, forward=turn(s.forward)) for s in aero.surfaces),
                   rigid_surfaces=tuple(replace(r, offset=turn(r.offset), span_direction=turn(r.span_direction),
                                                forward=turn(r.forward)) for r in aero.rigid_surfaces))
    return replace(ac, members=tuple(members), point_masses=masses, loads=loads, engines=engines,
                   aero=aero).validate()
