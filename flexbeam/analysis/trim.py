"""Trim: steady, wings-level flight at a given airspeed and flight-path angle.

The trim problem is the steady residual R(0, x, u) = 0 of the free aircraft, made square as
follows.  The rigid-body velocity of a free structure is not fixed by R, so the reference
node's velocity and angular velocity are pinned: V_ref = U (cos a, 0, -sin a) in body axes
(x forward, z up), Omega_ref = 0.  Its attitude (the carried inertial directions, gravity)
is pinned to a pitch angle theta = a + gamma, replacing the reference-node direction
equations.  Six multipliers lambda (a force and a moment at the reference node, node frame)
absorb the overall force and moment imbalance; the longitudinal ones (forward and vertical
force, pitching moment) are required to vanish, which determines the angle of attack a,
the thrust and the trim control.  The lateral multipliers are left free and reported: they
vanish for a symmetric aircraft and measure the lateral imbalance otherwise.  Without
engines the flight-path angle is the unknown instead of the thrust (a glide).

Body axes are the file frame's: forward +x, up opposite to gravity.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..errors import ConfigError, ConvergenceError
from ..model.aircraft import Aircraft
from ..engine.system import System
from ..system.setup import SystemSetup
from ..engine.trim_data import trim_axes, trim_inputs
from .newton import NewtonOutcome, continuation, newton
from .shape import Shape, member_view, recover_shape
from .static import MemberState


def pitch_axis(system: System) -> np.ndarray:
    """The body pitch axis of ``system`` in the file frame: forward x (projected normal to
    gravity) crossed with up, i.e. pointing left; a right-hand rotation about it lifts the nose.

    Parameters
    ----------
    system : System

    Returns
    -------
    ndarray (3,)
    """
    return trim_axes(system)[2]


def _pitch_rotation(axis: np.ndarray, theta: float) -> np.ndarray:
    """Body -> inertial rotation by a pitch angle theta (nose up positive) about ``axis``."""
    k = axis
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * K @ K


def trim_attitude(system: System, pitch_angle_rad: float) -> np.ndarray:
    """Reference-node frame -> inertial rotation of a trim with pitch angle ``pitch_angle_rad``.

    The inertial frame is the file frame at the start (x forward, z up); the trim pitches the
    body by theta about :func:`pitch_axis`, and the reference node's frame is the file frame
    rotated by its undeformed node frame.  This is the ``attitude`` a run from the trim starts
    with (:meth:`flexbeam.timedomain.integrate.Stepper.initial_state`).

    Parameters
    ----------
    system : System
    pitch_angle_rad : float
        Trim pitch angle, rad (:attr:`TrimResult.pitch_angle_rad`).

    Returns
    -------
    ndarray (3, 3)
    """
    return _pitch_rotation(pitch_axis(system), pitch_angle_rad) @ system.mesh.node_frame[system.root]


@dataclass(frozen=True, eq=False)
class TrimResult:
    """Outcome of :func:`trim`.

    Attributes
    ----------
    converged : bool
    airspeed_m_s, density_kg_m3 : float
    flight_path_angle_rad : float
        Climb positive (solved for in a glide).
    angle_of_attack_rad : float
        At the reference node, body axes.
    pitch_angle_rad : float
    thrust_N : float
        Total; each engine carries an equal share.
    controls_rad : dict of str -> float
        Every control of the file (non-trim controls at zero).
    lateral_residual : ndarray (3,)
        Unbalanced side force (N) and roll, yaw moments (N m) at the reference node.
    residual_norm : float
    iterations : int
    x, u : ndarray
        The trimmed state and inputs of ``system``.
    system : System
    shape : Shape
        Deformed shape in body axes (reference node at its undeformed position).
    members : dict of str -> MemberState
    """

    converged: bool
    airspeed_m_s: float
    density_kg_m3: float
    flight_path_angle_rad: float
    angle_of_attack_rad: float
    pitch_angle_rad: float
    thrust_N: float
    controls_rad: dict
    lateral_residual: np.ndarray
    residual_norm: float
    iterations: int
    x: np.ndarray
    u: np.ndarray
    system: System
    shape: Shape
    members: dict = field(default_factory=dict)

    def attitude(self) -> np.ndarray:
        """Rotation of the reference node's frame to the inertial frame at this trim: the start
        attitude of a run from it (see :func:`trim_attitude`).

        Returns
        -------
        ndarray (3, 3)
        """
        return trim_attitude(self.system, self.pitch_angle_rad)

    @property
    def angle_of_attack_deg(self) -> float:
        """Angle of attack at the reference node, deg."""
        return float(np.degrees(self.angle_of_attack_rad))

    def summary(self) -> str:
        """A few lines of the key numbers (also the ``repr``); the full data stay in the attributes.

        Returns
        -------
        str
        """
        lat = self.lateral_residual
        ctl = ", ".join(f"{k} {np.degrees(v):.4f} deg" for k, v in self.controls_rad.items()) or "none"
        return "\n".join([
            f"TrimResult ({self.system.aircraft.name}): {'converged' if self.converged else 'NOT converged'} "
            f"in {self.iterations} iterations, residual {self.residual_norm:.2e}",
            f"  airspeed {self.airspeed_m_s:g} m/s, density {self.density_kg_m3:g} kg/m^3, flight-path angle "
            f"{np.degrees(self.flight_path_angle_rad):.3f} deg",
            f"  angle of attack {self.angle_of_attack_deg:.4f} deg, pitch {np.degrees(self.pitch_angle_rad):.4f} deg, "
            f"thrust {self.thrust_N:.4g} N; controls: {ctl}",
            f"  lateral imbalance: side force {lat[0]:.1e} N, roll {lat[1]:.1e} N m, yaw {lat[2]:.1e} N m",
            f"  members {', '.join(self.members)}; full data in .x, .u, .shape, .members"])

    __repr__ = summary

    def to_json(self) -> dict:
        """The JSON contract of ``flexbeam trim --json``."""
        return {
            "converged": bool(self.converged),
            "airspeed_m_s": self.airspeed_m_s,
            "density_kg_m3": self.density_kg_m3,
            "flight_path_angle_deg": float(np.degrees(self.flight_path_angle_rad)),
            "angle_of_attack_deg": self.angle_of_attack_deg,
            "pitch_angle_deg": float(np.degrees(self.pitch_angle_rad)),
            "thrust_N": self.thrust_N,
            "controls_deg": {k: float(np.degrees(v)) for k, v in self.controls_rad.items()},
            "lateral_residual": {"side_force_N": float(self.lateral_residual[0]),
                                 "roll_moment_Nm": float(self.lateral_residual[1]),
                                 "yaw_moment_Nm": float(self.lateral_residual[2])},
            "iterations": int(self.iterations),
            "members": {name: {"positions_m": ms.positions.tolist()} for name, ms in self.members.items()},
        }


class _TrimProblem:
    """The square trim system in z = [x, lambda (6), a, thrust or gamma, control]."""

    def __init__(self, system: System, airspeed: float, density: float, gamma: float, control: str):
        self.s = system
        ac = system.aircraft
        L = system.layout
        self.L = L
        self.U, self.rho, self.gamma = airspeed, density, gamma
        self.glide = L.n_engines == 0
        self.ctrl = [c.name for c in ac.controls].index(control)
        # right-hand rotation about the pitch axis lifts the nose
        self.fwd, self.up, self.pitch_axis = trim_axes(system)
        self.C_ref = system.mesh.node_frame[system.root]
        nx = L.n_x
        self.n = nx + 9
        self.i_lam = nx
        self.i_alpha, self.i_second, self.i_ctrl = nx + 6, nx + 7, nx + 8
        nv = L.node_vars()[system.root]
        self.v_cols, self.w_cols, self.d_cols = nv[0:3], nv[3:6], nv[6:]
        self.node_rows = L.node_eqs()[system.root]
        self.root_rows = L.root_eqs()
        self.scale_force = None

    # -- targets -------------------------------------------------------------------
    def _rot(self, theta):
        """Body -> inertial rotation for a pitch angle theta (nose up positive)."""
        return _pitch_rotation(self.pitch_axis, theta)

    def targets(self, alpha, gamma):
        """Reference-node velocity (node frame) and direction states for (alpha, gamma)."""
        v_body = self.U * (np.cos(alpha) * self.fwd - np.sin(alpha) * self.up)
        R = self._rot(alpha + gamma)
        axes = self.s.directions.axes  # inertial unit vectors (file frame at zero attitude)
        d = np.array([self.C_ref.T @ (R.T @ a) for a in axes])
        return self.C_ref.T @ v_body, d

    def d_targets(self, alpha, gamma, h=1e-7):
        """Derivatives of the targets with respect to alpha and theta (central differences of
        closed-form trigonometric expressions, exact to rounding)."""
        vp, dp = self.targets(alpha + h, gamma)
        vm, dm = self.targets(alpha - h, gamma)
        gp = self.targets(alpha, gamma + h)[1]
        gm = self.targets(alpha, gamma - h)[1]
        return (vp - vm) / (2 * h), (dp - dm).ravel() / (2 * h), (gp - gm).ravel() / (2 * h)

    # -- unknowns ------------------------------------------------------------------
    def split(self, z):
        x = z[:self.L.n_x]
        lam = z[self.i_lam:self.i_lam + 6]
        alpha = z[self.i_alpha]
        thrust = 0.0 if self.glide else z[self.i_second]
        gamma = z[self.i_second] if self.glide else self.gamma
        return x, lam, alpha, thrust, gamma, z[self.i_ctrl]

    def inputs(self, z, gravity_factor=1.0):
        *_, thrust, _, delta = self.split(z)
        return trim_inputs(self.s, self.rho, thrust, delta, self.ctrl, gravity_factor)

    def long_rows(self):
        """Selectors of the longitudinal multipliers (forward, vertical force; pitch moment)."""
        Ct = self.C_ref.T
        return np.array([np.concatenate([Ct @ self.fwd, np.zeros(3)]),
                         np.concatenate([Ct @ self.up, np.zeros(3)]),
                         np.concatenate([np.zeros(3), Ct @ self.pitch_axis])])

    def lat_rows(self):
        Ct = self.C_ref.T
        side = np.cross(self.up, self.fwd)
        return np.array([np.concatenate([Ct @ side, np.zeros(3)]),
                         np.concatenate([np.zeros(3), Ct @ self.fwd]),
                         np.concatenate([np.zeros(3), Ct @ self.up])])

    # -- residual and Jacobian --------------------------------------------------------
    def residual(self, z, gf=1.0):
        s, L = self.s, self.L
        x, lam, alpha, thrust, gamma, delta = self.split(z)
        u = self.inputs(z, gf)
        r = s.f(x, u)
        r[self.node_rows] += lam
        vt, dt = self.targets(alpha, gamma)
        *_, V, W, D = L.split(x)
        r[self.root_rows] = (D[s.root] - dt).ravel()
        extra = np.concatenate([V[s.root] - vt, W[s.root], self.long_rows() @ lam])
        return np.concatenate([r, extra])

    def jacobian(self, z, gf=1.0):
        s, L = self.s, self.L
        x, lam, alpha, thrust, gamma, delta = self.split(z)
        u = self.inputs(z, gf)
        J = s.jacobian(np.zeros(L.n_x), x, u).tolil()
        J[self.root_rows, :] = 0.0
        J = J.tocsr()
        # root rows: d_ref - d_target
        Jd = sp.csr_matrix((np.ones(len(self.d_cols)), (self.root_rows, self.d_cols)), shape=J.shape)
        B = s.input_jacobian(np.zeros(L.n_x), x, u).tocsc()
        dv, dd_alpha, dd_theta = self.d_targets(alpha, gamma)
        extra = np.zeros((L.n_eq, 9))
        extra[self.node_rows, 0:6] = np.eye(6)
        extra[self.root_rows, 6] = -dd_alpha
        if self.glide:
            extra[self.root_rows, 7] = -dd_theta
        else:
            extra[:, 7] = np.asarray(B[:, L.u_thrust].sum(axis=1)).ravel() / L.n_engines
        extra[:, 8] = B[:, L.u_controls.start + self.ctrl].toarray().ravel()
        extra_cols = sp.csr_matrix(extra)
        top = sp.hstack([J + Jd, extra_cols.tocsr()])
        n_x = L.n_x
        bottom = sp.lil_matrix((9, n_x + 9))
        for i in range(3):
            bottom[i, self.v_cols[i]] = 1.0
            bottom[i, n_x + 6] = -dv[i]
            bottom[3 + i, self.w_cols[i]] = 1.0
        bottom[6:9, n_x:n_x + 6] = self.long_rows()
        return sp.vstack([top, bottom.tocsr()]).tocsc()

    def initial(self, alpha, thrust):
        """Rigid translation at (alpha, gamma) with undeformed structure."""
        s, L = self.s, self.L
        z = np.zeros(self.n)
        x = z[:L.n_x]
        x[:] = s.initial_state()
        *_, V, W, D = L.split(x)
        vt, dt = self.targets(alpha, self.gamma)
        v_body = self.C_ref @ vt
        frames = s.mesh.node_frame
        V[:] = np.einsum("nji,j->ni", frames, v_body)
        R = self._rot(alpha + self.gamma)
        D[:] = np.einsum("nji,kj->nki", frames, np.array([R.T @ a for a in s.directions.axes]))
        z[self.i_alpha] = alpha
        z[self.i_second] = self.gamma if self.glide else thrust
        return z


def trim(aircraft: Aircraft | System, airspeed: float | None = None, density: float | None = None,
         flight_path_angle: float | None = None, initial: TrimResult | None = None, tol: float = 1e-9,
         max_iter: int = 30, verbose: bool = False) -> TrimResult:
    """Trim a free aircraft in steady, wings-level flight.

    Parameters
    ----------
    aircraft : Aircraft or System
        A free aircraft with gravity, lifting surfaces and exactly one trim control
        (``[flight] trim_controls``).
    airspeed : float, optional
        m/s (default: the file's).
    density : float, optional
        kg/m^3 (default: the file's).
    flight_path_angle : float, optional
        rad, climb positive (default: the file's); ignored in a glide (no engines).
    initial : TrimResult, optional
        Start from this trim (sweeps restart from the previous point); used when its system has
        the same unknowns as this one (the same aircraft, or a variant with the same mesh).
    tol : float
        Scaled residual tolerance.
    max_iter : int
    verbose : bool

    Returns
    -------
    TrimResult

    Raises
    ------
    ConfigError
        If the aircraft cannot be trimmed as described (not free, no gravity, no lift, not
        exactly one trim control) or the inputs are invalid.
    ConvergenceError
        If Newton's method fails even with continuation in the weight; the message says
        what was tried.
    """
    system = aircraft if isinstance(aircraft, SystemSetup) else System.of(aircraft)
    ac = system.aircraft
    fl = ac.flight
    U = fl.airspeed if airspeed is None else float(airspeed)
    rho = fl.density if density is None else float(density)
    gamma = fl.flight_path_angle if flight_path_angle is None else float(flight_path_angle)
    _check_inputs(system, U, rho, gamma)
    prob = _TrimProblem(system, U, rho, gamma, fl.trim_controls[0])
    L = system.layout
    x_scale, r_scale = system.scales(prob.inputs(np.zeros(prob.n)), airspeed=U)
    lam_scale = np.concatenate([r_scale[prob.node_rows]])
    z_scale = np.concatenate([x_scale, lam_scale, [0.1, max(1.0, np.max(r_scale[prob.node_rows[:3]])) if not prob.glide else 0.1, 0.1]])
    rz_scale = np.concatenate([r_scale, [U] * 3, [1.0] * 3, lam_scale[[0, 1, 5]]])
    rz_scale[prob.root_rows] = 1.0

    solver = system.trim_solver() if hasattr(system, "trim_solver") else None  # None: the numpy reference

    def solve(z0, gf):  # the numpy reference's Newton (no compiler)
        return newton(lambda z: prob.residual(z, gf), lambda z: prob.jacobian(z, gf), z0, r_scale=rz_scale,
                      x_scale=z_scale, tol=tol, max_iter=max_iter)

    def compiled(z0, weight_march):  # the engine's Newton (trim.c), the same rules
        z, info = solver.solve_from(system.default_inputs(), U, rho, gamma, z0, weight_march, tol, max_iter)
        reason = info["reason"] or ""
        return NewtonOutcome(z, info["converged"], info["iterations"], [info["residual_norm"]], reason), info

    history, iterations, tried = [], 0, []
    if initial is not None and initial.system.layout == system.layout:  # same unknowns: restartable
        z0 = np.zeros(prob.n)
        z0[:L.n_x] = initial.x
        z0[prob.i_alpha] = initial.angle_of_attack_rad
        z0[prob.i_second] = initial.flight_path_angle_rad if prob.glide else initial.thrust_N
        z0[prob.i_ctrl] = initial.controls_rad[fl.trim_controls[0]]
        # rescale the velocity field to the new airspeed
        *_, V, _W, _D = L.split(z0[:L.n_x])
        V *= U / initial.airspeed_m_s
        out = solve(z0, 1.0) if solver is None else compiled(z0, False)[0]
        history += out.residual_history
        iterations += out.iterations
        tried.append(f"restart from the previous trim ({out.reason or 'ok'})")
        if out.converged:
            return _result(prob, out.x, iterations, history)
    # continuation in the weight from the undeformed, weightless aircraft
    z_init = prob.initial(_alpha_guess(system, U, rho), 0.0)
    if solver is None:
        path = continuation(lambda gf, z0: solve(z0, gf), z_init, label="weight fraction", verbose=verbose)
        complete, reached, failures = path.complete, (path.steps[-1] if path.steps else 0.0), path.failures[-3:]
        history += path.residual_history
        iterations += path.iterations
        z = path.x
    else:
        out, info = compiled(z_init, True)
        complete, reached, failures = out.converged, info["weight_fraction"], []
        if not complete:
            tried.append(out.reason)
        history += out.residual_history
        iterations += out.iterations
        z = out.x
    if not complete:
        tried += [f"weight fraction {g:.3f}: {why}" for g, why in failures]
        raise ConvergenceError(
            f"trim at {U:g} m/s, density {rho:g} kg/m^3 did not converge: continuation in the weight "
            f"reached {reached:.3f} of the full weight ({'; '.join(tried[-3:])}). The airspeed may be too "
            f"low for the lift available, or the trim control may saturate.",
            residual_history=history, load_factor=reached)
    return _result(prob, z, iterations, history)


def _alpha_guess(system: System, U, rho):
    """Rigid-aircraft angle of attack: weight / (q S Cl_alpha), capped at 10 deg."""
    am = system.aero.am
    m = system.mesh
    weight = (float(np.sum(m.mass[:, 0, 0] * m.dl)) + float(np.sum(m.node_mass[:, 0, 0]))) \
        * float(np.linalg.norm(system.aircraft.gravity))
    S = float(np.sum(2 * am.strips.b * m.dl[am.strip_elems]))
    cla = float(np.mean(am.strips.Cla)) if am.strips.n else 2 * np.pi
    cl0 = float(np.mean(am.strips.Cl0)) if am.strips.n else 0.0
    return float(np.clip((weight / (0.5 * rho * U ** 2 * S) - cl0) / cla, -0.1, 0.17))


def _check_inputs(system: System, U, rho, gamma):
    ac = system.aircraft
    src = ac.source
    if system.clamped:
        raise ConfigError("trim needs a free aircraft; this structure is clamped", source=src,
                          key="boundary.type", hint='use type = "free" with a reference node, or flutter')
    if not ac.has_gravity:
        raise ConfigError("trim needs gravity", source=src, key="aircraft.gravity_m_s2",
                          hint="give gravity_m_s2 = [0, 0, -9.80665]")
    if system.aero is None or not (system.aero.am.strips.n or system.aero.am.rigid.n):
        raise ConfigError("trim needs lifting surfaces", source=src, key="surfaces",
                          hint="add [[surfaces]] tables")
    if len(ac.flight.trim_controls) != 1:
        raise ConfigError(f"trim needs exactly one trim control (pitch), got {list(ac.flight.trim_controls)}",
                          source=src, key="flight.trim_controls",
                          hint='name the pitch control, e.g. trim_controls = ["flap"]')
    for name, val, unit in (("airspeed", U, "m/s"), ("density", rho, "kg/m^3")):
        if not (np.isfinite(val) and val > 0):
            raise ConfigError(f"{name} must be a positive number of {unit}, got {val!r}", source="arguments",
                              key=name)
    if not (np.isfinite(gamma) and abs(gamma) < np.pi / 2):
        raise ConfigError(f"flight-path angle must be a finite angle in rad within +-pi/2, got {gamma!r}",
                          source="arguments", key="flight_path_angle")


def _result(prob: _TrimProblem, z, iterations, history) -> TrimResult:
    s = prob.s
    x, lam, alpha, thrust, gamma, delta = prob.split(z)
    u = prob.inputs(z)
    ac = s.aircraft
    limits = {c.name: c.limits for c in ac.controls}
    name = ac.flight.trim_controls[0]
    lo, hi = limits[name]
    if not lo <= delta <= hi:
        raise ConvergenceError(
            f"trim needs {name} = {np.degrees(delta):.2f} deg, outside its limits "
            f"[{np.degrees(lo):.1f}, {np.degrees(hi):.1f}] deg: the control saturates at "
            f"{prob.U:g} m/s", residual_history=history, load_factor=1.0)
    if abs(alpha) > np.radians(25):
        raise ConvergenceError(f"trim needs an angle of attack of {np.degrees(alpha):.1f} deg: the airspeed "
                               f"{prob.U:g} m/s is too low for the lift available", residual_history=history,
                               load_factor=1.0)
    controls = {c.name: 0.0 for c in ac.controls}
    controls[name] = float(delta)
    shape = recover_shape(s, x)
    members = {k: MemberState(**v) for k, v in member_view(s, x, shape).items()}
    return TrimResult(converged=True, airspeed_m_s=prob.U, density_kg_m3=prob.rho, flight_path_angle_rad=float(gamma),
                      angle_of_attack_rad=float(alpha), pitch_angle_rad=float(alpha + gamma), thrust_N=float(thrust),
                      controls_rad=controls, lateral_residual=prob.lat_rows() @ lam,
                      residual_norm=history[-1] if history else 0.0, iterations=iterations, x=x.copy(), u=u,
                      system=s, shape=shape, members=members)
