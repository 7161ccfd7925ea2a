"""The trim problem as data for the compiled engine (``fmu_src/engine/trim.c``).

:func:`trim_arrays` writes the "trim.*" arrays with which the engine re-trims a free aircraft
at another flight condition (airspeed, density, flight-path angle) from a converged trim, the
problem of :class:`flexbeam.analysis.trim._TrimProblem` (same unknowns, residual, scaling and Newton
rules; the C side makes no modelling choice of its own):

========================  =======  ==========================================================
name                      dtype    meaning
========================  =======  ==========================================================
trim.format               int32    :data:`FORMAT` (checked by trim.c)
trim.mode                 int32    0: trim of a free aircraft; 1: static equilibrium of a clamped
                                   wing in a wind tunnel (:func:`static_arrays`: only the arrays
                                   format, mode, x0, start, slots, newton, force, x/r_scale)
trim.glide                int32    1: no engines, the flight-path angle is solved for
trim.x0                   f64 n    the start trim's unknowns (wings-level flight)
trim.start                f64 6    its airspeed m/s, density kg/m^3, flight-path angle rad,
                                   angle of attack rad, total thrust N, pitch axis value rad
trim.slots                int32 4  index in u of the density, of the first engine's thrust, the
                                   number of engines, index of the first control
trim.limits               f64 2    largest |angle of attack| and |sideslip| rad
trim.gravity              f64 1    |g|, m/s^2 (the turn and pull-up rates)
trim.axis_u               f64 3,nu the pitch, roll and yaw axes' input directions (u per unit of
                                   the axis: control gains, or thrust per N m of differential
                                   thrust), zero rows for the axes the file does not give
trim.axis_present         int32 3  which axes the file gives
trim.yaw_thrust           int32 1  1: the yaw axis is differential thrust (N m, its scale a moment)
trim.thrust_u             f64 nu   u per N of total thrust (each engine's equal share)
trim.control_limits       f64 c,2  every control's limits (lo, hi) rad, in u's order
trim.control_names        int32    the controls' names, bytes, each NUL-terminated
trim.newton               f64 4    tol, max_iter, divergence factor (flexbeam.analysis.newton.newton),
                                   smallest continuation step (flexbeam.analysis.newton.continuation)
trim.node_rows            int32 6  equations of the reference node (the multipliers' rows)
trim.root_rows            int32 3d its direction equations (replaced by D - target)
trim.v_cols, trim.w_cols  int32 3  its V and Omega in x
trim.d_cols               int32 3d its carried directions in x (direction k, component i: 3k+i)
trim.vel_cols             int32    every node's V in x (rescaled by U_new / U_start at a restart)
trim.dir_axes             f64 d,3  the carried directions' inertial (file-frame) unit vectors
trim.axes                 f64 3,3  body forward, up and pitch (right) axes (rows), file frame
trim.C_ref                f64 3,3  undeformed frame of the reference node (node -> file frame)
trim.force                f64 2    F = max(force[0], force[1] rho max(1, U)^2): the force scale
                                   of System.scales at (U, rho) with no thrust
trim.x_scale              f64 3,n  per unknown (c, a, b): scale = c F^a max(1, U)^b
trim.r_scale              f64 3,n  per equation, the same
========================  =======  ==========================================================

The maneuvers (:mod:`flexbeam.analysis.maneuver`) are the engine's too: fb_trim_solve_maneuver
takes a bank angle, a load factor and a sideslip and chooses the unknowns as
flexbeam.analysis.trim._TrimProblem does (the lateral ones from the axes present).

``trim.x_scale`` and ``trim.r_scale`` are System.scales written as monomials in the force and
speed scales, found by evaluating System.scales at a few conditions and checked at two more.
"""
from __future__ import annotations

import numpy as np

from .binding import C

#: Version of the "trim.*" array set (FB_DATA_TRIM_FORMAT, checked by trim.c).
FORMAT = C["FB_DATA_TRIM_FORMAT"]
#: The largest |angle of attack| a trim may need (flexbeam.analysis.trim._result), rad.
ALPHA_MAX_RAD = float(np.radians(25))
#: The largest |sideslip| a trim may need, rad (beyond it strip theory's spanwise flow is ignored).
BETA_MAX_RAD = float(np.radians(30))


