"""The output signals of a free aircraft, evaluated from a march state.

:class:`OutputEvaluator` turns a :class:`~flexbeam.timedomain.integrate.MarchState` into the named outputs
of :func:`flexbeam.system.signals.output_signals` (the names, units and NED axes that the simulation,
the FMU, the linear models and the co-simulation all share), plus the attitude quaternion.

Frames: flexbeam's inertial frame is the file frame at the start (x forward, y left, z up);
the outputs speak north-east-down (north = +x, east = -y, down = -z) and aerospace body axes
(x forward, y right, z down).  Body axes are the trim's: forward along the file's x projected
normal to gravity, up opposite to gravity, carried by the reference node's frame.
"""
from __future__ import annotations

import numpy as np

from ..analysis.shape import recover_shape
from ..engine.system import System
from .integrate import MarchState, quat_to_matrix
from ..system.signals import QUATERNION, identifier  # noqa: F401  (QUATERNION: part of this API)

# x forward, y left, z up <-> x forward, y right, z down
_FLIP = np.diag([1.0, -1.0, -1.0])

#: Output names of earlier versions of :func:`flexbeam.simulate` and what replaced them.  Note
#: that v_m_s, w_m_s, q_rad_s, r_rad_s kept their names but are now in body axes y right, z down.
RENAMED = {"x_m": "north_m", "y_m": "east_m (= -y)", "z_m": "altitude_m (= -down_m)",
           "roll_deg": "roll_rad", "pitch_deg": "pitch_rad", "yaw_deg": "yaw_rad", "alpha_deg": "alpha_rad",
           "beta_deg": "beta_rad (wind from the right positive)", "t_s": "time_s",
           **{f"q_{c}": f"node_quat_{c}" for c in "wxyz"}}


class Signals(dict):
    """A dict of signals by name whose lookup of an old name says what replaced it."""

    def __missing__(self, key):
        new = RENAMED.get(key)
        if new is not None:
            raise KeyError(f"output {key!r} is renamed: use {new} (names, SI units and NED axes of "
                           "flexbeam.system.signals)")
        raise KeyError(key)


