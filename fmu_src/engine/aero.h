/* Aerodynamic terms of the aircraft DAE: strip loads (seed Eqs. 17-27) with Peters inflow,
 * slender-body fuselage loads (seed Eq. 28), rigid lifting surfaces, apparent mass and the
 * inflow equations, with their analytic Jacobians.
 *
 * This module mirrors flexbeam/aero/coupling.py (class AeroCoupling) array for array: every
 * output has the shape, order (C order, row-major) and meaning of the Python method's array of
 * the same name, and equals it to rounding.  The data come from flexbeam/engine/aero_data.py
 * ("aero.*" arrays); the C code makes no modelling choices.  C99, libc and libm only.
 *
 * Sizes used below (all in fb_aero after init):
 *   E   = n_elements          elements of the mesh
 *   nd  = n_dir               inertial axes carried as direction states (0, 1 or 3)
 *   nz  = 12 + 3 nd           width of an element average z = [F, M, V, Omega, d_1..d_nd]
 *   ns  = n_strips            strip elements (strip_elems[i] is the element of strip i)
 *   nf  = n_fus               fuselage elements,  nr = n_rigid  rigid surfaces
 *   N   = n_inflow            Peters states per strip (0: quasi-steady aerodynamics)
 *   nc  = n_controls,  nu = n_u
 *   ncol = 6 + 3 nd           rate columns [Vdot, Omegadot, d_1dot..d_nddot] of a strip element
 *
 * Inputs:
 *   z    (E, nz)   element averages (ya + yb)/2 of the intrinsic unknowns, element mid frame:
 *                  columns 0:6 forces/moments (unused here), 6:9 V (m/s), 9:12 Omega (rad/s),
 *                  12 + 3k .. 15 + 3k the inertial axis d_k measured in the element frame.
 *   u    (nu)      the System's input vector: density (kg/m^3), uniform inertial wind (m/s),
 *                  controls (rad), ..., per-station inertial winds (3 per station: strips,
 *                  then fuselage elements, then rigid surfaces).
 *   lam  (ns, N)   inflow states (m/s); may be NULL when N = 0.
 * The wind reaches a local frame as w_B = sum_k w_k d_k, so it needs nd = 3: a nonzero wind
 * (uniform or station) with nd != 3 returns FB_ERR_INPUT with a message (Python raises
 * ValueError there).
 *
 * msg: a buffer of FB_MSG_LEN chars for an error message (may be NULL in the evaluation
 * functions, not in fb_aero_init).
 * Every Jacobian output pointer may be NULL ("not wanted").  Outputs are overwritten (the
 * functions zero them first), never accumulated into.  No function allocates memory.
 */
#ifndef FB_AERO_H
#define FB_AERO_H

#include "fb_dae.h"
#include "fb_data.h"

/* Most gust-lag states per strip the engine carries (Kuessner: 3). */
#define FB_GUST_MAX 8

/* Constant data of n strips (flexbeam.aero.strip.StripParams), host frame. */
typedef struct fb_strips {
    int n;
    double *R;            /* (n, 3, 3): columns a1 (span), a2 (to the leading edge), a3 in host frame */
    double *b;            /* (n) semichord, m */
    double *r_mc, *r_ac;  /* (n, 3) reference point -> mid-chord / aerodynamic centre, host frame, m */
    double *Cl0, *Cla, *Cd0, *Cm0, *Cma, *Cld, *Cmd, *Cdd2, *gain; /* (n) */
    int *ctrl;            /* (n) control index, -1 none */
    /* airfoil tables (flexbeam/aero/airfoils.py): strip i uses table itab[i] (-1: the linear
     * model); table k has points tab_off[k] .. tab_off[k+1]-1 of tab_alpha (rad), tab_y and
     * tab_m (per point Cl, Cd, Cm and their Hermite node slopes, 1/rad); periodic over -pi..pi
     * if tab_periodic[k], else linear beyond its ends. */
    int *itab;            /* (n) */
    int n_tab;
    int *tab_off;         /* (n_tab + 1) */
    int *tab_periodic;    /* (n_tab) */
    double *tab_alpha;    /* (n_pts) */
    double *tab_y, *tab_m; /* (n_pts, 3) */
} fb_strips;

