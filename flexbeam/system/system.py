"""The assembled system R(xdot, x, u) = E(u) xdot + f(x, u) = 0 and its sparse Jacobians.

One residual serves every analysis: static equilibrium and trim solve R(0, x, u) = 0, modal
and stability analysis use the pencil (dR/dx, dR/dxdot), time marching wraps R in an implicit
scheme.  The sparsity pattern is fixed when the system is built; Jacobian values are computed
by vectorised element, node and aerodynamic kernels and scattered into it without Python loops
over elements.  E depends on u only through the air density (apparent mass):
E(u) = E_0 + rho E_rho.

See :mod:`flexbeam.structure.state` for the layout of x, R and u, :mod:`flexbeam.structure.beam` for the
element equations, :mod:`flexbeam.structure.junctions` for the node equations and
:mod:`flexbeam.system.aero_coupling` for the aerodynamic terms.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import scipy.sparse as sp

from ..aero.build import build_aero
from ..aero.data import Aerodynamics
from ..aero.gust import KUESSNER
from ..aero.inflow import peters_matrices
from ..aero.lifting_line import LiftingLine
from ..aero.stall import N_STATES as STALL_STATES
from ..model.aircraft import Aircraft, Boundary
from ..structure.beam import element_phi, element_rate_matrix
from ..structure.geometry import Mesh, build_mesh
from ..structure.gravity import Directions, directions_for
from ..structure.junctions import node_inertial_terms
from ..structure.rotations import cross, skew
from ..structure.state import Layout
from .aero_coupling import AeroCoupling
from .kernels import element_phi_fast, node_balance_fast


class _Pattern:
    """A fixed COO pattern; ``assemble(values)`` gives a CSC matrix in O(nnz)."""

    def __init__(self, rows: np.ndarray, cols: np.ndarray, shape: tuple[int, int]):
        order = np.lexsort((rows, cols))
        self.order = order
        self.indices = rows[order].astype(np.int32)
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(cols, minlength=shape[1]))]).astype(np.int32)
        self.shape = shape

    def assemble(self, values: np.ndarray) -> sp.csc_matrix:
        return sp.csc_matrix((values[self.order], self.indices, self.indptr), shape=self.shape)


def _block(rows: np.ndarray, cols: np.ndarray):
    """COO rows and cols of dense blocks: rows (B, r), cols (B, c) -> flattened (B, r, c)."""
    r = np.repeat(rows[:, :, None], cols.shape[1], axis=2).ravel()
    c = np.repeat(cols[:, None, :], rows.shape[1], axis=1).ravel()
    return r, c


class System:
    """The discretised aircraft as an implicit system.

    Parameters
    ----------
    aircraft : Aircraft
        A model (validated here).
    boundary : Boundary, optional
        Overrides the model's boundary condition (``solve_static`` supports a free
        structure at its reference node this way).
    inertial_axes : bool
        Carry the three inertial axes as direction states even where gravity alone would do,
        so that a wind (an inertial vector) can act on a free aircraft.  Their redundancy adds
        roots at zero to the linearisation (dropped by :func:`flexbeam.stability`).

    Attributes
    ----------
    aircraft, mesh, layout, directions
    boundary : Boundary
        The boundary condition in force.
    root : int
        Global index of the boundary node (clamped or reference node).
    aero : AeroCoupling or None
    """

    def __init__(self, aircraft: Aircraft, boundary: Boundary | None = None, inertial_axes: bool = False):
        aircraft.validate()
        self.aircraft = aircraft
        self.boundary = boundary or aircraft.boundary
        self.clamped = self.boundary.kind == "clamped"
        self.mesh: Mesh = build_mesh(aircraft)
        self.directions: Directions = directions_for(aircraft, self.clamped, inertial_axes)
        m = self.mesh
        am = None if aircraft.aero.empty else build_aero(aircraft, m)
        n_in = aircraft.aero.inflow_states if am is not None and am.strips.n else 0
        # gust-lag (Kuessner) states come with the unsteady (inflow) strip aerodynamics, on models
        # that can carry a wind (the three inertial axes)
        gust = (KUESSNER if n_in and aircraft.aero.gust_model == "kuessner" and self.directions.n_dir == 3
                else None)
        self.layout = Layout(m.n_elements, m.n_nodes, self.directions.n_dir, len(aircraft.loads),
                             n_strips=am.strips.n if n_in else 0, n_inflow=n_in,
                             n_controls=len(aircraft.controls), n_engines=len(aircraft.engines),
                             n_stations=0 if am is None else am.strips.n + len(am.fus_elems) + am.rigid.n,
                             n_gust=0 if gust is None else gust.n_states,
                             n_stall=STALL_STATES if n_in and am.strips.bl is not None else 0,
                             n_stall_strips=int(np.sum(am.strips.bl)) if n_in and am.strips.bl is not None else 0,
                             n_ll=am.strips.n if am is not None and aircraft.aero.lifting_line else 0)
        self.aero = None if am is None else AeroCoupling(self.layout, am, peters_matrices(n_in) if n_in else None,
                                                         m.n_elements, gust)
        self.root = m.node(self.boundary.at)
        self._ll_held, self._ll_cache = False, None
        if self.layout.n_ll:
            self.aero.lifting_line = LiftingLine(self, wall=aircraft.aero.root_wall)
        self._d0 = self.directions.at_nodes(m.node_frame)
        # Free flight with gravity: the unit-length condition |g| = 1 replaces one component of
        # g' + Omega~ g = 0 at the reference node (seed Eqs. 13, 15); we replace the component
        # along which g is largest, so the condition stays well posed for any attitude.
        self.norm_row = None
        if not self.clamped and self.directions.n_dir == 1:
            self.norm_row = int(np.argmax(np.abs(self._d0[self.root, 0])))
        self._massive = np.nonzero(np.abs(self.mesh.node_mass).max(axis=(1, 2)) > 0)[0].astype(np.int64)
        self._setup_loads()
        self._setup_pattern()
        self._E0, self._Erho = self._build_rate_matrices()

    # ------------------------------------------------------------------ set-up
    def _setup_loads(self):
        m, ac = self.mesh, self.aircraft
        self._load_node = np.array([m.node(ld.at) for ld in ac.loads], dtype=int)
        self._load_follower = np.array([ld.follower for ld in ac.loads], dtype=bool)
        # follower: constant rotation file -> node frame (the load's undeformed orientation)
        self._load_rot = np.array([m.node_frame[n].T for n in self._load_node]).reshape(-1, 3, 3)
        self._engine_node = np.array([m.node(e.at) for e in ac.engines], dtype=int)
        self._engine_dir = np.array([m.node_frame[n].T @ (np.asarray(e.direction, float)
                                                          / np.linalg.norm(e.direction))
                                     for n, e in zip(self._engine_node, ac.engines)]).reshape(-1, 3)

    def _setup_pattern(self):
        L, m = self.layout, self.mesh
        ne, nn = L.n_elements, L.n_nodes
        ev, nv, eq_e, eq_n = L.elem_vars(), L.node_vars(), L.elem_eqs(), L.node_eqs()
        a, b = m.elem_nodes[:, 0], m.elem_nodes[:, 1]
        blocks = [
            _block(eq_e, np.concatenate([ev, nv[a], nv[b]], axis=1)),          # element blocks
            _block(eq_n[np.concatenate([a, b])], np.concatenate([ev[:, 0:6], ev[:, 6:12]])),  # ends
            _block(eq_n, nv),                                                   # node self blocks
            _block(L.root_eqs()[None, :], nv[self.root][None, :]),              # root directions
        ]
        if L.n_strips:
            e = self.aero.am.strip_elems
            lam_v, lam_e = L.inflow_vars(), L.inflow_eqs()
            blocks.append(_block(eq_e[e, 0:6], lam_v))                          # loads <- inflow
            blocks.append(_block(lam_e, np.concatenate([nv[a[e]], nv[b[e]], lam_v], axis=1)))
        if L.n_gust:
            g_v, g_e = L.gust_vars(), L.gust_eqs()
            blocks.append(_block(eq_e[e, 0:6], g_v))                            # loads <- gust lag
            blocks.append(_block(lam_e, g_v))                                   # inflow <- gust lag (V_T)
            blocks.append(_block(g_e, np.concatenate([nv[a[e]], nv[b[e]], g_v], axis=1)))
        if L.n_stall:  # dynamic stall (its strips only): loads <- f; stall eqs <- nodes, inflow, gust lag, own
            s_v, s_e = L.stall_vars(), L.stall_eqs()
            bl = self.aero.stall_strips
            eb = e[bl]
            blocks.append(_block(eq_e[eb, 0:6], s_v))
            own = [lam_v[bl]] + ([L.gust_vars()[bl]] if L.n_gust else []) + [s_v]
            blocks.append(_block(s_e, np.concatenate([nv[a[eb]], nv[b[eb]], *own], axis=1)))
        if L.n_ll:  # lifting line: its unknowns in the strips' equations, its own equations
            e = self.aero.am.strip_elems
            ll_v, ll_e = L.ll_vars(), L.ll_eqs()
            wnu = ll_v[:, 1:]
            blocks.append(_block(eq_e[e, 0:6], wnu))                            # loads <- w, nu
            if L.n_strips:
                blocks.append(_block(L.inflow_eqs(), wnu))                      # inflow <- w, nu
            if L.n_gust:
                blocks.append(_block(L.gust_eqs(), wnu))                        # gust lag <- w, nu
            if L.n_stall:
                blocks.append(_block(L.stall_eqs(), wnu[self.aero.stall_strips]))  # stall <- w, nu
            own = ([L.inflow_vars()] if L.n_strips else []) + ([L.gust_vars()] if L.n_gust else [])
            blocks.append(_block(ll_e[:, 0:1], np.concatenate([nv[a[e]], nv[b[e]], *own, ll_v], axis=1)))  # Gamma
            if L.n_stall:
                blocks.append(_block(ll_e[self.aero.stall_strips, 0:1], L.stall_vars()))  # Gamma <- s
            blocks.append(_block(ll_e[:, 1:], np.tile(ll_v[:, 0], (L.n_ll, 1))))  # w, nu <- every Gamma
            blocks.append(_block(ll_e[:, 1:], wnu))                             # w, nu <- own w, nu
        rows = np.concatenate([r for r, _ in blocks])
        cols = np.concatenate([c for _, c in blocks])
        self._pattern = _Pattern(rows, cols, (L.n_eq, L.n_x))
        sign = np.concatenate([np.ones(ne), -np.ones(ne)])
        self._end_node = np.concatenate([a, b])
        self._end_sign = sign
        self._end_T = np.concatenate([m.T[:, 0], m.T[:, 1]])  # (2E, 3, 3)
        self._sum_ends = sp.csr_matrix((sign, (self._end_node, np.arange(2 * ne))), shape=(nn, 2 * ne))

    def _values(self, elem, end=None, nself=None, root=None, lam_load=None, lam_eq=None, g_load=None,
                lam_g=None, g_eq=None, s_load=None, s_eq=None, ll=None):
        """Concatenate block values in pattern order (missing blocks are zeros); ``ll``: a dict of
        the lifting line's blocks (:meth:`_ll_shapes` names them)."""
        L = self.layout
        parts = [elem.ravel(),
                 (np.zeros(2 * L.n_elements * 36) if end is None else end.ravel()),
                 (np.zeros(L.n_nodes * 6 * L.node_width) if nself is None else nself.ravel()),
                 (np.zeros(3 * L.n_dir * L.node_width) if root is None else root.ravel())]
        if L.n_strips:
            parts.append(np.zeros(L.n_strips * 6 * L.n_inflow) if lam_load is None else lam_load.ravel())
            width = 2 * L.node_width + L.n_inflow
            parts.append(np.zeros(L.n_strips * L.n_inflow * width) if lam_eq is None else lam_eq.ravel())
        if L.n_gust:
            ns, ng = L.n_strips, L.n_gust
            parts.append(np.zeros(ns * 6 * ng) if g_load is None else g_load.ravel())
            parts.append(np.zeros(ns * L.n_inflow * ng) if lam_g is None else lam_g.ravel())
            parts.append(np.zeros(ns * ng * (2 * L.node_width + ng)) if g_eq is None else g_eq.ravel())
        if L.n_stall:
            ns, nst = L.n_stall_strips, L.n_stall
            parts.append(np.zeros(ns * 6 * nst) if s_load is None else s_load.ravel())
            parts.append(np.zeros(ns * nst * self._stall_width()) if s_eq is None else s_eq.ravel())
        if L.n_ll:
            ll = ll or {}
            for name, shape in self._ll_shapes().items():
                parts.append(np.zeros(int(np.prod(shape))) if name not in ll else ll[name].ravel())
        return np.concatenate(parts)

    def _ll_shapes(self) -> dict:
        """Names and shapes of the lifting-line blocks of the pattern, in its order."""
        L = self.layout
        n = L.n_ll
        out = {"load": (n, 6, 4)}
        if L.n_strips:
            out["inflow"] = (n, L.n_inflow, 4)
        if L.n_gust:
            out["gust"] = (n, L.n_gust, 4)
        if L.n_stall:
            out["stall"] = (L.n_stall_strips, L.n_stall, 4)
        out["circ"] = (n, 1, self._circ_width())
        if L.n_stall:
            out["circ_stall"] = (L.n_stall_strips, 1, L.n_stall)
        out["influence"] = (n, 4, n)
        out["own"] = (n, 4, 4)
        return out

    def _circ_width(self) -> int:
        """Columns of a strip's circulation equation: its two nodes, inflow, gust lag, its 5
        lifting-line unknowns."""
        L = self.layout
        return 2 * L.node_width + (L.n_inflow if L.n_strips else 0) + L.n_gust + 5

    def _stall_width(self) -> int:
        """Columns of a strip's dynamic-stall equations: its two nodes, inflow, gust lag, own."""
        L = self.layout
        return 2 * L.node_width + L.n_inflow + L.n_gust + L.n_stall

    def _build_rate_matrices(self):
        """The constant part of dR/dxdot (structure, inflow A), and whether an aerodynamic
        part depending on density and wind exists."""
        L, m = self.layout, self.mesh
        nd = L.n_dir
        rate = element_rate_matrix(m.compliance, m.mass, nd)  # (E, nz, nz)
        elem = self._chain(-m.dl[:, None, None] * rate * 0.5, with_difference=False)
        nself = np.zeros((L.n_nodes, 6, L.node_width))
        nself[:, :, 0:6] = -m.node_mass
        if self.clamped:
            nself[self.root] = 0.0
        root = np.zeros((3 * nd, L.node_width))
        if not self.clamped:
            root[:, 6:] = np.eye(3 * nd)
        if self.norm_row is not None:
            root[self.norm_row] = 0.0
        lam_eq = None
        if L.n_strips:
            lam_eq = np.zeros((L.n_strips, L.n_inflow, 2 * L.node_width + L.n_inflow))
            lam_eq[:, :, 2 * L.node_width:] = self.aero.inflow.A
        g_eq = None
        if L.n_gust:  # g' + beta (V_T / b) (g - w_g) = 0
            g_eq = np.zeros((L.n_strips, L.n_gust, 2 * L.node_width + L.n_gust))
            g_eq[:, :, 2 * L.node_width:] = np.eye(L.n_gust)
        s_eq = None
        if L.n_stall:  # s' + k (s - target) = 0
            s_eq = np.zeros((L.n_stall_strips, L.n_stall, self._stall_width()))
            s_eq[:, :, -L.n_stall:] = np.eye(L.n_stall)
        ll = None
        if L.n_ll and L.n_strips:  # the induced normalwash's rate forces Peters' inflow
            ll = {"inflow": self.aero.inflow_ll_rate_rows()}
        E0 = self._pattern.assemble(self._values(elem, nself=nself, root=root, lam_eq=lam_eq, g_eq=g_eq,
                                                 s_eq=s_eq, ll=ll))
        return E0, bool(L.n_strips)

    def _aero_rate(self, u):
        """The density- and wind-dependent part of dR/dxdot: apparent mass and inflow forcing."""
        L, m = self.layout, self.mesh
        nz = L.elem_width
        e = self.aero.am.strip_elems
        app = np.zeros((L.n_elements, nz, nz), dtype=np.result_type(u, float))
        app[e, 0:6, 6:] = self.aero.element_rate(u)
        elem = self._chain(0.5 * m.dl[:, None, None] * app, with_difference=False)
        lam_eq = self._inflow_node_blocks(0.5 * self.aero.inflow_rate_rows(u))
        return self._pattern.assemble(self._values(elem, lam_eq=lam_eq))

    def _chain(self, G, with_difference=True):
        """Chain d(element residual)/d(z) blocks to element-local unknown columns.

        ``G`` is ``0.5 * dl * dphi/dz`` (E, nz, nz); the difference terms y_b - y_a add -I/+I
        if ``with_difference``.  Node-variable columns are rotated by T (node -> end frame).
        """
        L, m = self.layout, self.mesh
        ne, nz, nw = L.n_elements, L.elem_width, L.node_width
        Ga, Gb = G.copy(), G.copy()
        if with_difference:
            idx = np.arange(nz)
            Ga[:, idx, idx] -= 1.0
            Gb[:, idx, idx] += 1.0
        out = np.empty((ne, nz, 12 + 2 * nw), dtype=G.dtype)
        out[:, :, 0:6] = Ga[:, :, 0:6]
        out[:, :, 6:12] = Gb[:, :, 0:6]
        out[:, :, 12:12 + nw] = self._rotate_cols(Ga[:, :, 6:], m.T[:, 0])
        out[:, :, 12 + nw:] = self._rotate_cols(Gb[:, :, 6:], m.T[:, 1])
        return out

    @staticmethod
    def _rotate_cols(G, T):
        """Columns given per end-frame 3-block, rotated to node-frame columns (G @ blockdiag(T))."""
        n, r, c = G.shape
        return np.einsum("erbj,eji->erbi", G.reshape(n, r, c // 3, 3), T).reshape(n, r, c)

    def _inflow_node_blocks(self, half_dz, n_own=None, strips=None):
        """Inflow- (or gust-, stall-) equation blocks on node a and node b columns from d/dz
        columns 6: (n, m, 2 nw + n_own), n_own the count of the strip's own states (default N),
        for the strips ``strips`` (default all)."""
        L, m = self.layout, self.mesh
        e = self.aero.am.strip_elems
        if strips is not None:
            e = e[strips]
        nw = L.node_width
        n_own = L.n_inflow if n_own is None else n_own
        rows = half_dz.shape[1]
        out = np.zeros((len(e), rows, 2 * nw + n_own), dtype=half_dz.dtype)
        dz = np.zeros((len(e), rows, nw), dtype=half_dz.dtype)
        dz[:, :, :half_dz.shape[2]] = half_dz
        out[:, :, 0:nw] = self._rotate_cols(dz, m.T[e, 0])
        out[:, :, nw:2 * nw] = self._rotate_cols(dz, m.T[e, 1])
        return out

    # ------------------------------------------------------------------ states and inputs
    def initial_state(self) -> np.ndarray:
        """The undeformed state at rest: F = M = V = Omega = 0, d at their undeformed values
        (and attached flow, f = 1, on strips with dynamic stall)."""
        x = np.zeros(self.layout.n_x)
        *_, D = self.layout.split(x)
        D[:] = self._d0
        if self.layout.n_stall:
            self.layout.stall(x)[:, 1] = 1.0
        return x

    def default_inputs(self, load_factor: float = 1.0) -> np.ndarray:
        """Inputs of the model as described.

        Gravity factor 1 and the file's loads (both times ``load_factor``), the file's air
        density, no controls or thrust; wind zero for a free aircraft (also when it is solved
        on a support) and, for a clamped structure with aerodynamics, the file's airspeed
        blowing along -x (a wind tunnel).
        """
        L = self.layout
        u = np.zeros(L.n_u)
        u[0] = load_factor
        if self.aircraft.loads:
            u[1:1 + 6 * L.n_loads] = load_factor * np.concatenate(
                [np.concatenate([ld.force, ld.moment]) for ld in self.aircraft.loads])
        u[L.u_density] = self.aircraft.flight.density
        if self.aero is not None and self.aircraft.boundary.kind == "clamped":
            u[L.u_wind] = [-self.aircraft.flight.airspeed, 0.0, 0.0]
        return u

    def input_names(self) -> list[str]:
        """Names of the input components, with units."""
        names = ["gravity_factor"]
        for i, ld in enumerate(self.aircraft.loads):
            label = ld.name or f"load{i}"
            names += [f"{label}.F{c}_N" for c in "xyz"] + [f"{label}.M{c}_Nm" for c in "xyz"]
        names += ["density_kg_m3", "wind_x_m_s", "wind_y_m_s", "wind_z_m_s"]
        names += [f"{c.name}_rad" for c in self.aircraft.controls]
        names += [f"{e.name}_thrust_N" for e in self.aircraft.engines]
        names += [f"station{i}.wind_{c}_m_s" for i in range(self.layout.n_stations) for c in "xyz"]
        return names

    # ------------------------------------------------------------------ kernels
    def _gravity_components(self, u):
        return self.directions.gravity * self.layout.gravity_factor(u)

    def _element_z(self, x):
        """End values (y_a, y_b) of every element, each (E, nz), in the end frames."""
        L, m = self.layout, self.mesh
        Fa, Ma, Fb, Mb, V, W, D = L.split(x)
        nb = 2 + L.n_dir
        Y = np.concatenate([V[:, None, :], W[:, None, :], D], axis=1)  # (N, nb, 3)
        a, b = m.elem_nodes[:, 0], m.elem_nodes[:, 1]
        Ya = np.einsum("eij,ebj->ebi", m.T[:, 0], Y[a]).reshape(-1, 3 * nb)
        Yb = np.einsum("eij,ebj->ebi", m.T[:, 1], Y[b]).reshape(-1, 3 * nb)
        return np.concatenate([Fa, Ma, Ya], axis=1), np.concatenate([Fb, Mb, Yb], axis=1)

    def _lam(self, x):
        L = self.layout
        return L.inflow(x) if L.n_strips else np.zeros((0, 0))

    def _gst(self, x):
        """The gust-lag states (n_strips, n_gust), or None without the Kuessner model."""
        L = self.layout
        return L.gust(x) if L.n_gust else None

    def _stl(self, x):
        """The dynamic-stall states (n_stall_strips, 2), or None without dynamic stall."""
        L = self.layout
        return L.stall(x) if L.n_stall else None

    def _llv(self, x):
        """The lifting line's (Gamma, w, nu) of ``x``, or None without it."""
        return self.layout.lifting_line(x) if self.layout.n_ll else None

    def influence(self, x: np.ndarray, u: np.ndarray):
        """The lifting line's influence coefficients on the deformed geometry of the real part of
        ``x`` (:class:`flexbeam.aero.lifting_line.Influence`), or None without the lifting line;
        while :meth:`hold_lifting_line` holds them, the held ones.

        Parameters
        ----------
        x, u : ndarray
            State and inputs (the wind sets the trailing legs' direction).
        """
        if not self.layout.n_ll:
            return None
        if self._ll_held:
            return self._ll_cache[1]
        return self.aero.lifting_line.influence(self.lifting_line_geometry(x, u))

    def lifting_line_geometry(self, x: np.ndarray, u: np.ndarray):
        """The lifting line's vortex geometry (:class:`flexbeam.aero.lifting_line.Geometry`,
        common frame, m) on the deformed shape of the real part of ``x`` with inputs ``u``.

        Parameters
        ----------
        x, u : ndarray
            State and inputs (the wind sets the trailing legs' direction).
        """
        # deferred: the shape recovery (analysis/) builds on this module
        from ..analysis.shape import element_strains, recover_shape

        x = np.real(x)
        return self.aero.lifting_line.geometry(self, x, np.real(u), recover_shape(self, x), element_strains(self, x))

    def hold_lifting_line(self, x: np.ndarray, u: np.ndarray) -> bool:
        """Hold the lifting line's influence coefficients at those of the geometry of ``x``
        rounded to :data:`flexbeam.aero.lifting_line.GEOMETRY_QUANTUM` until
        :meth:`release_lifting_line` (a time step: the integrators hold them at the step's start
        state); they are recomputed only when that rounded geometry differs from the last one.

        Parameters
        ----------
        x, u : ndarray
            The state and inputs whose geometry sets them.

        Returns
        -------
        bool
            True if they were recomputed.
        """
        if not self.layout.n_ll:
            return False
        ll = self.aero.lifting_line
        key = ll.quantize(self.lifting_line_geometry(x, u))
        old = self._ll_cache
        same = old is not None and all(np.array_equal(getattr(key, f), getattr(old[0], f))
                                       for f in ("quarter", "three_quarter", "edges", "trailing", "legs", "frames"))
        if not same:
            self._ll_cache = (key, ll.influence(key))
        self._ll_held = True
        return not same

    def release_lifting_line(self) -> None:
        """End :meth:`hold_lifting_line`: the influence coefficients follow the state again."""
        self._ll_held = False

    def _ll_residual(self, z, u, lam, g, st, llv, x):
        """The lifting-line equations (n_ll, 5) (:mod:`flexbeam.aero.lifting_line`)."""
        gam, w, nu = llv
        inf = self.influence(x, u)
        r = np.empty((len(gam), 5), dtype=np.result_type(z, u, gam, w, nu))
        r[:, 0] = self.aero.circulation_f(z, u, lam, g, st, llv)
        r[:, 1:4] = w - np.einsum("jak,k->ja", inf.w, gam)
        r[:, 4] = nu - inf.nu @ gam
        return r

    def _node_loads(self, x, u):
        """Applied nodal loads, thrust and rigid-surface loads in node frames (N, 6)."""
        L = self.layout
        out = np.zeros((L.n_nodes, 6), dtype=np.result_type(x, u))
        *_, V, W, D = L.split(x)
        if L.n_loads:
            nodes, fol = self._load_node, self._load_follower
            F6 = L.loads(u).reshape(-1, 2, 3)
            FB = np.empty((L.n_loads, 2, 3), dtype=out.dtype)
            FB[fol] = np.einsum("lij,lcj->lci", self._load_rot[fol], F6[fol])
            if np.any(~fol):
                FB[~fol] = np.einsum("lkj,lck->lcj", D[nodes[~fol]], F6[~fol])
            np.add.at(out, nodes, FB.reshape(-1, 6))
        if L.n_engines:
            np.add.at(out[:, 0:3], self._engine_node, u[L.u_thrust][:, None] * self._engine_dir)
        if self.aero is not None and self.aero.am.rigid.n:
            np.add.at(out, self.aero.am.rigid_nodes, self.aero.node_loads(V, W, D, u))
        return out

    def _node_balance(self, x, u, with_jacobian=False):
        """Nodal balance (N, 6) before boundary conditions, and its node-self Jacobian."""
        L, m = self.layout, self.mesh
        Fa, Ma, Fb, Mb, V, W, D = L.split(x)
        c = self._gravity_components(u)
        if not with_jacobian:
            return node_balance_fast(Fa, Ma, Fb, Mb, m.T, m.elem_nodes, V, W, D, m.node_mass, self._massive, c,
                                     self._node_loads(x, u))
        FM_end = np.concatenate([np.concatenate([Fa, Ma], axis=1),
                                 np.concatenate([Fb, Mb], axis=1)]).reshape(-1, 2, 3)
        contrib = np.einsum("eji,ecj->eci", self._end_T, FM_end).reshape(-1, 6)
        bal = self._sum_ends @ contrib + self._node_loads(x, u)
        pm = self._massive  # only nodes that carry mass have inertial terms
        q, dY, dD = node_inertial_terms(V[pm], W[pm], D[pm], m.node_mass[pm], c, True)
        bal[pm] += q
        nself = np.zeros((L.n_nodes, 6, L.node_width), dtype=np.result_type(dY, bal))
        nself[pm, :, 0:6] = dY
        nself[pm, :, 6:] = dD.reshape(len(pm), 6, L.node_width - 6)
        if L.n_loads and np.any(~self._load_follower):
            loads = L.loads(u).reshape(-1, 2, 3)
            for li in np.nonzero(~self._load_follower)[0]:
                n = self._load_node[li]
                for k in range(3):
                    cols = slice(6 + 3 * k, 9 + 3 * k)
                    nself[n, 0:3, cols] += loads[li, 0, k] * np.eye(3)
                    nself[n, 3:6, cols] += loads[li, 1, k] * np.eye(3)
        if self.aero is not None and self.aero.am.rigid.n:
            _, d = self.aero.node_loads(V, W, D, u, True)
            nodes = self.aero.am.rigid_nodes
            np.add.at(nself, (nodes, slice(None), slice(0, 6)), d["dY"])
            np.add.at(nself, (nodes, slice(None), slice(6, None)), d["dD"].reshape(len(nodes), 6, -1))
        return bal, nself

    def _root_residual(self, x):
        L = self.layout
        *_, W, D = L.split(x)
        r = self.root
        if self.clamped:
            return (D[r] - self._d0[r]).ravel()
        if not L.n_dir:
            return np.zeros(0)
        out = cross(W[r][None, :], D[r]).ravel()
        if self.norm_row is not None:
            out[self.norm_row] = 0.5 * (D[r, 0] @ D[r, 0] - 1.0)
        return out

    # ------------------------------------------------------------------ public evaluation
    def f(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The non-rate part f(x, u) of R = E(u) xdot + f."""
        L, m = self.layout, self.mesh
        ya, yb = self._element_z(x)
        z = 0.5 * (ya + yb)
        lam, g, st, llv = self._lam(x), self._gst(x), self._stl(x), self._llv(x)
        wnu = None if llv is None else llv[1:]
        ext = None if self.aero is None else self.aero.element_loads(z, u, lam, g=g, s=st, ll=wnu)
        phi = element_phi_fast(z, m.k, m.compliance, m.mass, self._gravity_components(u), ext=ext)
        r_elem = (yb - ya) + m.dl[:, None] * phi
        bal = self._node_balance(x, u)
        if self.clamped:
            *_, V, W, _D = L.split(x)
            bal[self.root] = np.concatenate([V[self.root], W[self.root]])
        parts = [r_elem.ravel(), bal.ravel(), self._root_residual(x)]
        if L.n_strips:
            parts.append(self.aero.inflow_f(z, u, lam, g=g, ll=wnu).ravel())
        if L.n_gust:
            parts.append(self.aero.gust_f(z, u, g, ll=wnu).ravel())
        if L.n_stall:
            parts.append(self.aero.stall_f(z, u, lam, g, st, ll=wnu).ravel())
        if L.n_ll:
            parts.append(self._ll_residual(z, u, lam, g, st, llv, x).ravel())
        return np.concatenate(parts)

    def rate_jacobian(self, u: np.ndarray | None = None) -> sp.csc_matrix:
        """dR/dxdot (sparse CSC): constant, except for the apparent mass and the inflow forcing,
        which depend on the density and the wind.

        Parameters
        ----------
        u : ndarray, optional
            Inputs (only density and wind are used); default :meth:`default_inputs`.
        """
        if not self._Erho:
            return self._E0
        return self._E0 + self._aero_rate(self.default_inputs() if u is None else u)

    def residual(self, xdot: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """R(xdot, x, u).  Units per equation: see :mod:`flexbeam.structure.state`."""
        return self.rate_jacobian(u) @ xdot + self.f(x, u)

    def jacobian(self, xdot: np.ndarray, x: np.ndarray, u: np.ndarray) -> sp.csc_matrix:
        """dR/dx (sparse CSC); independent of xdot."""
        L, m = self.layout, self.mesh
        ya, yb = self._element_z(x)
        z = 0.5 * (ya + yb)
        lam, g, st, llv = self._lam(x), self._gst(x), self._stl(x), self._llv(x)
        wnu = None if llv is None else llv[1:]
        ext = dext = ajac = None
        if self.aero is not None:
            ext, ajac = self.aero.element_loads(z, u, lam, True, g=g, s=st, ll=wnu)
            dext = ajac["dz"]
        _, dphi = element_phi(z, m.k, m.compliance, m.mass, self._gravity_components(u), True, ext, dext)
        elem = self._chain(0.5 * m.dl[:, None, None] * dphi)
        _, nself = self._node_balance(x, u, with_jacobian=True)
        end = np.zeros((2 * L.n_elements, 6, 6))
        Tt = np.swapaxes(self._end_T, 1, 2) * self._end_sign[:, None, None]
        end[:, 0:3, 0:3] = Tt
        end[:, 3:6, 3:6] = Tt
        root = np.zeros((3 * L.n_dir, L.node_width))
        *_, W, D = L.split(x)
        if self.clamped:
            end[self._end_node == self.root] = 0.0
            nself[self.root] = 0.0
            nself[self.root, :, 0:6] = np.eye(6)
            root[:, 6:] = np.eye(3 * L.n_dir)
        else:
            r = self.root
            for k in range(L.n_dir):
                root[3 * k:3 * k + 3, 3:6] = -skew(D[r, k])
                root[3 * k:3 * k + 3, 6 + 3 * k:9 + 3 * k] = skew(W[r])
            if self.norm_row is not None:
                root[self.norm_row] = 0.0
                root[self.norm_row, 6:9] = D[r, 0]
        lam_load = lam_eq = None
        if L.n_strips:
            e = self.aero.am.strip_elems
            lam_load = m.dl[e, None, None] * ajac["dlam"]
            _, ij = self.aero.inflow_f(z, u, lam, True, g=g, ll=wnu)
            lam_eq = self._inflow_node_blocks(0.5 * ij["dz"][:, :, 6:])
            lam_eq[:, :, 2 * L.node_width:] = ij["dlam"]
        g_load = lam_g = g_eq = None
        if L.n_gust:
            g_load = m.dl[e, None, None] * ajac["dgust"]
            lam_g = ij["dgust"]
            _, gj = self.aero.gust_f(z, u, g, True, ll=wnu)
            g_eq = self._inflow_node_blocks(0.5 * gj["dz"][:, :, 6:], L.n_gust)
            g_eq[:, :, 2 * L.node_width:] = gj["dg"]
        s_load = s_eq = None
        if L.n_stall:
            bl = self.aero.stall_strips
            s_load = m.dl[e[bl], None, None] * ajac["dstall"]
            _, sj = self.aero.stall_f(z, u, lam, g, st, True, ll=wnu)
            s_eq = self._inflow_node_blocks(0.5 * sj["dz"][:, :, 6:], self._stall_width() - 2 * L.node_width, bl)
            c = 2 * L.node_width
            s_eq[:, :, c:c + L.n_inflow] = sj["dlam"]
            s_eq[:, :, c + L.n_inflow:c + L.n_inflow + L.n_gust] = sj["dgust"]
            s_eq[:, :, -L.n_stall:] = sj["ds"]
        ll = None
        if L.n_ll:
            ll = self._ll_blocks(x, u, z, lam, g, st, llv, ajac, ij if L.n_strips else None,
                                 gj if L.n_gust else None, sj if L.n_stall else None)
        return self._pattern.assemble(self._values(elem, end, nself, root, lam_load, lam_eq, g_load, lam_g, g_eq,
                                                   s_load, s_eq, ll))

    def _ll_blocks(self, x, u, z, lam, g, st, llv, ajac, ij, gj, sj):
        """The lifting line's Jacobian blocks (:meth:`_ll_shapes`), influence coefficients on the
        geometry of ``x`` held fixed (:mod:`flexbeam.aero.lifting_line`)."""
        L, m = self.layout, self.mesh
        e = self.aero.am.strip_elems
        n, nw = L.n_ll, L.node_width
        out = {"load": m.dl[e, None, None] * ajac["dll"]}
        if ij is not None:
            out["inflow"] = ij["dll"]
        if gj is not None:
            out["gust"] = gj["dll"]
        if sj is not None:
            out["stall"] = sj["dll"]
        _, cj = self.aero.circulation_f(z, u, lam, g, st, llv, True)
        width = self._circ_width()
        circ = self._inflow_node_blocks(0.5 * cj["dz"][:, None, 6:], width - 2 * nw)
        c = 2 * nw
        if L.n_strips:
            circ[:, 0, c:c + L.n_inflow] = cj["dlam"]
            c += L.n_inflow
        if L.n_gust:
            circ[:, 0, c:c + L.n_gust] = cj["dgust"]
            c += L.n_gust
        circ[:, 0, c:] = cj["dll"]
        out["circ"] = circ
        if L.n_stall:
            out["circ_stall"] = cj["dstall"][self.aero.stall_strips][:, None, :]
        inf = self.influence(x, u)
        out["influence"] = -np.concatenate([inf.w, inf.nu[:, None, :]], axis=1)
        out["own"] = np.broadcast_to(np.eye(4), (n, 4, 4))
        return out

    def input_jacobian(self, xdot: np.ndarray, x: np.ndarray, u: np.ndarray) -> sp.csc_matrix:
        """dR/du (sparse CSC)."""
        L, m = self.layout, self.mesh
        J = np.zeros((L.n_eq, L.n_u))
        ya, yb = self._element_z(x)
        z = 0.5 * (ya + yb)
        nd = L.n_dir
        eqe, eqn = L.elem_eqs(), L.node_eqs()
        *_, V, W, D = L.split(x)
        if nd:
            Dm = z[:, 12:].reshape(L.n_elements, nd, 3)
            g = np.einsum("k,ekj->ej", self.directions.gravity, Dm)
            fg = m.dl[:, None] * np.einsum("eij,ej->ei", m.mass[:, :, 0:3], g)
            J[eqe[:, 0:6].ravel(), 0] = fg.ravel()
            gn = np.einsum("k,nkj->nj", self.directions.gravity, D)
            J[eqn.ravel(), 0] = np.einsum("nij,nj->ni", m.node_mass[:, :, 0:3], gn).ravel()
        for li in range(L.n_loads):
            n = self._load_node[li]
            rot = self._load_rot[li] if self._load_follower[li] else D[n].T
            cols = 1 + 6 * li
            J[np.ix_(eqn[n, 0:3], range(cols, cols + 3))] = rot
            J[np.ix_(eqn[n, 3:6], range(cols + 3, cols + 6))] = rot
        for k, n in enumerate(self._engine_node):
            J[eqn[n, 0:3], L.u_thrust.start + k] += self._engine_dir[k]
        if self.aero is not None:
            lam, g, st, llv = self._lam(x), self._gst(x), self._stl(x), self._llv(x)
            wnu = None if llv is None else llv[1:]
            _, aj = self.aero.element_loads(z, u, lam, True, g=g, s=st, ll=wnu)
            rows = eqe[:, 0:6]
            J[rows.ravel(), L.u_density] += (m.dl[:, None] * aj["drho"]).ravel()
            wcols = np.arange(L.u_wind.start, L.u_wind.stop)
            cc = np.arange(L.u_controls.start, L.u_controls.stop)
            scols = np.arange(L.u_station_wind.start, L.u_station_wind.stop).reshape(-1, 3)
            off = self.aero.station_offsets()
            am = self.aero.am
            for i in range(6):
                J[np.ix_(rows[:, i], wcols)] += m.dl[:, None] * aj["dwind"][:, i, :]
                J[np.ix_(rows[:, i], cc)] += m.dl[:, None] * aj["dctrl"][:, i, :]
            for key, elems, first in (("strip_dwind", am.strip_elems, off["strips"]),
                                      ("fus_dwind", am.fus_elems, off["fuselage"])):
                if key in aj:
                    for j, e in enumerate(elems):
                        J[np.ix_(rows[e], scols[first + j])] += m.dl[e] * aj[key][j]
            if am.rigid.n:
                _, d = self.aero.node_loads(V, W, D, u, True)
                for j, n in enumerate(am.rigid_nodes):
                    J[eqn[n], L.u_density] += d["drho"][j]
                    J[np.ix_(eqn[n], wcols)] += d["dwind"][j]
                    J[np.ix_(eqn[n], scols[off["rigid"] + j])] += d["dwind"][j]
                    J[np.ix_(eqn[n], cc)] += d["dctrl"][j]
            if L.n_strips:
                _, ij = self.aero.inflow_f(z, u, lam, True, g=g, ll=wnu)
                lrows = L.inflow_eqs()
                for i in range(L.n_inflow):
                    J[np.ix_(lrows[:, i], wcols)] += ij["dwind"][:, i, :]
                for j in range(L.n_strips):
                    J[np.ix_(lrows[j], scols[off["strips"] + j])] += ij.get("dstation", ij["dwind"])[j]
            if L.n_gust:
                _, gj = self.aero.gust_f(z, u, g, True, ll=wnu)
                grows = L.gust_eqs()
                for i in range(L.n_gust):
                    J[np.ix_(grows[:, i], wcols)] += gj["dwind"][:, i, :]
                for j in range(L.n_strips):
                    J[np.ix_(grows[j], scols[off["strips"] + j])] += gj["dstation"][j]
            if L.n_ll:
                _, cj = self.aero.circulation_f(z, u, lam, g, st, self._llv(x), True)
                crows = L.ll_eqs()[:, 0]
                J[np.ix_(crows, wcols)] += cj["dwind"]
                J[np.ix_(crows, cc)] += cj["dctrl"]
                for j in range(L.n_ll):
                    J[crows[j], scols[off["strips"] + j]] += cj["dstation"][j]
            if L.n_stall:
                _, sj = self.aero.stall_f(z, u, lam, g, st, True, ll=wnu)
                srows = L.stall_eqs()
                for i in range(L.n_stall):
                    J[np.ix_(srows[:, i], wcols)] += sj["dwind"][:, i, :]
                for j, i in enumerate(self.aero.stall_strips):
                    J[np.ix_(srows[j], scols[off["strips"] + i])] += sj["dstation"][j]
            if self._Erho and np.any(xdot != 0):
                # the rate terms are bilinear in (density, wind); they vanish in steady states
                base = self._aero_rate(u) @ xdot
                one, zero = u.copy(), u.copy()
                one[L.u_density], zero[L.u_density] = 1.0, 0.0
                J[:, L.u_density] += (self._aero_rate(one) - self._aero_rate(zero)) @ xdot
                strip_cols = scols[off["strips"]:off["strips"] + am.strips.n].ravel()
                for k in [*range(L.u_wind.start, L.u_wind.stop), *strip_cols]:
                    du = u.copy()
                    du[k] += 1.0
                    J[:, k] += self._aero_rate(du) @ xdot - base
        if self.clamped:
            J[eqn[self.root]] = 0.0
        return sp.csc_matrix(J)

    # ------------------------------------------------------------------ derived quantities
    def scales(self, u: np.ndarray, airspeed: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Typical magnitudes (x_scale, r_scale) of every unknown and equation.

        Forces scale with the largest of the total weight, the applied loads and the dynamic
        pressure times the lifting area; moments with that force times the structure's size;
        velocities and inflow with the airspeed (at least 1 m/s), rates and directions with 1.

        Parameters
        ----------
        u : ndarray
            Inputs.
        airspeed : float, optional
            m/s; default the wind speed in u, else the file's flight airspeed.
        """
        L, m = self.layout, self.mesh
        size = max(1.0, float(np.ptp(m.node_pos, axis=0).max()))
        weight = (float(np.sum(m.mass[:, 0, 0] * m.dl)) + float(np.sum(m.node_mass[:, 0, 0]))) \
            * float(np.linalg.norm(self.aircraft.gravity)) * abs(float(u[0]))
        loads = L.loads(u)
        applied = max([0.0] + [float(np.linalg.norm(ld[:3])) for ld in loads]
                      + [float(np.linalg.norm(ld[3:])) / size for ld in loads])
        wind = float(np.linalg.norm(u[L.u_wind]))  # (per-station gusts do not set the scale)
        if airspeed is None:
            airspeed = wind if wind > 0 else (self.aircraft.flight.airspeed if self.aero is not None else 1.0)
        speed = max(1.0, float(airspeed))
        aero = 0.0
        if self.aero is not None:
            am = self.aero.am
            area = float(np.sum(2 * am.strips.b * m.dl[am.strip_elems])) + float(np.sum(2 * am.rigid.b * am.rigid_span))
            aero = 0.5 * abs(float(u[L.u_density])) * speed ** 2 * area
        force = max(1.0, weight, applied, aero, float(np.sum(np.abs(u[L.u_thrust]))))
        unit6 = np.array([force] * 3 + [force * size] * 3)
        x_scale = np.ones(L.n_x)
        x_scale[: 12 * L.n_elements] = np.tile(unit6, 2 * L.n_elements)
        x_scale[L.node_vars()[:, 0:3].ravel()] = speed
        if L.n_strips:
            x_scale[L.inflow_vars().ravel()] = speed
        if L.n_gust:
            x_scale[L.gust_vars().ravel()] = speed
        r_scale = np.ones(L.n_eq)
        r_scale[L.elem_eqs()[:, 0:6].ravel()] = np.tile(unit6, L.n_elements)
        r_scale[L.elem_eqs()[:, 6:9].ravel()] = speed
        r_scale[L.node_eqs().ravel()] = np.tile(unit6, L.n_nodes)
        if self.clamped:
            r_scale[L.node_eqs()[self.root]] = 1.0
        if L.n_strips:
            r_scale[L.inflow_eqs().ravel()] = speed ** 2 / float(np.mean(self.aero.am.strips.b))
        if L.n_gust:
            r_scale[L.gust_eqs().ravel()] = speed ** 2 / float(np.mean(self.aero.am.strips.b))
        if L.n_stall:
            r_scale[L.stall_eqs().ravel()] = speed / float(np.mean(self.aero.am.strips.b))
        if L.n_ll:  # circulation ~ speed x chord, induced velocities ~ speed
            chord = 2.0 * float(np.mean(self.aero.am.strips.b))
            x_scale[L.ll_vars()[:, 0]] = r_scale[L.ll_eqs()[:, 0]] = speed * chord
            x_scale[L.ll_vars()[:, 1:].ravel()] = r_scale[L.ll_eqs()[:, 1:].ravel()] = speed
        return x_scale, r_scale

    def energy(self, x: np.ndarray) -> tuple[float, float]:
        """Kinetic and strain energy of state ``x``, J (element averages and point masses).

        Kinetic: sum over elements of dl/2 [V; Omega]^T Mass [V; Omega] plus the point masses;
        strain: dl/2 [F; M]^T S [F; M].  Gravity and aerodynamic work are not included.
        """
        L, m = self.layout, self.mesh
        ya, yb = self._element_z(x)
        z = 0.5 * (ya + yb)
        X, Y = z[:, 0:6], z[:, 6:12]
        kin = 0.5 * float(np.sum(m.dl * np.einsum("ei,eij,ej->e", Y, m.mass, Y)))
        strain = 0.5 * float(np.sum(m.dl * np.einsum("ei,eij,ej->e", X, m.compliance, X)))
        *_, V, W, _D = L.split(x)
        Yn = np.concatenate([V, W], axis=1)
        kin += 0.5 * float(np.einsum("ni,nij,nj->", Yn, m.node_mass, Yn))
        return kin, strain

    def reaction(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Support reaction [F, M] at the boundary node (node frame, N and N m).

        The force and moment the support applies to the structure, i.e. minus the nodal
        balance of the other loads; zero for a free structure in equilibrium.
        """
        return -self._node_balance(x, u)[self.root]

    def stripped(self) -> "System":
        """The same structure without gravity, loads and aerodynamics (free-vibration modes)."""
        ac = replace(self.aircraft, loads=(), gravity=np.zeros(3), aero=Aerodynamics(), engines=())
        return System(ac, boundary=self.boundary)
