"""The aerodynamic arrays of the compiled engine ("aero.*"): a System's AeroCoupling as data.

Everything the C module ``fmu_src/engine/aero.c`` evaluates is written here from the
:class:`flexbeam.system.aero_coupling.AeroCoupling` of a :class:`flexbeam.System`: strip and
rigid-surface parameters (:class:`flexbeam.aero.strip.StripParams`, host frames as in
:mod:`flexbeam.aero.build`), fuselage elements, the Peters inflow vectors, the positions of
density, wind, controls and station winds in the input vector u, and the number of carried
inertial axes.  The C code makes no modelling choices: it reads these arrays.

Names and shapes (n_s strips, n_r rigid surfaces, n_f fuselage elements, N inflow states):

=========================  =============  ==================================================
name                       shape / type   meaning
=========================  =============  ==================================================
aero.present               int            1 (0: the System has no aerodynamics)
aero.n_elements            int            elements E of the mesh
aero.n_nodes               int            nodes of the mesh (rows of V, W, D in node_loads)
aero.n_dir                 int            inertial axes carried (wind needs 3)
aero.n_inflow              int            N (0: quasi-steady, no inflow, no apparent mass)
aero.n_u, aero.n_controls  int            length of u, number of controls
aero.u_density             int            index of the density in u
aero.u_wind                int            first of the 3 uniform inertial wind components
aero.u_controls            int            first control deflection
aero.n_stations            int            stations with a wind input (0: none)
aero.u_station_wind        int            first station wind component (3 per station)
aero.station_strips/fus/rigid  int        first station index of each kind
aero.strip_elems           (n_s,) int     element of each strip
aero.strip.R               (n_s, 3, 3)    columns a1 a2 a3 in the element mid frame
aero.strip.{b, Cl0, Cla, Cd0, Cm0, Cma, Cld, Cmd, Cdd2, gain}  (n_s,)
aero.strip.r_mc, r_ac      (n_s, 3)       reference point -> mid-chord / aero. centre, m
aero.strip.ctrl            (n_s,) int     control index (-1 none)
aero.strip.itab            (n_s,) int     airfoil table of each strip (-1 the linear model)
aero.strip.tab_off         (n_t + 1,) int first point of each table (n_t tables)
aero.strip.tab_periodic    (n_t,) int     1: the table spans -pi..pi and wraps
aero.strip.tab_alpha       (n_p,)         the tables' angles, rad
aero.strip.tab_y, tab_m    (n_p, 3)       Cl, Cd, Cm and their Hermite node slopes (1/rad)
aero.rigid.*               as strip.*     host frame: the node frame
aero.rigid_nodes           (n_r,) int     node of each rigid surface
aero.rigid_span            (n_r,)         m
aero.fus_elems             (n_f,) int
aero.fus_radius, fus_dradius, fus_cdf, fus_cdp  (n_f,)
aero.inflow_A              (N, N)         Peters A (for the rate matrix)
aero.inflow_b, inflow_c    (N,)           lambda_0 = b . lambda / 2; forcing vector c
aero.n_gust                int            gust-lag states per strip (0: the gust acts at once)
aero.gust_A, gust_beta     (n_gust,)      Kuessner approximation psi(s) = 1 - sum A exp(-beta s)
                                          (:mod:`flexbeam.aero.gust`; the strips' normals are
                                          the columns a3 of aero.strip.R)
aero.n_stall               int            dynamic-stall states per strip with the model (2:
                                          alpha_F, f; 0: none, and no further stall arrays)
aero.stall_strips          (n_b,) int     the strips with the model (the layout's order)
aero.stall_Tp, stall_Tf    (n_b,)         their time constants T_p, T_f (semichords)
aero.stall_alpha0          (n_b,)         their zero-lift angles, rad
aero.stall_K1, stall_K2    (n_b,)         their moment coefficients K1, K2 (stall.moment_coefficients)
aero.strip.tab_sep         (n_t,) int     1: table k has separation data
aero.strip.sep_y, sep_m    (n_p, 3)       f_st, Cl_fs, 0 at the tables' angles and their
                                          Hermite node slopes (:func:`flexbeam.aero.stall.
                                          separation_table`; zeros for tables without)
=========================  =============  ==================================================
"""
from __future__ import annotations

import numpy as np

_COEFS = ("b", "Cl0", "Cla", "Cd0", "Cm0", "Cma", "Cld", "Cmd", "Cdd2", "gain")


def _params(prefix: str, P) -> dict[str, np.ndarray]:
    out = {f"{prefix}.R": np.asarray(P.R, float).reshape(-1, 3, 3),
           f"{prefix}.r_mc": np.asarray(P.r_mc, float).reshape(-1, 3),
           f"{prefix}.r_ac": np.asarray(P.r_ac, float).reshape(-1, 3),
           f"{prefix}.ctrl": np.asarray(P.ctrl, np.int32)}
    for k in _COEFS:
        out[f"{prefix}.{k}"] = np.asarray(getattr(P, k), float)
    out.update(_tables(prefix, P))
    return out