def euler_zyx(C: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw), rad, of a body -> inertial rotation in the aerospace z-y-x convention.

    Parameters
    ----------
    C : ndarray (3, 3)
        Rotation with both frames x forward, y right, z down.

    Returns
    -------
    tuple of float
    """
    pitch = -np.arcsin(np.clip(C[2, 0], -1.0, 1.0))
    roll = np.arctan2(C[2, 1], C[2, 2])
    yaw = np.arctan2(C[1, 0], C[0, 0])
    return float(roll), float(pitch), float(yaw)


class OutputEvaluator:
    """The named outputs of ``system`` at a march state (signals of :mod:`flexbeam.system.signals`).

    Parameters
    ----------
    system : System
        A free aircraft with gravity.

    Notes
    -----
    ``altitude_m`` is the climb of the reference node since the start (the FMU adds its
    ``initial_altitude_m`` parameter); ``north_m``, ``east_m``, ``down_m`` its position from the
    start.  Tip deflections are body up relative to the undeformed shape; root moments are the
    internal moment measures M1, M2, M3 (beam frame) at each member's node nearest the reference
    node.
    """

    def __init__(self, system: System):
        self.s = system
        m = system.mesh
        self.C_ref = m.node_frame[system.root]
        g = np.asarray(system.aircraft.gravity, float)
        self.g = float(np.linalg.norm(g))
        down = g / self.g if self.g > 0 else np.array([0.0, 0.0, -1.0])
        fwd = np.array([1.0, 0.0, 0.0]) - down[0] * down
        fwd = fwd / np.linalg.norm(fwd)
        self.up = -down
        # body axes in the file frame: x forward, y left, z up
        self.B = np.column_stack([fwd, np.cross(self.up, fwd), self.up])
        self.members = {}  # member name -> (signal identifier, index of its root node in its node list)
        for name, nodes in m.member_nodes.items():
            d = np.linalg.norm(m.node_pos[nodes] - m.node_pos[system.root], axis=1)
            self.members[name] = (identifier(name), int(np.argmin(d)))

    def names(self) -> list[str]:
        """The output names, in the order :meth:`__call__` returns them.

        Returns
        -------
        list of str
        """
        out = ["north_m", "east_m", "down_m", "altitude_m", "roll_rad", "pitch_rad", "yaw_rad", "u_m_s", "v_m_s",
               "w_m_s", "p_rad_s", "q_rad_s", "r_rad_s", "airspeed_m_s", "alpha_rad", "beta_rad", "load_factor"]
        for m, _ in self.members.values():
            out += [f"tip_dz_{m}_m", f"root_M1_{m}_Nm", f"root_M2_{m}_Nm", f"root_M3_{m}_Nm"]
        return out + list(QUATERNION)

    def __call__(self, st: MarchState, u: np.ndarray, gust=None) -> dict:
        """The outputs at march state ``st`` with inputs ``u``.

        Parameters
        ----------
        st : MarchState
        u : ndarray
            Input vector (its uniform wind enters the airspeed, angle of attack, sideslip).
        gust : callable, optional
            Wind field of inertial positions (n, 3) -> (n, 3), m/s, evaluated at the reference node.

        Returns
        -------
        dict of str -> float
        """
        s, L = self.s, self.s.layout
        Fa, Ma, Fb, Mb, V, W, D = L.split(st.x)
        r = s.root
        Vb = self.B.T @ (self.C_ref @ V[r])  # body x forward, y left, z up
        Wb = self.B.T @ (self.C_ref @ W[r])
        C_i_body = quat_to_matrix(st.quaternion) @ self.C_ref.T @ self.B  # body -> inertial (file axes)
        roll, pitch, yaw = euler_zyx(_FLIP @ C_i_body @ _FLIP)
        wind_i = u[L.u_wind] + (0.0 if gust is None else np.asarray(gust(st.position[None, :]))[0])
        vrel = Vb - C_i_body.T @ wind_i
        airspeed = float(np.linalg.norm(vrel))
        alpha = float(np.arctan2(-vrel[2], vrel[0]))
        # sideslip: wind from the right positive, i.e. the body-right component of the airspeed
        beta = float(np.arcsin(np.clip(-vrel[1] / airspeed, -1, 1))) if airspeed > 0 else 0.0
        acc = self.B.T @ (self.C_ref @ (st.xdot[L.node_vars()[r, 0:3]] + np.cross(W[r], V[r])))
        spec = acc - C_i_body.T @ (-self.up * self.g)  # specific force, body axes
        load = float(np.sign(spec[2]) * np.linalg.norm(spec) / self.g) if self.g > 0 else 0.0
        pos, q = st.position, st.quaternion
        # sign flips to NED (0.0 - x, not -x: no negative zeros in the tables)
        out = {"north_m": float(pos[0]), "east_m": 0.0 - float(pos[1]), "down_m": 0.0 - float(pos[2]),
               "altitude_m": float(pos[2]), "roll_rad": roll, "pitch_rad": pitch, "yaw_rad": yaw,
               "u_m_s": float(Vb[0]), "v_m_s": 0.0 - float(Vb[1]), "w_m_s": 0.0 - float(Vb[2]),
               "p_rad_s": float(Wb[0]), "q_rad_s": 0.0 - float(Wb[1]), "r_rad_s": 0.0 - float(Wb[2]),
               "airspeed_m_s": airspeed, "alpha_rad": alpha, "beta_rad": beta, "load_factor": load}
        shape = recover_shape(s, st.x)
        for name, nodes in s.mesh.member_nodes.items():
            m, k = self.members[name]
            rel = self.B.T @ (shape.node_pos[nodes] - shape.node_pos[r]).T
            und = self.B.T @ (s.mesh.node_pos[nodes] - s.mesh.node_pos[r]).T
            far = int(np.argmax(np.linalg.norm(und, axis=0)))
            out[f"tip_dz_{m}_m"] = float(rel[2, far] - und[2, far])
            elems = s.mesh.member_elements[name]
            M = Ma[elems[k]] if k < len(elems) else Mb[elems[-1]]
            out[f"root_M1_{m}_Nm"], out[f"root_M2_{m}_Nm"], out[f"root_M3_{m}_Nm"] = map(float, M)
        out.update(zip(QUATERNION, map(float, q)))
        return out


def inertial_position(outputs: dict, i=slice(None)) -> np.ndarray:
    """The reference node's position in flexbeam's inertial (file) frame from NED outputs, m.

    Parameters
    ----------
    outputs : dict
        With ``north_m``, ``east_m``, ``down_m``.
    i : int or slice
        Which saved times.

    Returns
    -------
    ndarray (3,) or (n, 3)
    """
    return np.stack([np.asarray(outputs["north_m"])[i], -np.asarray(outputs["east_m"])[i],
                     -np.asarray(outputs["down_m"])[i]], axis=-1)
