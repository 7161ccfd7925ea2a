"""Steady maneuvers a trim can hold: straight flight (wings level or in sideslip), coordinated
turns and the instantaneous state of a symmetric pull-up or push-over.

Frames and angles (flight-mechanics conventions, Etkin & Reid, Dynamics of Flight, ch. 4;
Stevens, Lewis & Johnson, Aircraft Control and Simulation, sec. 2.4):

* body axes FRD at the reference node (x forward, y right, z down); the file's body axes are
  FLU (x forward, y left, z up): ``B`` maps FRD components to file components;
* inertial axes NED of the start: north along the initial flight path (its horizontal part),
  down along gravity;
* the wind axes (x along the reference node's velocity) have Euler angles (chi = 0, the
  flight-path angle gamma, the wind-axis bank angle mu) to NED; the body is turned from them by
  the sideslip beta (about z, wind from the right positive) and the angle of attack alpha
  (about y): R_nb = Ry(gamma) Rx(mu) Rz(-beta) Ry(alpha), v_body = U (cos a cos b, sin b,
  sin a cos b).

The *bank angle* of a turn is mu: the roll of the lift vector about the flight path.  In a
coordinated turn (no lateral specific force in wind axes) the turn rate is exactly
chi_dot = g tan(mu) / U and the load factor n = cos(gamma) / cos(mu) (n: the aerodynamic and
thrust force normal to the flight path in the plane of symmetry over the weight, i.e. the
specific force's component there over g), whatever the aircraft; the Euler roll angle phi is
reported beside it (phi = mu for alpha = beta = 0).

A *pull-up* (n > cos gamma) or push-over rotates the flight path about the wind y axis at
gamma_dot = g (n - cos gamma) / U.  Its rates are normal to gravity, so gravity turns in the
body axes: the trim is the instantaneous state at that flight-path angle (at the bottom of
the pull-up for gamma = 0), the steady pull-up of Etkin & Reid (sec. 4.9, the pull-up
derivatives) and of CS-25.331(b).  Every state but the carried inertial directions is steady
there; the directions' rates are d_dot = -Omega x d, which the trim does not impose (it pins
the directions to the attitude instead, as for level flight).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError

#: Maneuver kinds.
STRAIGHT, TURN, PULLUP = "straight", "turn", "pull-up"


@dataclass(frozen=True)
class Maneuver:
    """What a trim holds, as given (radians, SI).

    Attributes
    ----------
    kind : {"straight", "turn", "pull-up"}
    bank_angle : float or None
        Wind-axis bank angle mu, rad, right wing down positive: given for a turn by bank and
        for straight flight with wings level (``0``); None when solved (a turn given by its load
        factor computes it; straight flight in sideslip solves it).
    load_factor : float or None
        Given for a pull-up or push-over (n, at the reference node) and for a turn by load factor.
    sideslip : float or None
        Given sideslip, rad, wind from the right positive (straight flight, or a turn by bank:
        its rate is then solved); None when solved (a coordinated turn).
    engines_out : tuple of str
        Engines that give no thrust (the others share the trim thrust equally).
    lateral : bool
        Whether the side force, rolling and yawing moments are trimmed out (every turn, sideslip
        and engine-out trim); a wings-level straight trim leaves them free and reports them.
    """

    kind: str = STRAIGHT
    bank_angle: float | None = 0.0
    load_factor: float | None = None
    sideslip: float | None = 0.0
    engines_out: tuple[str, ...] = ()
    lateral: bool = False

    @property
    def symmetric(self) -> bool:
        """True for wings-level straight flight and pull-ups (the legacy trim's unknowns)."""
        return not self.lateral

    def trim_arguments(self) -> dict:
        """The keyword arguments of :func:`flexbeam.analysis.trim.trim` that give this maneuver.

        Returns
        -------
        dict
        """
        if self.kind == PULLUP:
            return {"bank_angle": 0.0, "load_factor": self.load_factor}
        if self.kind == TURN:
            return ({"load_factor": self.load_factor} if self.bank_angle is None else
                    {"bank_angle": self.bank_angle, "sideslip": self.sideslip})
        if not self.lateral:
            return {}
        return {"bank_angle": self.bank_angle, "sideslip": self.sideslip, "engine_out": self.engines_out}

    def describe(self) -> str:
        """One phrase for summaries and messages (angles in radians, degrees in parentheses)."""

        def rad(a):  # an angle as the command line prints it
            return f"{a:.4g} rad ({np.degrees(a):.3g} deg)"

        if self.kind == TURN:
            how = (f"bank {rad(self.bank_angle)}" if self.bank_angle is not None
                   else f"load factor {self.load_factor:.4g}")
            if self.sideslip is not None:
                return f"turn at sideslip {rad(self.sideslip)}, {how}"
            return f"coordinated turn ({how})"
        if self.kind == PULLUP:
            return f"{'pull-up' if self.load_factor >= 1 else 'push-over'} at load factor {self.load_factor:.4g}"
        parts = ["straight flight"]
        if self.sideslip not in (None, 0.0):
            parts.append(f"sideslip {rad(self.sideslip)}")
        if self.engines_out:
            parts.append(f"engine out: {', '.join(self.engines_out)}")
        return ", ".join(parts)


def maneuver_for(bank_angle=None, load_factor=None, sideslip=None, engine_out=()) -> Maneuver:
    """The maneuver of :func:`flexbeam.analysis.trim.trim`'s arguments.

    Parameters
    ----------
    bank_angle : float, optional
        rad.  Alone: a coordinated turn at this bank (0: level flight).  With ``load_factor``
        it must be 0: a pull-up or push-over.
    load_factor : float, optional
        Alone: a coordinated turn at this load factor (a right turn); with ``bank_angle = 0``: a
        symmetric pull-up (n > 1) or push-over (n < 1).
    sideslip : float, optional
        rad: straight flight at this sideslip, banked as the side force needs; with
        ``bank_angle``: a turn at this sideslip (0: a zero-sideslip turn) whose rate is solved
        instead of the coordinated g tan(mu) / U.
    engine_out : str or sequence of str
        Engines without thrust: straight flight at zero sideslip (bank solved), or wings level
        with ``bank_angle = 0`` (sideslip solved), or at the given sideslip.

    Returns
    -------
    Maneuver

    Raises
    ------
    ConfigError
        For a combination that over- or under-determines the trim, or values out of range.
    """
    out = (engine_out,) if isinstance(engine_out, str) else tuple(engine_out or ())

    def bad(msg, key, hint):
        return ConfigError(msg, source="arguments", key=key, hint=hint)

    for name, v in (("bank_angle", bank_angle), ("sideslip", sideslip)):
        if v is not None and not (np.isfinite(v) and abs(v) <= np.radians(80)):  # the FMU's declared range
            raise bad(f"{name} must be a finite angle in rad within +-80 deg (1.396 rad), got {v!r}", name,
                      "angles are radians: e.g. 30 deg is 0.5236")
    if load_factor is not None and not (np.isfinite(load_factor) and -3 <= load_factor <= 10):
        raise bad(f"load_factor must be a number within -3..10, got {load_factor!r}", "load_factor",
                  "e.g. 2.5 for the limit pull-up of CS-25.337")
    if sideslip is not None and load_factor is not None:
        raise bad("a sideslip is given for straight flight or a turn given by its bank", "sideslip",
                  "a coordinated turn by load factor solves its own sideslip; leave sideslip out, or give "
                  "bank_angle instead of load_factor")
    if out and bank_angle not in (None, 0.0):
        raise bad("engine_out is for straight flight", "engine_out", "leave bank_angle out, or give 0 (wings level)")
    if load_factor is not None and bank_angle is not None and bank_angle != 0.0:
        raise bad(f"bank_angle {bank_angle!r} and load_factor {load_factor!r} both given", "load_factor",
                  "a turn is given by its bank angle or by its load factor; a pull-up by load_factor with "
                  "bank_angle = 0")
    if load_factor is not None and out:
        raise bad("engine_out is for straight flight", "engine_out", "leave load_factor out")
    if load_factor is not None and bank_angle == 0.0:
        return Maneuver(PULLUP, bank_angle=0.0, load_factor=float(load_factor), sideslip=0.0)
    if load_factor is not None:
        if load_factor < 1.0:
            raise bad(f"a turn needs a load factor of at least 1 (cos of the flight-path angle), got {load_factor}",
                      "load_factor", "for a push-over give bank_angle = 0 too")
        return Maneuver(TURN, bank_angle=None, load_factor=float(load_factor), sideslip=None, lateral=True)
    if bank_angle not in (None, 0.0):  # coordinated (sideslip solved), or at the given sideslip (rate solved)
        return Maneuver(TURN, bank_angle=float(bank_angle), sideslip=None if sideslip is None else float(sideslip),
                        lateral=True)
    if sideslip is not None or out:
        if sideslip is not None:  # bank solved
            return Maneuver(STRAIGHT, bank_angle=None, sideslip=float(sideslip), engines_out=out, lateral=True)
        if bank_angle is not None:  # wings level, sideslip solved
            return Maneuver(STRAIGHT, bank_angle=float(bank_angle), sideslip=None, engines_out=out, lateral=True)
        return Maneuver(STRAIGHT, bank_angle=None, sideslip=0.0, engines_out=out, lateral=True)
    return Maneuver(STRAIGHT)


# ------------------------------------------------------------------------ kinematics

def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def body_to_ned(alpha, beta, gamma, mu) -> np.ndarray:
    """R_nb = Ry(gamma) Rx(mu) Rz(-beta) Ry(alpha): body FRD components -> NED (heading of the
    flight path 0).

    Parameters
    ----------
    alpha, beta, gamma, mu : float
        rad.

    Returns
    -------
    ndarray (3, 3)
    """
    return _ry(gamma) @ _rx(mu) @ _rz(-beta) @ _ry(alpha)


def euler_angles(R_nb: np.ndarray) -> tuple[float, float, float]:
    """Roll, pitch and yaw (aerospace z-y-x Euler angles, rad) of a body -> NED rotation."""
    return (float(np.arctan2(R_nb[2, 1], R_nb[2, 2])), float(-np.arcsin(np.clip(R_nb[2, 0], -1, 1))),
            float(np.arctan2(R_nb[1, 0], R_nb[0, 0])))


@dataclass(frozen=True)
class FlightState:
    """The reference node's motion in a maneuver (body FRD components unless stated).

    Attributes
    ----------
    velocity_m_s, rates_rad_s : ndarray (3,)
        Velocity relative to the air (no wind) and angular velocity (p, q, r).
    R_nb : ndarray (3, 3)
        Body FRD -> NED.
    turn_rate_rad_s, path_rate_rad_s : float
        chi_dot (heading of the flight path) and gamma_dot.
    bank_angle_rad : float
        mu.
    load_factor : float
        The specific force a - g of the reference node (a = Omega x V, steady) along the wind
        axes' -z (normal to the flight path in the plane of symmetry) over g: cos gamma / cos mu
        in a coordinated turn, (U gamma_dot + g cos gamma) / g in a pull-up.
    lateral_load_factor : float
        Its component along the wind axes' y (to the right) over g: zero in a coordinated turn
        (the ball centred), not in a turn at a given sideslip.
    """

    velocity_m_s: np.ndarray
    rates_rad_s: np.ndarray
    R_nb: np.ndarray
    turn_rate_rad_s: float
    path_rate_rad_s: float
    bank_angle_rad: float
    load_factor: float
    lateral_load_factor: float = 0.0


def flight_state(m: Maneuver, U: float, g: float, alpha: float, beta: float, gamma: float,
                 mu: float | None = None, s: float = 1.0, chi_dot: float | None = None) -> FlightState:
    """Velocity, rates and attitude of the reference node in maneuver ``m`` at (alpha, beta,
    gamma, mu), a fraction ``s`` of the way from wings-level flight (continuation: the bank, the
    load factor's excess over 1 and the given sideslip scale with s).

    Parameters
    ----------
    m : Maneuver
    U, g : float
        Airspeed m/s, gravity m/s^2.
    alpha, beta, gamma : float
        rad (beta and gamma are the unknowns' values or the given ones).
    mu : float, optional
        Wind-axis bank, rad, when it is an unknown (straight flight in sideslip, a turn held by
        its rate); None: the maneuver's (scaled by s).
    s : float
    chi_dot : float, optional
        Turn rate, rad/s, when it is given or an unknown; None in a turn: the coordinated
        g tan(mu) / U (no lateral specific force in wind axes).

    Returns
    -------
    FlightState
    """
    gamma_dot = 0.0
    if m.kind == TURN:
        if mu is None:
            if m.bank_angle is not None:
                mu = s * m.bank_angle
            else:  # by load factor: cos mu = cos gamma / n
                n = 1.0 + s * (m.load_factor - 1.0)
                mu = float(np.arccos(np.clip(np.cos(gamma) / n, -1.0, 1.0)))
        if chi_dot is None:
            chi_dot = g * np.tan(mu) / U
        omega_n = np.array([0.0, 0.0, chi_dot])
    elif m.kind == PULLUP:
        mu, chi_dot = 0.0, 0.0
        n = 1.0 + s * (m.load_factor - 1.0)
        gamma_dot = g * (n - np.cos(gamma)) / U
        omega_n = np.array([0.0, gamma_dot, 0.0])  # about the wind y axis, horizontal at chi = 0, mu = 0
    else:
        mu = (s * m.bank_angle if m.bank_angle is not None else 0.0) if mu is None else mu
        chi_dot = 0.0
        omega_n = np.zeros(3)
    R = body_to_ned(alpha, beta, gamma, mu)
    v = U * np.array([np.cos(alpha) * np.cos(beta), np.sin(beta), np.sin(alpha) * np.cos(beta)])
    w = R.T @ omega_n
    # load factor: the specific force a - g (a = omega x v, steady) along the wind axes' "up" -z_w, over g
    spec = np.cross(w, v) - R.T @ np.array([0.0, 0.0, g])
    C_bw = np.array([[np.cos(alpha) * np.cos(beta), -np.cos(alpha) * np.sin(beta), -np.sin(alpha)],
                     [np.sin(beta), np.cos(beta), 0.0],
                     [np.sin(alpha) * np.cos(beta), -np.sin(alpha) * np.sin(beta), np.cos(alpha)]])  # wind -> body
    n_load, n_lat = (float(-spec @ C_bw[:, 2] / g), float(spec @ C_bw[:, 1] / g)) if g > 0 else (0.0, 0.0)
    return FlightState(velocity_m_s=v, rates_rad_s=w, R_nb=R, turn_rate_rad_s=float(chi_dot),
                       path_rate_rad_s=float(gamma_dot), bank_angle_rad=float(mu), load_factor=float(n_load),
                       lateral_load_factor=n_lat)


def coordinated_turn_rate(m: Maneuver, U: float, g: float, gamma: float) -> float:
    """chi_dot = g tan(mu) / U of the turn's given bank (or of the bank its load factor gives at
    flight-path angle gamma), rad/s; 0 for other maneuvers."""
    if m.kind != TURN:
        return 0.0
    if m.bank_angle is not None:
        return float(g * np.tan(m.bank_angle) / U)
    mu = np.arccos(np.clip(np.cos(gamma) / m.load_factor, -1.0, 1.0))
    return float(g * np.tan(mu) / U)


__all__ = ["Maneuver", "maneuver_for", "flight_state", "FlightState", "body_to_ned", "euler_angles",
           "coordinated_turn_rate", "STRAIGHT", "TURN", "PULLUP"]