def trim_axes(system) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Body forward, up and pitch axes of a trim in the file frame: forward x made normal to
    gravity, up opposite to gravity, pitch = forward x up (pointing right, starboard; a right-hand
    rotation about it lifts the nose)."""
    g = np.asarray(system.aircraft.gravity, float)
    down = g / np.linalg.norm(g)
    fwd = np.array([1.0, 0.0, 0.0])
    fwd = fwd - (fwd @ down) * down
    fwd = fwd / np.linalg.norm(fwd)
    up = -down
    return fwd, up, np.cross(fwd, up)


def axis_inputs(system, engines_out=()) -> dict:
    """The trim axes' input directions and the thrust's shares (what the trim's border unknowns
    move in u).

    Parameters
    ----------
    system : flexbeam.System
    engines_out : sequence of str
        Engines without thrust.

    Returns
    -------
    dict
        ``axes`` {axis: (n_u,) u per unit of the axis: the mix's control gains, or for a yaw
        axis by differential thrust the thrust changes per N m}, ``share_all`` and
        ``share_run`` (n_engines,): each engine's share of the thrust with all running and
        with ``engines_out`` out, ``running`` (bool per engine).

    Raises
    ------
    ConfigError
        An unknown engine, every engine out, or a differential thrust the running engines
        cannot give (equal yaw arms).
    """
    from ..errors import ConfigError

    ac, L = system.aircraft, system.layout
    names = [c.name for c in ac.controls]
    engines = [e.name for e in ac.engines]
    for e in engines_out:
        if e not in engines:
            raise ConfigError(f"unknown engine {e!r} in engine_out; engines are {engines}", source="arguments",
                              key="engine_out")
    running = np.array([e not in engines_out for e in engines], bool)
    if L.n_engines and not running.any():
        raise ConfigError("every engine is out: nothing holds the airspeed", source="arguments", key="engine_out",
                          hint="a glide is the trim of a file without engines")
    axes = {}
    for name, ax in ac.flight.axes().items():
        v = np.zeros(L.n_u)
        if ax.differential_thrust:
            v[L.u_thrust] = _differential_weights(system, running)
        for c, gain in ax.mix:
            v[L.u_controls.start + names.index(c)] += gain
        axes[name] = v
    return {"axes": axes, "share_all": np.full(L.n_engines, 1.0 / max(L.n_engines, 1)),
            "share_run": running / max(running.sum(), 1), "running": running}


def _differential_weights(system, running):
    """Per-engine thrust per N m of yawing moment (body down axis, nose right), zero in total, the
    smallest changes: w = a' / (a' . a), a the undeformed yaw arms, a' = a - mean(a) over the
    running engines."""
    from ..errors import ConfigError

    ac, m = system.aircraft, system.mesh
    ref = m.node_pos[system.root]
    down = -trim_axes(system)[1]
    arms = np.array([np.cross(m.node_pos[m.node(e.at)] - ref, np.asarray(e.direction, float)
                              / np.linalg.norm(e.direction)) @ down for e in ac.engines])
    a = np.where(running, arms, 0.0)
    ap = np.where(running, a - a[running].mean(), 0.0)
    if not ap @ a > 1e-9 * max(1.0, np.abs(arms).max()) ** 2:
        raise ConfigError("yaw by differential thrust needs running engines with different yaw arms",
                          source=ac.source, key="flight.trim_controls.yaw",
                          hint="place engines on either side of the reference node")
    return ap / (ap @ a)


def trim_inputs(system, density: float, thrust: float = 0.0, axes: dict | None = None, gravity_factor: float = 1.0,
                share=None) -> np.ndarray:
    """The input vector of a trim: the file's, with the gravity factor, density, total thrust
    (shared equally by the engines, or by ``share``) and the trim axes' values ``axes``
    ({axis: value}, through :func:`axis_inputs`)."""
    L = system.layout
    u = system.default_inputs()
    u[0] = gravity_factor
    u[L.u_density] = density
    if L.n_engines:
        u[L.u_thrust] = thrust * (np.full(L.n_engines, 1.0 / L.n_engines) if share is None else share)
    if axes:
        dirs = axis_inputs(system)["axes"]
        for name, value in axes.items():
            u += value * dirs[name]
    return u


def _scales(system, U: float, rho: float):
    """System.scales at airspeed U and density rho with the trim's inputs at zero thrust and
    controls (as flexbeam.analysis.trim.trim computes them)."""
    return system.scales(trim_inputs(system, rho), airspeed=U)


def _monomials(scales_at) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(force, x_mono, r_mono): the force-scale constants and per entry (c, a, b) with
    scale = c F^a S^b, S = max(1, U), for ``scales_at(U, rho)`` -> (x_scale, r_scale)."""
    f_base = float(scales_at(1.0, 0.0)[0][0])  # x_scale[0]: the first element force
    rho_big = 1e8 * f_base
    f_aero = float(scales_at(1.0, rho_big)[0][0])
    k_aero = f_aero / rho_big if f_aero > 1.5 * f_base else 0.0
    force = np.array([f_base, k_aero])

    def F(U, rho):
        return max(f_base, k_aero * rho * max(1.0, U) ** 2)

    # three conditions where the force and the speed scales change independently
    r0 = rho_big if k_aero > 0 else 1.0
    conds = [(2.0, r0), (4.0, r0), (2.0, 2 * r0)]
    sx, sr = zip(*[scales_at(U, rho) for U, rho in conds])
    out = []
    for s in (sx, sr):
        A, B, C = (np.asarray(v, float) for v in s)
        if k_aero > 0:
            a = np.log2(C / A)
            b = np.log2(B / A) - 2 * a
        else:  # no lifting area: the force scale is constant
            a = np.zeros_like(A)
            b = np.log2(B / A)
        a, b = np.round(a), np.round(b)
        c = A / (F(*conds[0]) ** a * 2.0 ** b)
        out.append(np.vstack([c, a, b]))
    # check at two other conditions (the low-speed one on the constant force branch)
    for U, rho in ((0.5, 0.0), (37.0, 0.3)):
        sx_, sr_ = scales_at(U, rho)
        for (c, a, b), ref in zip(out, (sx_, sr_)):
            got = c * F(U, rho) ** a * max(1.0, U) ** b
            if not np.allclose(got, ref, rtol=1e-12, atol=0.0):
                raise ValueError("System.scales is no longer a monomial in the force and speed scales: "
                                 "update flexbeam.engine.trim_data")
    return force, out[0], out[1]