typedef struct fb_aero {
    int present;          /* 0: no aerodynamics (every function then returns zeros / does nothing) */
    int n_elements, n_nodes, n_dir, nz, n_inflow, n_u, n_controls;
    int u_density, u_wind, u_controls, n_stations, u_station_wind;
    int station_strips, station_fus, station_rigid;
    fb_strips strips;     /* host: element mid frame */
    int *strip_elems;     /* (ns) */
    fb_strips rigid;      /* host: node frame, loads per unit span */
    int *rigid_nodes;     /* (nr) */
    double *rigid_span;   /* (nr) m */
    int n_fus;
    int *fus_elems;       /* (nf) */
    double *fus_radius, *fus_dradius, *fus_cdf, *fus_cdp; /* (nf) */
    double *inflow_A;     /* (N, N) Peters A (dimensionless) */
    double *inflow_b;     /* (N) weights: lambda_0 = (1/2) b . lambda */
    double *inflow_c;     /* (N) forcing vector */
    void *block;          /* the one allocation holding every array above */
    /* (added with the Kuessner gust model, flexbeam/aero/gust.py: optional "aero.n_gust",
     * "aero.gust_A", "aero.gust_beta"; n_gust = 0 without them) */
    int n_gust;                     /* gust-lag states per strip (0: the gust acts at once) */
    double gust_A[FB_GUST_MAX];     /* weights A_i of psi(s) = 1 - sum A_i exp(-beta_i s) */
    double gust_beta[FB_GUST_MAX];  /* rates beta_i per semichord travelled */
    double gust_direct;             /* 1 - sum A_i */
    /* (added with dynamic stall, flexbeam/aero/stall.py: optional "aero.n_stall" and the arrays
     * below; n_stall = 0 without them) */
    int n_stall;          /* states per strip with the model (2: alpha_F, f), 0: no dynamic stall */
    int n_bl;             /* strips with the model */
    int *stall_strips;    /* (n_bl) their strip indices, increasing */
    int *stall_of_strip;  /* (ns) index into stall_strips of each strip, -1 without the model */
    double *stall_Tp, *stall_Tf, *stall_alpha0; /* (n_bl) time constants (semichords), zero-lift angle (rad) */
    double *stall_K1, *stall_K2; /* (n_bl) centre-of-pressure coefficients of the dynamic moment */
    int *tab_sep;         /* (n_tab) 1: the strip table k has separation data */
    double *sep_y, *sep_m; /* (n_pts, 3) f_st, Cl_fs, 0 at the strip tables' angles and their slopes */
} fb_aero;

/* Read the "aero.*" arrays of d.  n_elements and elem_width (= nz) must equal the data's.
 * 0, or FB_ERR_DATA / FB_ERR_MEMORY with a message (FB_MSG_LEN) in msg.  With aero.present = 0
 * (or absent) the struct is valid and empty.  Call fb_aero_free afterwards in every case. */
int fb_aero_init(fb_aero *a, const fb_data *d, int n_elements, int elem_width, char *msg);
void fb_aero_free(fb_aero *a);
/* sizeof(fb_aero), for bindings that allocate the struct themselves (ctypes). */
size_t fb_aero_size(void);

/* Optional Jacobian outputs of fb_aero_element_loads (each NULL = not wanted). */
typedef struct fb_aero_loads_jac {
    double *dz;           /* (E, 6, nz)  d ext / d z */
    double *dlam;         /* (ns, 6, N)  d ext[strip_elems[i]] / d lam[i]   (only if N > 0) */
    double *drho;         /* (E, 6)      d ext / d density */
    double *dwind;        /* (E, 6, 3)   d ext / d uniform inertial wind (zero unless nd = 3) */
    double *dctrl;        /* (E, 6, nc)  d ext / d controls */
    double *strip_dwind;  /* (ns, 6, 3)  strip part of dwind (d / d station wind of strip i), nd = 3 */
    double *fus_dwind;    /* (nf, 6, 3)  fuselage part of dwind (d / d station wind), nd = 3 */
} fb_aero_loads_jac;

