"""Coupling of the aerodynamic models to the intrinsic unknowns.

Frames: element loads are in the element (mid-length) frame, per unit length; rigid-surface
loads are in the node frame.  The wind (an inertial vector in u) reaches a local frame
through the carried inertial axes: w_B = sum_k w_k d_k, so it is available only when the
three axes are carried (clamped structures with aerodynamics, or models with dead loads).

Gusts: the per-station wind is the gust.  With the Kuessner model (``gust`` given), its
component along a strip's normal a3 (the gust normalwash w_g) reaches the strip's loads only
through the gust-lag states g (:mod:`flexbeam.aero.gust`): the strip sees the effective wind

    w_eff = w_uniform + w_station - w_g a3 + (direct w_g + sum_i A_i g_i) a3      (host frame)

and its motion (with the uniform wind, e.g. a wind tunnel's flow) keeps Peters' inflow.

Lifting line (``induced_flow = "lifting-line"``, :mod:`flexbeam.aero.lifting_line`): the
functions take ``ll = (w, nu)``, the strips' induced velocity at the quarter chord (n, 3, host
frame) and its three-quarter-chord excess (n,); ``w`` joins the strips' effective wind (so
their loads, Peters inflow, the gust lag, stall and the angles see it) and ``nu`` their angle of
attack; derivatives on them are returned as ``dll`` (..., 4): [d/dw (3), d/dnu].

Everything returns values and analytic derivatives; :class:`flexbeam.system.system.ReferenceSystem` places
them in its residual and sparse Jacobians.
"""
from __future__ import annotations

import numpy as np

from ..aero.fuselage import fuselage_loads
from ..aero.stall import stall_equations
from ..aero.strip import (StripParams, apparent_mass, effective_flow, local_to_host, rate_rows, strip_alpha,
                          strip_circulation, strip_loads, strip_velocity)
from .kernels import strip_loads_fast
from .setup import AeroSetup