def trim_arrays(system, tr) -> dict[str, np.ndarray]:
    """The "trim.*" arrays of ``system`` with ``tr`` as the start of every re-trim.

    Parameters
    ----------
    system : flexbeam.System
        A free aircraft with a pitch trim axis (what :func:`flexbeam.analysis.trim.trim` accepts).
    tr : flexbeam.analysis.trim.TrimResult
        A converged wings-level trim of ``system`` (the build-time trim of an FMU).

    Returns
    -------
    dict of str -> ndarray
    """
    if tr.maneuver.lateral or tr.maneuver.kind != "straight":
        raise ValueError("the engine re-trims from a wings-level trim; give one (trim without a maneuver)")
    return problem_arrays(system, tr.x, [tr.airspeed_m_s, tr.density_kg_m3, tr.flight_path_angle_rad,
                                         tr.angle_of_attack_rad, tr.thrust_N, tr.trim_axes.get("pitch", 0.0)])


def problem_arrays(system, x0, start) -> dict[str, np.ndarray]:
    """The "trim.*" arrays (mode 0) of the trim problem of ``system``
    (:class:`flexbeam.analysis.trim._TrimProblem`: the same unknowns, residual, scaling and
    Newton rules, wings level or in a maneuver), with the start ``x0`` and ``start`` = (airspeed
    m/s, density kg/m^3, flight-path angle rad, angle of attack rad, total thrust N, pitch axis
    rad) of a wings-level trim from which ``fb_trim_solve`` marches to another condition and
    maneuver (for ``fb_trim_solve_from``, which starts from the unknowns it is given, any
    consistent values).

    Parameters
    ----------
    system : flexbeam.System
        A free aircraft with a pitch trim axis.
    x0 : ndarray (n,)
    start : sequence of 6 float

    Returns
    -------
    dict of str -> ndarray
    """
    ac, L = system.aircraft, system.layout
    force, xm, rm = _monomials(lambda U, rho: _scales(system, U, rho))
    nd = system.directions.n_dir
    nv = L.node_vars()[system.root]
    fwd, up, pitch = trim_axes(system)
    i32 = lambda v: np.asarray(v, np.int32).reshape(-1)  # noqa: E731
    ai = axis_inputs(system)
    axis_u = np.zeros((3, L.n_u))
    present = np.zeros(3, np.int32)
    for k, name in enumerate(("pitch", "roll", "yaw")):
        if name in ai["axes"]:
            axis_u[k] = ai["axes"][name]
            present[k] = 1
    yaw = ac.flight.axes().get("yaw")
    thrust_u = np.zeros(L.n_u)
    thrust_u[L.u_thrust] = ai["share_all"]
    names = b"".join(c.name.encode("utf-8") + b"\0" for c in ac.controls)
    return {
        "trim.format": np.int32(FORMAT),
        "trim.mode": np.int32(0),
        "trim.glide": np.int32(L.n_engines == 0),
        "trim.x0": np.asarray(x0, float),
        "trim.start": np.asarray(start, float).reshape(6),
        "trim.slots": i32([L.u_density, L.u_thrust.start, L.n_engines, L.u_controls.start]),
        "trim.limits": np.array([ALPHA_MAX_RAD, BETA_MAX_RAD]),
        "trim.gravity": np.array([float(np.linalg.norm(ac.gravity))]),
        "trim.axis_u": axis_u,
        "trim.axis_present": present,
        "trim.yaw_thrust": np.int32(bool(yaw is not None and yaw.differential_thrust)),
        "trim.thrust_u": thrust_u,
        "trim.control_limits": np.array([c.limits for c in ac.controls], float).reshape(-1, 2),
        "trim.control_names": np.frombuffer(names or b"\0", np.uint8).astype(np.int32),
        "trim.newton": np.array([1e-9, 30, 1e8, 1.0 / 256]),  # flexbeam.analysis.trim.trim's tol, max_iter
        "trim.node_rows": i32(L.node_eqs()[system.root]),
        "trim.root_rows": i32(L.root_eqs()),
        "trim.v_cols": i32(nv[0:3]), "trim.w_cols": i32(nv[3:6]), "trim.d_cols": i32(nv[6:]),
        "trim.vel_cols": i32(L.node_vars()[:, 0:3]),
        "trim.dir_axes": np.asarray(system.directions.axes, float).reshape(nd, 3),
        "trim.axes": np.vstack([fwd, up, pitch]),
        "trim.C_ref": np.asarray(system.mesh.node_frame[system.root], float),
        "trim.force": force,
        "trim.x_scale": xm,
        "trim.r_scale": rm,
    }