/* AeroCoupling.element_loads: distributed aerodynamic loads ext (E, 6) = [f; m] per unit
 * length, element mid frame, at the element reference line (strips and fuselage; zero rows
 * elsewhere).  jac may be NULL.  0 or FB_ERR_INPUT (wind without 3 axes), message in msg. */
int fb_aero_element_loads(const fb_aero *a, const double *z, const double *u, const double *lam,
                          double *ext, const fb_aero_loads_jac *jac, char *msg);

/* AeroCoupling.element_rate: apparent-mass loads of the strip elements per unit rate of their
 * averages [Vdot, Omegadot, d_kdot]: out (ns, 6, ncol), element frame, N/m per unit rate
 * (all zero when N = 0).  These enter dR/dxdot. */
void fb_aero_element_rate(const fb_aero *a, const double *u, double *out);

/* AeroCoupling.inflow_rate_rows: rate part -c (-v3' + (b/2) omega1') of the inflow equations on
 * the strip element's averaged rates: out (ns, N, ncol).  Nothing when N = 0. */
void fb_aero_inflow_rate_rows(const fb_aero *a, const double *u, double *out);

/* AeroCoupling.inflow_f: non-rate part (V_T / b) lambda of the inflow equations, r (ns, N),
 * m/s^2.  Optional: dz (ns, N, nz) with respect to the strip element's z, dlam (ns, N, N),
 * dwind (ns, N, 3) with respect to the uniform wind (= the station wind of strip i).
 * Requires N > 0 (returns 0 and does nothing otherwise).  0 or FB_ERR_INPUT. */
int fb_aero_inflow_f(const fb_aero *a, const double *z, const double *u, const double *lam,
                     double *r, double *dz, double *dlam, double *dwind, char *msg);

/* Optional Jacobian outputs of fb_aero_node_loads (each NULL = not wanted). */
typedef struct fb_aero_node_jac {
    double *dY;           /* (nr, 6, 6)      d loads / d [V; Omega] of the node */
    double *dD;           /* (nr, 6, nd, 3)  d loads / d D of the node (zero unless nd = 3) */
    double *drho;         /* (nr, 6) */
    double *dwind;        /* (nr, 6, 3)      d / d uniform wind (= station wind of surface i) */
    double *dctrl;        /* (nr, 6, nc) */
} fb_aero_node_jac;

/* AeroCoupling.node_loads: rigid-surface loads [f; m] (nr, 6) at their nodes, node frame,
 * N and N m (per-span loads times span).  V, W (n_nodes, 3) node velocities (m/s) and angular
 * velocities (rad/s), D (n_nodes, nd, 3) the inertial axes in node frames (n_nodes = a->n_nodes,
 * the mesh's); only the rows rigid_nodes[i] are read.  0 or FB_ERR_INPUT. */
int fb_aero_node_loads(const fb_aero *a, const double *V, const double *W, const double *D,
                       const double *u, double *loads, const fb_aero_node_jac *jac, char *msg);

/* ---- Kuessner gust-lag states (flexbeam.aero.gust; additions, n_gust > 0 only) ----
 * g (ns, ng): the gust-lag states of the strips (m/s).  With n_gust > 0 the strips see the
 * effective wind of AeroCoupling.strip_wind (the gust normalwash w_g along a3 replaced by
 * direct w_g + sum A_i g_i), their rate terms the uniform wind only (AeroCoupling._rate_wind);
 * the functions above then need g: use the _g variants (the plain ones refuse with n_gust > 0). */