def _tables(prefix: str, P) -> dict[str, np.ndarray]:
    """The airfoil tables of strips P (flexbeam.aero.airfoils.AirfoilTable): per strip its table
    (-1: the linear model), the tables' points, values and Hermite node slopes."""
    tabs = tuple(P.tables) if P.itab is not None else ()
    itab = np.asarray(P.itab, np.int32) if P.itab is not None else np.full(P.n, -1, np.int32)
    off = np.cumsum([0] + [len(t.alpha) for t in tabs]).astype(np.int32)
    cat = lambda parts, shape: np.concatenate(parts) if parts else np.zeros(shape)  # noqa: E731
    return {f"{prefix}.itab": itab, f"{prefix}.tab_off": off,
            f"{prefix}.tab_periodic": np.array([int(t.periodic) for t in tabs], np.int32),
            f"{prefix}.tab_alpha": cat([t.alpha for t in tabs], (0,)),
            f"{prefix}.tab_y": cat([np.stack([t.Cl, t.Cd, t.Cm], axis=1) for t in tabs], (0, 3)),
            f"{prefix}.tab_m": cat([np.asarray(t._slopes).T for t in tabs], (0, 3))}


def uses_dynamic_stall(system) -> bool:
    """True if some strip of ``system`` carries dynamic-stall states (:mod:`flexbeam.aero.stall`)."""
    return bool(system.layout.n_stall_strips)


def _stall(system) -> dict[str, np.ndarray]:
    """The dynamic-stall arrays (module docstring): its strips, constants and, per strip table,
    the separation data at the table's own angles (interpolated by the same C1 cubics)."""
    L, ac = system.layout, system.aero
    if not L.n_stall_strips:
        return {"aero.n_stall": np.int32(0)}
    P = ac.am.strips
    bl = ac.stall_strips
    n_pts = sum(len(t.alpha) for t in P.tables)
    ys, ms, has = [], [], []
    for t, sep in zip(P.tables, P.sep_tables):
        if sep is None:
            ys.append(np.zeros((len(t.alpha), 3)))
            ms.append(np.zeros((len(t.alpha), 3)))
            has.append(0)
            continue
        if not (np.array_equal(sep.alpha, t.alpha) and sep.periodic == t.periodic):
            raise ValueError("a separation table does not share its airfoil table's angles")
        ys.append(np.stack([sep.Cl, sep.Cd, sep.Cm], axis=1))
        ms.append(np.asarray(sep._slopes).T)
        has.append(1)
    return {"aero.n_stall": np.int32(L.n_stall), "aero.stall_strips": np.asarray(bl, np.int32),
            "aero.stall_Tp": np.asarray(P.Tp, float)[bl], "aero.stall_Tf": np.asarray(P.Tf, float)[bl],
            "aero.stall_alpha0": np.asarray(P.alpha0, float)[bl],
            "aero.stall_K1": np.zeros(len(bl)) if P.K1 is None else np.asarray(P.K1, float)[bl],
            "aero.stall_K2": np.zeros(len(bl)) if P.K2 is None else np.asarray(P.K2, float)[bl],
            "aero.strip.tab_sep": np.array(has, np.int32),
            "aero.strip.sep_y": np.concatenate(ys).reshape(n_pts, 3),
            "aero.strip.sep_m": np.concatenate(ms).reshape(n_pts, 3)}


def aero_arrays(system) -> dict[str, np.ndarray]:
    """The "aero.*" arrays of ``system`` (see the module docstring).

    Parameters
    ----------
    system : flexbeam.System

    Returns
    -------
    dict of str -> ndarray
        ``{"aero.present": 0}`` for a system without aerodynamics.
    """
    ac = system.aero
    if ac is None:
        return {"aero.present": np.int32(0)}
    L, am = system.layout, ac.am
    off = ac.station_offsets()
    i32 = np.int32
    out: dict[str, np.ndarray] = {
        "aero.present": i32(1),
        "aero.n_elements": i32(ac.ne),
        "aero.n_nodes": i32(system.mesh.n_nodes),
        "aero.n_dir": i32(L.n_dir),
        "aero.n_inflow": i32(0 if ac.inflow is None else ac.inflow.n_states),
        "aero.n_u": i32(L.n_u),
        "aero.n_controls": i32(L.n_controls),
        "aero.u_density": i32(L.u_density),
        "aero.u_wind": i32(L.u_wind.start),
        "aero.u_controls": i32(L.u_controls.start),
        "aero.n_stations": i32(L.n_stations),
        "aero.u_station_wind": i32(L.u_station_wind.start),
        "aero.station_strips": i32(off["strips"]),
        "aero.station_fus": i32(off["fuselage"]),
        "aero.station_rigid": i32(off["rigid"]),
        "aero.strip_elems": np.asarray(am.strip_elems, i32),
        "aero.rigid_nodes": np.asarray(am.rigid_nodes, i32),
        "aero.rigid_span": np.asarray(am.rigid_span, float),
        "aero.fus_elems": np.asarray(am.fus_elems, i32),
        "aero.fus_radius": np.asarray(am.fus_radius, float),
        "aero.fus_dradius": np.asarray(am.fus_dradius, float),
        "aero.fus_cdf": np.asarray(am.fus_cdf, float),
        "aero.fus_cdp": np.asarray(am.fus_cdp, float),
    }
    out.update(_params("aero.strip", am.strips))
    out.update(_params("aero.rigid", am.rigid))
    inf = ac.inflow
    out["aero.inflow_A"] = np.zeros((0, 0)) if inf is None else np.array(inf.A, float)
    out["aero.inflow_b"] = np.zeros(0) if inf is None else np.array(inf.b, float)
    out["aero.inflow_c"] = np.zeros(0) if inf is None else np.array(inf.c, float)
    gl = ac.gust
    out["aero.n_gust"] = i32(0 if gl is None else gl.n_states)
    out["aero.gust_A"] = np.zeros(0) if gl is None else np.array(gl.A, float)
    out["aero.gust_beta"] = np.zeros(0) if gl is None else np.array(gl.beta, float)
    out.update(_stall(system))
    return out