class AeroCoupling(AeroSetup):
    """Aerodynamic terms of the reference system for one mesh (set-up: :class:`AeroSetup`'s
    parameters and attributes)."""

    def _stall_full(self, s):
        """The dynamic-stall states ``s`` (n_stall_strips, 2) spread to every strip (n_strips, 2),
        zero rows on the strips without the model (their loads do not read them)."""
        if s is None:
            return None
        full = np.zeros((self.am.strips.n, s.shape[1]), dtype=s.dtype)
        full[self.stall_strips] = s
        return full

    # ----------------------------------------------------------------- helpers
    def station_wind(self, u, kind: str, n: int) -> np.ndarray:
        """Inertial wind at ``n`` stations of ``kind``: uniform plus per station, (n, 3)."""
        L = self.L
        w = np.broadcast_to(u[L.u_wind], (n, 3))
        if L.n_stations:
            start = self.station_offsets()[kind]
            w = w + u[L.u_station_wind].reshape(-1, 3)[start:start + n]
        return w

    def _wind(self, D, u, kind: str):
        """Wind in the local frames of the rows of D (m, n_dir, 3), and its inertial components
        per row (m, 3) (the weights of d(wind)/d(d_k))."""
        w = self.station_wind(u, kind, len(D))
        if self.L.n_dir == 3:
            return np.einsum("mk,mkj->mj", w, D), w
        if np.any(w != 0):
            raise ValueError("a wind input needs the three inertial axes, which this model does not "
                             "carry (build the System with inertial_axes=True)")
        return np.zeros(D.shape[:1] + (3,), dtype=np.result_type(D, w)), w

    def strip_wind(self, D, u, g=None, wll=None) -> dict:
        """Effective wind of the strips in their host frames and its derivatives.

        ``D`` (n, n_dir, 3) are the strips' direction vectors, ``g`` (n, n_gust) the gust-lag
        states, ``wll`` (n, 3) the lifting line's induced velocity (host frame; it adds to the
        wind, d wind / d wll = I).  Returns a dict: ``wind`` (n, 3); ``dD`` (n, n_dir, 3, 3),
        d wind / d d_k; ``dU`` and ``dS`` (n, 3, 3), d wind / d(uniform wind) and d wind /
        d(station wind), both inertial; ``dg`` (n, 3, n_gust); the gust normalwash ``wg`` (n,)
        with ``wg_dD`` (n, n_dir, 3) and ``wg_dS`` (n, 3).
        """
        out = self._strip_wind(D, u, g)
        if wll is not None:
            out["wind"] = out["wind"] + wll
        return out

    def _strip_wind(self, D, u, g):
        L, P = self.L, self.am.strips
        n, nd = len(D), L.n_dir
        ng = 0 if self.gust is None else self.gust.n_states
        dtype = np.result_type(D, u, float if g is None else g)
        Wu = np.broadcast_to(u[L.u_wind], (n, 3)).astype(dtype)
        Ws = (u[L.u_station_wind].reshape(-1, 3)[0:n].astype(dtype) if L.n_stations
              else np.zeros((n, 3), dtype=dtype))
        out = {"dD": np.zeros((n, nd, 3, 3), dtype=dtype), "dU": np.zeros((n, 3, 3), dtype=dtype),
               "dS": np.zeros((n, 3, 3), dtype=dtype), "dg": np.zeros((n, 3, ng), dtype=dtype),
               "wg": np.zeros(n, dtype=dtype), "wg_dD": np.zeros((n, nd, 3), dtype=dtype),
               "wg_dS": np.zeros((n, 3), dtype=dtype)}
        if nd != 3:
            if np.any(Wu != 0) or np.any(Ws != 0):
                raise ValueError("a wind input needs the three inertial axes, which this model does not "
                                 "carry (build the System with inertial_axes=True)")
            out["wind"] = np.zeros((n, 3), dtype=dtype)
            return out
        Dt = np.swapaxes(D, 1, 2)  # columns d_k: host <- inertial
        eye = np.eye(3)
        out["dU"] = Dt.astype(dtype)
        wind = np.einsum("nk,nkj->nj", Wu + Ws, D)
        if self.gust is None:
            out["dS"] = Dt.astype(dtype)
            out["dD"] = (Wu + Ws)[:, :, None, None] * eye
            out["wind"] = wind
            return out
        a3 = P.R[:, :, 2]
        wg = np.einsum("nj,nj->n", a3, np.einsum("nk,nkj->nj", Ws, D))
        A = np.asarray(self.gust.A, float)
        weff = self.gust.direct * wg + (g @ A if ng else 0.0)
        out["wind"] = wind + (weff - wg)[:, None] * a3
        Pm = eye - (1.0 - self.gust.direct) * np.einsum("ni,nj->nij", a3, a3)
        out["dS"] = Pm @ Dt
        out["dD"] = Wu[:, :, None, None] * eye + Ws[:, :, None, None] * Pm[:, None]
        out["dg"] = a3[:, :, None] * A[None, None, :]
        out["wg"] = wg
        out["wg_dD"] = Ws[:, :, None] * a3[:, None, :]
        out["wg_dS"] = np.einsum("nkj,nj->nk", D, a3)
        return out

    def _delta(self, P: StripParams, u):
        ctrl = u[self.L.u_controls]
        if len(ctrl) == 0:
            return np.zeros(P.n)
        return np.where(P.ctrl >= 0, P.gain * ctrl[np.maximum(P.ctrl, 0)], 0.0)

    def _lam0(self, lam):
        if self.inflow is None:
            return np.zeros(self.am.strips.n)
        return 0.5 * lam @ self.inflow.b

    # ----------------------------------------------------------------- element loads
    def element_loads(self, z, u, lam, with_jacobian=False, g=None, s=None, ll=None):
        """Distributed aerodynamic loads on every element (E, 6), per unit length.

        ``g``: the gust-lag states (n_strips, n_gust), with the Kuessner model; ``s``: the
        dynamic-stall states (n_stall_strips, 2) of the strips ``stall_strips`` (d/ds of their
        loads as ``dstall`` (n_stall_strips, 6, 2)).
        With ``with_jacobian``: also d/dz (E, 6, nz), d/d(inflow states) for strips
        (n_strips, 6, N), d/d(gust states) ``dgust`` (n_strips, 6, n_gust; Kuessner model only), and d/du as a dict
        of (E, 6[, k]) arrays for density, wind, controls (``strip_dwind``: the strips' own
        station winds); with ``ll`` (module docstring) ``dll`` (n_strips, 6, 4).
        """
        L, am = self.L, self.am
        nz = z.shape[1]
        nd = L.n_dir
        rho = u[L.u_density]
        ext = np.zeros((self.ne, 6), dtype=np.result_type(z, u, lam, *(() if ll is None else ll)))
        jac = None
        s = self._stall_full(s)
        if with_jacobian:
            jac = {"dz": np.zeros((self.ne, 6, nz), dtype=ext.dtype),
                   "dlam": np.zeros((am.strips.n, 6, L.n_inflow), dtype=ext.dtype),
                   "drho": np.zeros((self.ne, 6), dtype=ext.dtype),
                   "dwind": np.zeros((self.ne, 6, 3), dtype=ext.dtype),
                   "dctrl": np.zeros((self.ne, 6, L.n_controls), dtype=ext.dtype)}
        D = z[:, 12:].reshape(self.ne, nd, 3)
        if am.strips.n:
            e = am.strip_elems
            P = am.strips
            sw = self.strip_wind(D[e], u, g, None if ll is None else ll[0])
            wind = sw["wind"]
            delta = self._delta(P, u)
            nu = None if ll is None else ll[1]
            if not with_jacobian and not P.has_tables and ll is None:
                ext[e] += strip_loads_fast(P, z[e, 6:9], z[e, 9:12], wind, rho, delta, self._lam0(lam))
            elif not with_jacobian:
                ext[e] += strip_loads(P, z[e, 6:9], z[e, 9:12], wind, rho, delta, self._lam0(lam), stall=s, nu=nu)
            else:
                out = strip_loads(P, z[e, 6:9], z[e, 9:12], wind, rho, delta, self._lam0(lam), True, stall=s, nu=nu)
                loads, d = out
                ext[e] += loads
                if ll is not None:
                    jac["dll"] = np.concatenate([d["dwind"], d["dnu"][:, :, None]], axis=2)
                if P.bl is not None:  # (dynamic stall: loads on the separation states)
                    jac["dstall"] = d["dstall"][self.stall_strips]
                jac["dz"][e, :, 6:12] += d["dY"]
                for k in range(nd if nd == 3 else 0):
                    jac["dz"][e, :, 12 + 3 * k:15 + 3 * k] += d["dwind"] @ sw["dD"][:, k]
                if self.inflow is not None:
                    jac["dlam"] = d["dlam0"][:, :, None] * (0.5 * self.inflow.b)[None, None, :]
                if self.gust is not None:
                    jac["dgust"] = d["dwind"] @ sw["dg"]
                jac["drho"][e] += d["drho"]
                if nd == 3:
                    jac["dwind"][e] += d["dwind"] @ sw["dU"]
                    jac["strip_dwind"] = d["dwind"] @ sw["dS"]
                has = P.ctrl >= 0
                jac["dctrl"][e[has], :, P.ctrl[has]] += d["ddelta"][has] * P.gain[has, None]
        if len(am.fus_elems):
            e = am.fus_elems
            wind, wk = self._wind(D[e], u, "fuselage")
            out = fuselage_loads(z[e, 6:9] - wind, rho, am.fus_radius, am.fus_dradius, am.fus_cdf,
                                 am.fus_cdp, with_jacobian)
            if not with_jacobian:
                ext[e] += out
            else:
                loads, dv, unit = out
                ext[e] += loads
                jac["dz"][e, :, 6:9] += dv
                for k in range(nd if nd == 3 else 0):
                    jac["dz"][e, :, 12 + 3 * k:15 + 3 * k] -= wk[:, k, None, None] * dv
                jac["drho"][e] += unit
                if nd == 3:
                    jac["dwind"][e] -= np.einsum("nij,nkj->nik", dv, D[e])
                    jac["fus_dwind"] = -np.einsum("nij,nkj->nik", dv, D[e])
        return (ext, jac) if with_jacobian else ext

    def element_rate(self, u):
        """Apparent-mass loads of strip elements per unit rate of their averages
        [V, Omega, d_k]: (n_strips, 6, 6 + 3 n_dir), element frame (zero without inflow)."""
        L = self.L
        if self.inflow is None or not self.am.strips.n:
            return np.zeros((self.am.strips.n, 6, 6 + 3 * L.n_dir))
        v3, w1 = rate_rows(self.am.strips, self._rate_wind(u), L.n_dir)
        return u[L.u_density] * apparent_mass(self.am.strips, v3, w1)

    def _rate_wind(self, u):
        """The wind whose turning in the strip frames enters the normalwash rate (apparent mass,
        Peters' forcing): all of it, or with the Kuessner model the uniform wind only (the
        gust's normalwash acts through the gust-lag states)."""
        n = self.am.strips.n
        if self.gust is not None:
            return np.broadcast_to(u[self.L.u_wind], (n, 3))
        return self.station_wind(u, "strips", n)

    def _strip_flow(self, z, u, g, ll=None):
        """The strips' effective wind (:meth:`strip_wind`) and their velocity and angular velocity
        relative to it in the a frame (:func:`flexbeam.aero.strip.strip_velocity`), from the strip
        elements' unknowns ``z``."""
        e = self.am.strip_elems
        D = z[e, 12:].reshape(len(e), self.L.n_dir, 3)
        sw = self.strip_wind(D, u, g, None if ll is None else ll[0])
        v, om = strip_velocity(self.am.strips, z[e, 6:9], z[e, 9:12], sw["wind"])
        return sw, v, om

    # ----------------------------------------------------------------- inflow equations
    def _strip_airspeed(self, z, u, g, with_jacobian, ll=None):
        """V_T of every strip with the effective wind, and (with_jacobian) its derivatives:
        dY (n, 6) on host [V; Omega], dD (n, n_dir, 3), dU, dS (n, 3), dg (n, n_gust), dll (n, 4)."""
        P = self.am.strips
        sw, v, _ = self._strip_flow(z, u, g, ll)
        VT = np.sqrt(v[:, 1] ** 2 + v[:, 2] ** 2)
        if not with_jacobian:
            return VT, sw, None
        Kv, _ = P.kin_rows()
        dVT_dv = np.zeros_like(v)
        VTs = np.where(VT != 0, VT, 1.0)
        dVT_dv[:, 1], dVT_dv[:, 2] = v[:, 1] / VTs, v[:, 2] / VTs
        Rt = np.swapaxes(P.R, 1, 2)
        dVT_dwind = -np.einsum("ni,nij->nj", dVT_dv, Rt)  # (n, 3) host wind
        d = {"dY": np.einsum("ni,nij->nj", dVT_dv, Kv),
             "dD": np.einsum("nj,nkji->nki", dVT_dwind, sw["dD"]),
             "dU": np.einsum("nj,nji->ni", dVT_dwind, sw["dU"]),
             "dS": np.einsum("nj,nji->ni", dVT_dwind, sw["dS"]),
             "dg": np.einsum("nj,nji->ni", dVT_dwind, sw["dg"]),
             "dll": np.concatenate([dVT_dwind, np.zeros((len(VT), 1))], axis=1)}
        return VT, sw, d

    def _rate_dz(self, coef, dVT, nz):
        """coef (n, m) times the derivatives of V_T, laid out on z columns: (n, m, nz)."""
        nd = self.L.n_dir
        out = np.zeros(coef.shape + (nz,), dtype=np.result_type(coef, dVT["dY"]))
        out[:, :, 6:12] = coef[:, :, None] * dVT["dY"][:, None, :]
        for k in range(nd):
            out[:, :, 12 + 3 * k:15 + 3 * k] = coef[:, :, None] * dVT["dD"][:, None, k, :]
        return out

    def inflow_f(self, z, u, lam, with_jacobian=False, g=None, ll=None):
        """Non-rate part (V_T / b) lambda of the inflow equations (n_strips, N).

        With ``with_jacobian``: d/dz (n_strips, N, nz), d/dlam (n_strips, N, N), d/dwind
        (n_strips, N, 3) and, with the Kuessner model, d/d(own station wind) ``dstation``
        (n_strips, N, 3; otherwise equal to d/dwind) and d/d(gust states) ``dgust``
        (n_strips, N, n_gust); with ``ll``, ``dll`` (n_strips, N, 4).
        """
        P = self.am.strips
        VT, _, dVT = self._strip_airspeed(z, u, g, with_jacobian, ll)
        r = (VT / P.b)[:, None] * lam
        if not with_jacobian:
            return r
        c = lam / P.b[:, None]  # (n, N)
        dlam = (VT / P.b)[:, None, None] * np.eye(self.L.n_inflow)
        out = {"dz": self._rate_dz(c, dVT, z.shape[1]), "dlam": dlam,
               "dwind": c[:, :, None] * dVT["dU"][:, None, :]}
        if self.gust is not None:  # (without it the own station wind acts as the uniform wind)
            out["dstation"] = c[:, :, None] * dVT["dS"][:, None, :]
            out["dgust"] = c[:, :, None] * dVT["dg"][:, None, :]
        if ll is not None:
            out["dll"] = c[:, :, None] * dVT["dll"][:, None, :]
        return r, out

    def gust_f(self, z, u, g, with_jacobian=False, ll=None):
        """Non-rate part beta_i (V_T / b) (g_i - w_g) of the gust-lag equations (n_strips, n_gust)
        (their rate part is g').

        With ``with_jacobian``: d/dz (n_strips, n_gust, nz), d/dg (n_strips, n_gust, n_gust),
        d/dwind and d/d(own station wind) ``dstation`` (n_strips, n_gust, 3); with ``ll``, ``dll``
        (n_strips, n_gust, 4).
        """
        P = self.am.strips
        beta = np.asarray(self.gust.beta, float)
        VT, sw, dVT = self._strip_airspeed(z, u, g, with_jacobian, ll)
        rate = beta[None, :] * (VT / P.b)[:, None]  # (n, n_gust)
        dev = g - sw["wg"][:, None]
        r = rate * dev
        if not with_jacobian:
            return r
        c = beta[None, :] * dev / P.b[:, None]
        dz = self._rate_dz(c, dVT, z.shape[1])
        for k in range(self.L.n_dir):
            dz[:, :, 12 + 3 * k:15 + 3 * k] -= rate[:, :, None] * sw["wg_dD"][:, None, k, :]
        dg = c[:, :, None] * dVT["dg"][:, None, :] + rate[:, :, None] * np.eye(len(beta))
        out = {"dz": dz, "dg": dg, "dwind": c[:, :, None] * dVT["dU"][:, None, :],
               "dstation": c[:, :, None] * dVT["dS"][:, None, :] - rate[:, :, None] * sw["wg_dS"][:, None, :]}
        if ll is not None:
            out["dll"] = c[:, :, None] * dVT["dll"][:, None, :]
        return r, out

    def stall_f(self, z, u, lam, g, s, with_jacobian=False, ll=None):
        """Non-rate part of the dynamic-stall equations of the strips ``stall_strips``
        (n_stall_strips, 2) (their rate part is s'; :mod:`flexbeam.aero.stall`); ``s`` are
        their states (n_stall_strips, 2).

        With ``with_jacobian`` (rows: the strips with the model, columns: the strip's own
        unknowns): d/dz (n_stall_strips, 2, nz), d/dlam (., 2, N), d/dg ``dgust``
        (., 2, n_gust), d/ds (., 2, 2), d/dwind and d/d(own station wind) ``dstation`` (., 2, 3);
        with ``ll``, ``dll`` (., 2, 4).
        """
        P, nd = self.am.strips, self.L.n_dir
        sw, v, om = self._strip_flow(z, u, g, ll)
        lam0 = self._lam0(lam) + 0 * v[:, 2]
        ef = effective_flow(P, np.arange(P.n), v[:, 1], v[:, 2], om[:, 0], lam0, None if ll is None else ll[1])
        r, dloc, ds = stall_equations(P, ef, self._stall_full(s))
        bl = self.stall_strips
        if not with_jacobian:
            return r[bl]
        d = local_to_host(P, dloc)
        dz = np.zeros((P.n, 2, z.shape[1]), dtype=np.result_type(d["dY"], ds))
        dz[:, :, 6:12] = d["dY"]
        for k in range(nd if nd == 3 else 0):
            dz[:, :, 12 + 3 * k:15 + 3 * k] = d["dwind"] @ sw["dD"][:, k]
        dlam = d["dlam0"][:, :, None] * (0.5 * self.inflow.b)[None, None, :]
        out = {"dz": dz, "dlam": dlam, "ds": ds, "dgust": d["dwind"] @ sw["dg"],
               "dwind": np.zeros((P.n, 2, 3), dtype=dz.dtype), "dstation": np.zeros((P.n, 2, 3), dtype=dz.dtype)}
        if nd == 3:
            out["dwind"] = d["dwind"] @ sw["dU"]
            out["dstation"] = d["dwind"] @ sw["dS"]
        if ll is not None:
            out["dll"] = np.concatenate([d["dwind"], d["dnu"][:, :, None]], axis=2)
        return r[bl], {k: v[bl] for k, v in out.items()}

    def inflow_rate_rows(self, u):
        """Rate part -c (-v3' + (b/2) omega1') of the inflow equations on the strip element's
        averaged rates [V, Omega, d_k]: (n, N, 6 + 3 n_dir)."""
        v3, w1 = rate_rows(self.am.strips, self._rate_wind(u), self.L.n_dir)
        w = -v3 + (self.am.strips.b / 2)[:, None] * w1
        return -self.inflow.c[None, :, None] * w[:, None, :]

    def circulation_f(self, z, u, lam, g, s, ll, with_jacobian=False):
        """Residual Gamma - Gamma_KJ of the lifting line's circulation equations (n_strips,), with
        ``ll = (Gamma, w, nu)`` (:mod:`flexbeam.aero.lifting_line`; Gamma_KJ:
        :func:`flexbeam.aero.strip.strip_circulation`).

        With ``with_jacobian``: d/dz (n, nz), d/dlam (n, N), d/dg ``dgust`` (n, n_gust),
        d/ds ``dstall`` (n, 2; zero on strips without dynamic stall), d/d[Gamma, w, nu]
        ``dll`` (n, 5), d/dwind and d/d(own station wind) ``dstation`` (n, 3), d/dcontrols
        ``dctrl`` (n, n_controls).
        """
        L, P, nd = self.L, self.am.strips, self.L.n_dir
        gam, w, nu = ll
        e = self.am.strip_elems
        D = z[e, 12:].reshape(len(e), nd, 3)
        sw = self.strip_wind(D, u, g, w)
        delta = self._delta(P, u)
        out = strip_circulation(P, z[e, 6:9], z[e, 9:12], sw["wind"], delta, self._lam0(lam), with_jacobian,
                                self._stall_full(s), nu)
        if not with_jacobian:
            return gam - out
        c, d = out
        n = P.n
        dz = np.zeros((n, z.shape[1]), dtype=np.result_type(d["dY"], float))
        dz[:, 6:12] = -d["dY"]
        for k in range(nd if nd == 3 else 0):
            dz[:, 12 + 3 * k:15 + 3 * k] = -np.einsum("nj,nji->ni", d["dwind"], sw["dD"][:, k])
        dll = np.zeros((n, 5), dtype=dz.dtype)
        dll[:, 0] = 1.0
        dll[:, 1:4] = -d["dwind"]
        dll[:, 4] = -d["dnu"]
        res = {"dz": dz, "dll": dll, "dstall": -d["dstall"],
               "dlam": (-d["dlam0"])[:, None] * (0.5 * self.inflow.b)[None, :] if self.inflow is not None
               else np.zeros((n, 0)),
               "dgust": -np.einsum("nj,nji->ni", d["dwind"], sw["dg"]),
               "dwind": np.zeros((n, 3), dtype=dz.dtype), "dstation": np.zeros((n, 3), dtype=dz.dtype),
               "dctrl": np.zeros((n, L.n_controls), dtype=dz.dtype)}
        if nd == 3:
            res["dwind"] = -np.einsum("nj,nji->ni", d["dwind"], sw["dU"])
            res["dstation"] = -np.einsum("nj,nji->ni", d["dwind"], sw["dS"])
        has = np.nonzero(P.ctrl >= 0)[0]
        res["dctrl"][has, P.ctrl[has]] = -d["ddelta"][has] * P.gain[has]
        return gam - c, res

    # ----------------------------------------------------------------- angles of attack
    def strip_angles(self, z, u, lam, g=None, ll=None) -> np.ndarray:
        """Angle of attack of every strip (n_strips,), rad, as its loads see it
        (:func:`flexbeam.aero.strip.strip_alpha`: effective wind, inflow, pitch rate, the
        lifting line's induced flow)."""
        P = self.am.strips
        if not P.n:
            return np.zeros(0)
        _, v, om = self._strip_flow(z, u, g, ll)
        return strip_alpha(P, v, om, self._lam0(lam), None if ll is None else ll[1])

    def rigid_angles(self, V, W, D, u) -> np.ndarray:
        """Angle of attack of every rigid surface (n_rigid,), rad (quasi-steady, no inflow)."""
        P = self.am.rigid
        if not P.n:
            return np.zeros(0)
        nodes = self.am.rigid_nodes
        wind, _ = self._wind(D[nodes], u, "rigid")
        v, om = strip_velocity(P, V[nodes], W[nodes], wind)
        return strip_alpha(P, v, om, np.zeros(P.n))

    # ----------------------------------------------------------------- rigid surfaces
    def node_loads(self, V, W, D, u, with_jacobian=False):
        """Rigid-surface loads at their nodes, node frame: (n_rigid, 6) times span.

        With ``with_jacobian``: d/d[V; Omega] (n, 6, 6), d/dD (n, 6, n_dir, 3), d/drho (n, 6),
        d/dwind (n, 6, 3), d/dcontrols (n, 6, n_controls).
        """
        L, am = self.L, self.am
        P, nodes, span = am.rigid, am.rigid_nodes, am.rigid_span[:, None]
        rho = u[L.u_density]
        wind, wk = self._wind(D[nodes], u, "rigid")
        out = strip_loads(P, V[nodes], W[nodes], wind, rho, self._delta(P, u), np.zeros(P.n), with_jacobian)
        if not with_jacobian:
            return span * out
        loads, d = out
        nd = L.n_dir
        dD = np.zeros((P.n, 6, nd, 3), dtype=loads.dtype)
        dwind = np.zeros((P.n, 6, 3), dtype=loads.dtype)
        if nd == 3:
            dD = wk[:, None, :, None] * d["dwind"][:, :, None, :]
            dwind = np.einsum("nij,nkj->nik", d["dwind"], D[nodes])
        dctrl = np.zeros((P.n, 6, L.n_controls), dtype=loads.dtype)
        has = np.nonzero(P.ctrl >= 0)[0]
        dctrl[has, :, P.ctrl[has]] = d["ddelta"][has] * P.gain[has, None]
        s3 = span[:, :, None]
        return span * loads, {"dY": s3 * d["dY"], "dD": s3[..., None] * dD, "drho": span * d["drho"],
                              "dwind": s3 * dwind, "dctrl": s3 * dctrl}