/* fb_aero_element_loads with the gust-lag states g (may be NULL when n_gust = 0) and
 * dgust (ns, 6, ng) d ext[strip_elems[i]] / d g[i] (may be NULL). */
int fb_aero_element_loads_g(const fb_aero *a, const double *z, const double *u, const double *lam,
                            const double *g, double *ext, const fb_aero_loads_jac *jac, double *dgust,
                            char *msg);

/* fb_aero_inflow_f with g; dwind (ns, N, 3) is d / d uniform wind, dstation (ns, N, 3) d / d the
 * strip's own station wind, dgust (ns, N, ng) d / d g (each may be NULL). */
int fb_aero_inflow_f_g(const fb_aero *a, const double *z, const double *u, const double *lam,
                       const double *g, double *r, double *dz, double *dlam, double *dwind,
                       double *dstation, double *dgust, char *msg);

/* AeroCoupling.gust_f: non-rate part beta_i (V_T / b) (g_i - w_g) of the gust-lag equations,
 * r (ns, ng).  Optional dz (ns, ng, nz), dg (ns, ng, ng), dwind, dstation (ns, ng, 3).
 * Nothing when n_gust = 0.  0 or FB_ERR_INPUT. */
int fb_aero_gust_f(const fb_aero *a, const double *z, const double *u, const double *g, double *r,
                   double *dz, double *dg, double *dwind, double *dstation, char *msg);

/* ---- Angles of attack for the validity monitoring (flexbeam.aero.validity; additions) ----
 * AeroCoupling.strip_angles: the angle of attack alpha (ns) of every strip, rad, as its loads
 * see it (flexbeam.aero.strip.strip_alpha: effective wind, inflow, pitch rate), in (-pi, pi];
 * g may be NULL when n_gust = 0.  AeroCoupling.rigid_angles: the quasi-steady angle (nr) of
 * every rigid surface (V, W, D as fb_aero_node_loads).  0 or FB_ERR_INPUT (message in msg). */
int fb_aero_strip_angles(const fb_aero *a, const double *z, const double *u, const double *lam, const double *g,
                         double *alpha, char *msg);
int fb_aero_rigid_angles(const fb_aero *a, const double *V, const double *W, const double *D, const double *u,
                         double *alpha, char *msg);

/* ---- Dynamic stall (flexbeam.aero.stall; additions, n_stall > 0 only) ----
 * s (n_bl, 2): the states (alpha_F rad, f) of the strips stall_strips[j], in the layout's order.
 * The strips with the model lift with Cl_dyn = Cl_st + (Cl_inv - Cl_fs) (f - f_st) in place of the
 * table's Cl and add Cl_dyn h(f) - Cl_st h(f_st) to its Cm (Cl_inv = Cl_a (alpha - alpha_0),
 * h(f) = K1 (1 - f) + K2 sin(pi f^2), K1 and K2 fitted to the table by Python); with n_stall > 0
 * the element-load functions above need s: use
 * fb_aero_element_loads_s (the others refuse with FB_ERR_INPUT). */

/* fb_aero_element_loads_g with the stall states s (may be NULL when n_stall = 0) and dstall
 * (n_bl, 6, 2): d ext[strip_elems[stall_strips[j]]] / d s[j] (may be NULL). */
int fb_aero_element_loads_s(const fb_aero *a, const double *z, const double *u, const double *lam,
                            const double *g, const double *s, double *ext, const fb_aero_loads_jac *jac,
                            double *dgust, double *dstall, char *msg);

/* AeroCoupling.stall_f: non-rate part of the dynamic-stall equations, r (n_bl, 2), 1/s and rad/s:
 *   (U / (b T_p)) wrap(alpha_F - alpha_E),  (U / (b T_f)) (f - f_st(alpha_F)).
 * Optional: dz (n_bl, 2, nz) on the strip element's z, dlam (n_bl, 2, N), dgust (n_bl, 2, ng),
 * ds (n_bl, 2, 2), dwind and dstation (n_bl, 2, 3; zero unless nd = 3).  Nothing when
 * n_stall = 0.  0 or FB_ERR_INPUT. */