def static_arrays(system, st) -> dict[str, np.ndarray]:
    """The "trim.*" arrays (mode 1) of a clamped wing in its wind tunnel: the engine re-solves its
    static aeroelastic equilibrium (flexbeam.analysis.static.solve_static's Newton rules) at another tunnel
    speed from ``st``, the tunnel flow scaled by U_new / U_start.

    Parameters
    ----------
    system : flexbeam.System
        Clamped, with aerodynamics.
    st : flexbeam.analysis.static.StaticResult
        Its equilibrium in the tunnel flow ``st.u`` (the build-time one of a wind-tunnel FMU).

    Returns
    -------
    dict of str -> ndarray
        "trim.start" is (U, rho, 0, 0, 0, 0); "trim.slots" (index of the density, of the wind's
        first component, 0, index of the wind's first component).
    """
    L = system.layout
    u0 = np.asarray(st.u, float)
    w0 = u0[L.u_wind].copy()
    U0 = float(np.linalg.norm(w0))
    if not U0 > 0:
        raise ValueError("a wind-tunnel equilibrium needs a tunnel flow (the wind input is zero)")

    def scales_at(U, rho):
        u = u0.copy()
        u[L.u_wind] = w0 * (U / U0)
        u[L.u_density] = rho
        return system.scales(u)

    force, xm, rm = _monomials(scales_at)
    i32 = lambda v: np.asarray(v, np.int32).reshape(-1)  # noqa: E731
    return {
        "trim.format": np.int32(FORMAT),
        "trim.mode": np.int32(1),
        "trim.x0": np.asarray(st.x, float),
        "trim.start": np.array([U0, u0[L.u_density], 0.0, 0.0, 0.0, 0.0]),
        "trim.slots": i32([L.u_density, L.u_wind.start, 0, L.u_wind.start]),
        "trim.newton": np.array([1e-10, 25, 1e8, 1.0 / 1024]),  # flexbeam.analysis.static.solve_static's
        "trim.force": force,
        "trim.x_scale": xm,
        "trim.r_scale": rm,
    }