int fb_aero_stall_f(const fb_aero *a, const double *z, const double *u, const double *lam, const double *g,
                    const double *s, double *r, double *dz, double *dlam, double *dgust, double *ds,
                    double *dwind, double *dstation, char *msg);

/* ---- Lifting line (flexbeam.aero.lifting_line; additions) ----
 * ll (ns, 5): the strips' lifting-line unknowns [Gamma (m^2/s), w (3, m/s, host frame: the
 * induced velocity at the quarter chord), nu (m/s along a3: its three-quarter-chord excess)],
 * NULL for strip theory.  w adds to each strip's effective wind (so its loads, Peters inflow, the
 * gust lag, stall and the angle see it) and nu to its three-quarter-chord normalwash (its angle
 * of attack, not its flow direction).  dll outputs: derivatives on [w (3), nu] (4 columns) per
 * row; the functions above are these with ll = NULL. */
#define FB_LL_UNKNOWNS 5

int fb_aero_element_loads_ll(const fb_aero *a, const double *z, const double *u, const double *lam,
                             const double *g, const double *s, const double *ll, double *ext,
                             const fb_aero_loads_jac *jac, double *dgust, double *dstall, double *dll, double *circ,
                             char *msg);
/* dll (ns, 6, 4); circ (ns, may be NULL): each strip's circulation Gamma_KJ
 * (fb_aero_circulation_f's, from the same evaluation). */
int fb_aero_inflow_f_ll(const fb_aero *a, const double *z, const double *u, const double *lam,
                        const double *g, const double *ll, double *r, double *dz, double *dlam, double *dwind,
                        double *dstation, double *dgust, double *dll, char *msg);
/* dll (ns, N, 4). */
int fb_aero_gust_f_ll(const fb_aero *a, const double *z, const double *u, const double *g, const double *ll,
                      double *r, double *dz, double *dg, double *dwind, double *dstation, double *dll, char *msg);
/* dll (ns, ng, 4). */
int fb_aero_stall_f_ll(const fb_aero *a, const double *z, const double *u, const double *lam, const double *g,
                       const double *s, const double *ll, double *r, double *dz, double *dlam, double *dgust,
                       double *ds, double *dwind, double *dstation, double *dll, char *msg);
/* dll (n_bl, 2, 4). */
int fb_aero_strip_angles_ll(const fb_aero *a, const double *z, const double *u, const double *lam, const double *g,
                            const double *ll, double *alpha, char *msg);

/* AeroCoupling.circulation_f: r (ns) = Gamma - Gamma_KJ, the strip's circulation
 * (flexbeam.aero.strip.strip_circulation: b (cl V_T - Cl_a (v3 + lambda_0 - omega1 b/2 - nu)) for
 * the linear model, b U Cl(alpha) with tables).  Optional: dz (ns, nz), dlam (ns, N), dgust
 * (ns, ng), dstall (ns, 2; zero on strips without dynamic stall), dll (ns, 5) on [Gamma, w, nu],
 * dwind and dstation (ns, 3), dctrl (ns, nc).  Nothing with ll = NULL.  0 or FB_ERR_INPUT. */
int fb_aero_circulation_f(const fb_aero *a, const double *z, const double *u, const double *lam, const double *g,
                          const double *s, const double *ll, double *r, double *dz, double *dlam, double *dgust,
                          double *dstall, double *dll, double *dwind, double *dstation, double *dctrl, char *msg);

/* AeroCoupling.inflow_ll_rate_rows: the inflow equations' rate part on [w', nu'], out (ns, N, 4)
 * = -c [a3 (host), 1]; constant.  Nothing when N = 0. */
void fb_aero_inflow_ll_rate_rows(const fb_aero *a, double *out);

#endif
