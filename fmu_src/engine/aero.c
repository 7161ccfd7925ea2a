/* Aerodynamic terms of the aircraft DAE (see aero.h): a line-by-line mirror of
 * flexbeam/aero/strip.py, fuselage.py and coupling.py (AeroCoupling). */
#include "aero.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FB_PI 3.14159265358979323846
/* Columns of the strip-local derivatives: (v2, v3, omega1, lambda_0, delta, nu) (strip.N_LOCAL). */
#define FB_LOCAL 6

/* ------------------------------------------------------------------ small helpers */

static void cross3(const double *a, const double *b, double *out)
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

static void skew3(const double *r, double S[3][3])
{
    S[0][0] = 0.0;   S[0][1] = -r[2]; S[0][2] = r[1];
    S[1][0] = r[2];  S[1][1] = 0.0;   S[1][2] = -r[0];
    S[2][0] = -r[1]; S[2][1] = r[0];  S[2][2] = 0.0;
}

static void zero(double *p, size_t n)
{
    if (p) memset(p, 0, n * sizeof *p);
}

/* ------------------------------------------------------------------ init / free */

typedef struct reader {
    const fb_data *d;
    char *msg;
    int rc;
    char *pool;           /* destination block (NULL: sizing pass) */
    size_t used;
} reader;

static void *take(reader *r, size_t bytes)
{
    size_t at = (r->used + 7) & ~(size_t)7;
    r->used = at + bytes;
    return r->pool ? (void *)(r->pool + at) : NULL;
}

static int rd_int(reader *r, const char *name, int *out)
{
    if (r->rc) return 0;
    if (fb_data_int(r->d, name, out, r->msg) != 0) r->rc = FB_ERR_DATA;
    return *out;
}

static double *rd_f64(reader *r, const char *name, int64_t n)
{
    if (r->rc) return NULL;
    const double *src = fb_data_f64(r->d, name, n, r->msg);
    if (!src) { r->rc = FB_ERR_DATA; return NULL; }
    double *dst = take(r, (size_t)n * sizeof(double));
    if (dst && n > 0) memcpy(dst, src, (size_t)n * sizeof(double));
    return dst;
}

static int *rd_idx(reader *r, const char *name, int64_t n, int lo, int hi)
{
    if (r->rc) return NULL;
    const int32_t *src = fb_data_i32(r->d, name, n, r->msg);
    if (!src) { r->rc = FB_ERR_DATA; return NULL; }
    for (int64_t i = 0; i < n; i++) {
        if (src[i] < lo || src[i] >= hi) {
            snprintf(r->msg, FB_MSG_LEN, "model array '%s'[%lld] = %d is outside [%d, %d)", name, (long long)i,
                     (int)src[i], lo, hi);
            r->rc = FB_ERR_DATA;
            return NULL;
        }
    }
    int *dst = take(r, (size_t)n * sizeof(int));
    if (dst)
        for (int64_t i = 0; i < n; i++) dst[i] = (int)src[i];
    return dst;
}

static int count_of(reader *r, const char *name)
{
    if (r->rc) return 0;
    const fb_entry *e = fb_data_get(r->d, name);
    if (!e || e->ndim < 1) {
        snprintf(r->msg, FB_MSG_LEN, "model array '%s' is missing or not an array (write it with "
                 "flexbeam.engine.aero_data.aero_arrays)", name);
        r->rc = FB_ERR_DATA;
        return 0;
    }
    return (int)e->shape[0];
}

static void rd_strips(reader *r, const char *prefix, fb_strips *s, int n, int n_controls)
{
    char name[FB_NAME_LEN];
#define RD(field, width) \
    snprintf(name, sizeof name, "%s.%s", prefix, #field); \
    s->field = rd_f64(r, name, (int64_t)n * (width));
    s->n = n;
    RD(R, 9) RD(b, 1) RD(r_mc, 3) RD(r_ac, 3) RD(Cl0, 1) RD(Cla, 1) RD(Cd0, 1) RD(Cm0, 1) RD(Cma, 1)
    RD(Cld, 1) RD(Cmd, 1) RD(Cdd2, 1) RD(gain, 1)
#undef RD
    snprintf(name, sizeof name, "%s.ctrl", prefix);
    s->ctrl = rd_idx(r, name, n, -1, n_controls);
    snprintf(name, sizeof name, "%s.tab_periodic", prefix);
    s->n_tab = count_of(r, name);
    s->tab_periodic = rd_idx(r, name, s->n_tab, 0, 2);
    snprintf(name, sizeof name, "%s.tab_alpha", prefix);
    int n_pts = count_of(r, name);
    s->tab_alpha = rd_f64(r, name, n_pts);
    snprintf(name, sizeof name, "%s.tab_y", prefix);
    s->tab_y = rd_f64(r, name, (int64_t)n_pts * 3);
    snprintf(name, sizeof name, "%s.tab_m", prefix);
    s->tab_m = rd_f64(r, name, (int64_t)n_pts * 3);
    snprintf(name, sizeof name, "%s.tab_off", prefix);
    s->tab_off = rd_idx(r, name, (int64_t)s->n_tab + 1, 0, n_pts + 1);
    snprintf(name, sizeof name, "%s.itab", prefix);
    s->itab = rd_idx(r, name, n, -1, s->n_tab);
}

/* ------------------------------------------------------------------ airfoil tables (airfoils.py) */

/* Cl, Cd, Cm of table k at alpha and their slopes: the monotone C1 cubic Hermite interpolant of
 * AirfoilTable.evaluate (periodic tables wrap, others extend linearly with their end slopes).
 * Y, M: the values and node slopes (n_pts, 3) at the tables' points (P->tab_y, P->tab_m, or the
 * separation data of dynamic stall). */
static void table_eval(const fb_strips *P, int k, const double *Y, const double *M, double a, double val[3],
                       double der[3])
{
    const int o = P->tab_off[k], np_ = P->tab_off[k + 1] - o;
    const double *x = P->tab_alpha + o, *y = Y + 3 * o, *m = M + 3 * o;
    const double lo = x[0], hi = x[np_ - 1];
    const double two_pi = 6.283185307179586;
    if (P->tab_periodic[k]) a -= two_pi * floor((a - lo) / two_pi);
    if (!P->tab_periodic[k] && (a < lo || a > hi)) {
        const int j = a < lo ? 0 : np_ - 1;
        for (int c = 0; c < 3; c++) {
            der[c] = m[3 * j + c];
            val[c] = y[3 * j + c] + der[c] * (a - x[j]);
        }
        return;
    }
    int j = 0, top = np_ - 2; /* the interval [x[j], x[j+1]] holding a (searchsorted right - 1) */
    while (j < top) {
        int mid = (j + top + 1) / 2;
        if (x[mid] <= a) j = mid; else top = mid - 1;
    }
    const double h = x[j + 1] - x[j], t = (a - x[j]) / h, t2 = t * t, t3 = t2 * t;
    for (int c = 0; c < 3; c++) {
        const double y0 = y[3 * j + c], y1 = y[3 * (j + 1) + c];
        const double m0 = m[3 * j + c] * h, m1 = m[3 * (j + 1) + c] * h;
        val[c] = (2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * y1 + (t3 - t2) * m1;
        der[c] = ((6 * t2 - 6 * t) * y0 + (3 * t2 - 4 * t + 1) * m0 + (-6 * t2 + 6 * t) * y1
                  + (3 * t2 - 2 * t) * m1) / h;
    }
}

/* The dynamic-stall inputs of one strip's loads (flexbeam.aero.stall.dynamic_lift). */
typedef struct stall_in {
    const double *sep_y, *sep_m;  /* separation data (f_st, Cl_fs) at the table's points */
    double alpha0;                /* zero-lift angle, rad */
    double K1, K2;                /* centre-of-pressure coefficients of the moment term */
    double f;                     /* separation state */
} stall_in;

/* Strip i's dynamic-stall inputs from the stall states s (2 per stall strip): its stall strip
 * index, -1 without the model (then *st is untouched). */
static int stall_inputs(const fb_aero *a, int i, const double *s, stall_in *st)
{
    const int jb = a->n_stall ? a->stall_of_strip[i] : -1;
    if (jb >= 0) {
        st->sep_y = a->sep_y;
        st->sep_m = a->sep_m;
        st->alpha0 = a->stall_alpha0[jb];
        st->K1 = a->stall_K1[jb];
        st->K2 = a->stall_K2[jb];
        st->f = s[2 * (size_t)jb + 1];
    }
    return jb;
}

/* Strip i's mean inflow lambda_0 = (1/2) sum_k b_k lambda_k (0 when quasi-steady). */
static double inflow_mean(const fb_aero *a, const double *lam, int i)
{
    const int N = a->n_inflow;
    double acc = 0.0;
    for (int k = 0; k < N; k++) acc += lam[(size_t)i * N + k] * a->inflow_b[k];
    return 0.5 * acc;
}

/* The circulation of a strip's lift (flexbeam.aero.strip.strip_circulation) and its derivatives on
 * the local (v2, v3, w1, lam0, delta, nu) and on the separation state f. */
typedef struct strip_circ {
    double gamma, dloc[FB_LOCAL], df;
} strip_circ;

/* Table loads per unit density fa (a frame) of strip i and d fa / d(v2, v3, w1, lam0, delta, nu):
 * flexbeam.aero.strip._table_loads; with st (dynamic stall) the lift Cl_dyn, the moment Cm_dyn
 * (flexbeam.aero.stall.dynamic_lift, dynamic_moment) and dfl = d fa / d f; the circulation b U Cl
 * into C (may be NULL).  nu: the lifting line's three-quarter-chord excess (0 without). */
static void table_loads(const fb_strips *P, int i, double v2, double v3, double w1, double lam0, double delta,
                        double nu, const stall_in *st, double fa[6], double d[6][FB_LOCAL], double dfl[6],
                        strip_circ *C)
{
    const double b = P->b[i], Cla = P->Cla[i];
    const double q = v3 + lam0, w = q - w1 * b / 2 - nu;
    const double alpha = atan2(-w, v2), U = sqrt(v2 * v2 + q * q);
    double val[3], der[3];
    table_eval(P, P->itab[i], P->tab_y, P->tab_m, alpha, val, der);
    double dCl_df = 0.0, dCm_df = 0.0;
    if (st) {
        /* Beddoes-Leishman lift about the static state: Cl_st + (Cl_inv - Cl_fs) (f - f_st) */
        double sv[3], sd[3];
        table_eval(P, P->itab[i], st->sep_y, st->sep_m, alpha, sv, sd);
        const double f = st->f, fst = sv[0], dfst = sd[0], clfs = sv[1], dclfs = sd[1];
        const double gap = Cla * (alpha - st->alpha0) - clfs; /* Cl_inv - Cl_fs */
        const double clst = val[0], dclst = der[0];
        val[0] = clst + gap * (f - fst);
        der[0] = dclst + (Cla - dclfs) * (f - fst) - gap * dfst;
        dCl_df = gap;
        /* and the moment of the Kirchhoff centre of pressure: Cl_dyn h(f) - Cl_st h(f_st),
         * h(f) = K1 (1 - f) + K2 sin(pi f^2) */
        const double K1 = st->K1, K2 = st->K2;
        const double h = K1 * (1 - f) + K2 * sin(FB_PI * f * f);
        const double dh = -K1 + 2 * FB_PI * f * K2 * cos(FB_PI * f * f);
        const double hs = K1 * (1 - fst) + K2 * sin(FB_PI * fst * fst);
        const double dhs = -K1 + 2 * FB_PI * fst * K2 * cos(FB_PI * fst * fst);
        val[2] += val[0] * h - clst * hs;
        der[2] += der[0] * h - dclst * hs - clst * dhs * dfst;
        dCm_df = dCl_df * h + val[0] * dh;
    }
    const double Cld = P->Cld[i], Cdd2 = P->Cdd2[i], Cmd = P->Cmd[i];
    const double Cl = val[0] + Cld * delta, Cd = val[1] + Cdd2 * delta * delta, Cm = val[2] + Cmd * delta;
    const double c2 = 2 * b * b;
    for (int r = 0; r < 6; r++) fa[r] = 0.0;
    fa[1] = b * U * (-Cl * q - Cd * v2);
    fa[2] = b * U * (Cl * v2 - Cd * q);
    fa[3] = c2 * (Cm * U * U - b * Cla / 8 * v2 * w1);
    const double Us = U != 0.0 ? U : 1.0;
    double r2 = v2 * v2 + w * w;
    if (r2 == 0.0) r2 = 1.0;
    const double e_v2[FB_LOCAL] = {1, 0, 0, 0, 0, 0}, e_w1[FB_LOCAL] = {0, 0, 1, 0, 0, 0};
    const double e_dl[FB_LOCAL] = {0, 0, 0, 0, 1, 0};
    const double dq[FB_LOCAL] = {0, 1, 0, 1, 0, 0}, dw[FB_LOCAL] = {0, 1, -b / 2, 1, 0, -1};
    if (C) {
        C->gamma = b * U * Cl;
        C->df = b * U * dCl_df;
    }
    for (int c = 0; c < FB_LOCAL; c++) {
        const double da = (w / r2) * e_v2[c] - (v2 / r2) * dw[c];
        const double dU = (v2 / Us) * e_v2[c] + (q / Us) * dq[c];
        const double dCl = der[0] * da + Cld * e_dl[c];
        const double dCd = der[1] * da + 2 * Cdd2 * delta * e_dl[c];
        const double dCm = der[2] * da + Cmd * e_dl[c];
        for (int r = 0; r < 6; r++) d[r][c] = 0.0;
        d[1][c] = b * (dU * (-Cl * q - Cd * v2) + U * (-dCl * q - Cl * dq[c] - dCd * v2 - Cd * e_v2[c]));
        d[2][c] = b * (dU * (Cl * v2 - Cd * q) + U * (dCl * v2 + Cl * e_v2[c] - dCd * q - Cd * dq[c]));
        d[3][c] = c2 * (dCm * U * U + 2 * Cm * U * dU - b * Cla / 8 * (w1 * e_v2[c] + v2 * e_w1[c]));
        if (C) C->dloc[c] = b * (dU * Cl + U * dCl);
    }
    for (int r = 0; r < 6; r++) dfl[r] = 0.0;
    dfl[1] = -b * U * q * dCl_df;
    dfl[2] = b * U * v2 * dCl_df;
    dfl[3] = c2 * U * U * dCm_df;
}

/* One pass over the data: sizes the block (pool NULL) or fills it. */
static void rd_all(reader *r, fb_aero *a)
{
    int ns = count_of(r, "aero.strip_elems");
    int nr = count_of(r, "aero.rigid_nodes");
    int nf = count_of(r, "aero.fus_elems");
    int N = a->n_inflow;
    a->strip_elems = rd_idx(r, "aero.strip_elems", ns, 0, a->n_elements);
    rd_strips(r, "aero.strip", &a->strips, ns, a->n_controls);
    a->rigid_nodes = rd_idx(r, "aero.rigid_nodes", nr, 0, a->n_nodes);
    a->rigid_span = rd_f64(r, "aero.rigid_span", nr);
    rd_strips(r, "aero.rigid", &a->rigid, nr, a->n_controls);
    a->n_fus = nf;
    a->fus_elems = rd_idx(r, "aero.fus_elems", nf, 0, a->n_elements);
    a->fus_radius = rd_f64(r, "aero.fus_radius", nf);
    a->fus_dradius = rd_f64(r, "aero.fus_dradius", nf);
    a->fus_cdf = rd_f64(r, "aero.fus_cdf", nf);
    a->fus_cdp = rd_f64(r, "aero.fus_cdp", nf);
    a->inflow_A = rd_f64(r, "aero.inflow_A", (int64_t)N * N);
    a->inflow_b = rd_f64(r, "aero.inflow_b", N);
    a->inflow_c = rd_f64(r, "aero.inflow_c", N);
    if (a->n_stall && !r->rc) {
        /* dynamic stall (flexbeam.aero.stall): its strips, constants and separation data */
        const int nb = count_of(r, "aero.stall_strips");
        const int n_pts = count_of(r, "aero.strip.tab_alpha");
        a->n_bl = nb;
        a->stall_strips = rd_idx(r, "aero.stall_strips", nb, 0, ns);
        a->stall_Tp = rd_f64(r, "aero.stall_Tp", nb);
        a->stall_Tf = rd_f64(r, "aero.stall_Tf", nb);
        a->stall_alpha0 = rd_f64(r, "aero.stall_alpha0", nb);
        a->stall_K1 = rd_f64(r, "aero.stall_K1", nb);
        a->stall_K2 = rd_f64(r, "aero.stall_K2", nb);
        a->tab_sep = rd_idx(r, "aero.strip.tab_sep", a->strips.n_tab, 0, 2);
        a->sep_y = rd_f64(r, "aero.strip.sep_y", (int64_t)n_pts * 3);
        a->sep_m = rd_f64(r, "aero.strip.sep_m", (int64_t)n_pts * 3);
        a->stall_of_strip = take(r, (size_t)ns * sizeof(int));
        if (a->stall_of_strip && a->stall_strips) {
            for (int i = 0; i < ns; i++) a->stall_of_strip[i] = -1;
            for (int j = 0; j < nb; j++) a->stall_of_strip[a->stall_strips[j]] = j;
        }
    }
}

/* The dynamic-stall data are consistent: strips increasing, each with a table that has
 * separation data, positive time constants, and inflow states (the model needs them). */
static int check_stall(const fb_aero *a, char *msg)
{
    if (a->n_stall != 2 || a->n_inflow == 0) {
        snprintf(msg, FB_MSG_LEN, "aero data have %d dynamic-stall states per strip with %d inflow states (the "
                 "model has 2 and needs the unsteady strips)", a->n_stall, a->n_inflow);
        return FB_ERR_DATA;
    }
    for (int j = 0; j < a->n_bl; j++) {
        const int i = a->stall_strips[j], k = a->strips.itab[i];
        if ((j && i <= a->stall_strips[j - 1]) || k < 0 || !a->tab_sep[k] || !(a->stall_Tp[j] > 0.0)
            || !(a->stall_Tf[j] > 0.0)) {
            snprintf(msg, FB_MSG_LEN, "aero dynamic-stall data are inconsistent at entry %d (strip %d, table %d): "
                     "strips must increase, use a table with separation data, and have positive time constants; "
                     "rebuild them with flexbeam.engine.aero_data", j, i, k);
            return FB_ERR_DATA;
        }
    }
    return FB_OK;
}

int fb_aero_init(fb_aero *a, const fb_data *d, int n_elements, int elem_width, char *msg)
{
    memset(a, 0, sizeof *a);
    msg[0] = '\0';
    /* without aerodynamics the evaluation functions still zero their outputs of the model's size */
    a->n_elements = n_elements;
    a->nz = elem_width;
    a->n_dir = (elem_width - 12) / 3;
    if (!fb_data_get(d, "aero.present")) return FB_OK;
    reader r = {d, msg, 0, NULL, 0};
    if (!rd_int(&r, "aero.present", &a->present)) return r.rc;
    rd_int(&r, "aero.n_elements", &a->n_elements);
    rd_int(&r, "aero.n_nodes", &a->n_nodes);
    rd_int(&r, "aero.n_dir", &a->n_dir);
    rd_int(&r, "aero.n_inflow", &a->n_inflow);
    rd_int(&r, "aero.n_u", &a->n_u);
    rd_int(&r, "aero.n_controls", &a->n_controls);
    rd_int(&r, "aero.u_density", &a->u_density);
    rd_int(&r, "aero.u_wind", &a->u_wind);
    rd_int(&r, "aero.u_controls", &a->u_controls);
    rd_int(&r, "aero.n_stations", &a->n_stations);
    rd_int(&r, "aero.u_station_wind", &a->u_station_wind);
    rd_int(&r, "aero.station_strips", &a->station_strips);
    rd_int(&r, "aero.station_fus", &a->station_fus);
    rd_int(&r, "aero.station_rigid", &a->station_rigid);
    if (r.rc) return r.rc;
    if (fb_data_get(d, "aero.n_gust")) {
        /* Kuessner gust-lag states (flexbeam.aero.gust): optional, small, held in the struct */
        rd_int(&r, "aero.n_gust", &a->n_gust);
        if (r.rc) return r.rc;
        if (a->n_gust < 0 || a->n_gust > FB_GUST_MAX || (a->n_gust && a->n_dir != 3)) {
            snprintf(msg, FB_MSG_LEN, "aero data have %d gust-lag states per strip with %d inertial axes "
                     "(at most %d, and they need the three inertial axes)", a->n_gust, a->n_dir, FB_GUST_MAX);
            return FB_ERR_DATA;
        }
        if (a->n_gust) {
            const double *A = fb_data_f64(d, "aero.gust_A", a->n_gust, msg);
            const double *B = A ? fb_data_f64(d, "aero.gust_beta", a->n_gust, msg) : NULL;
            if (!A || !B) return FB_ERR_DATA;
            double sum = 0.0;
            for (int k = 0; k < a->n_gust; k++) {
                a->gust_A[k] = A[k];
                a->gust_beta[k] = B[k];
                sum += A[k];
            }
            a->gust_direct = 1.0 - sum;
        }
    }
    a->nz = 12 + 3 * a->n_dir;
    if (a->n_elements != n_elements || a->nz != elem_width || a->n_dir < 0 || a->n_inflow < 0
        || a->n_controls < 0 || a->n_stations < 0) {
        snprintf(msg, FB_MSG_LEN, "aero data do not fit the model: %d elements of width %d (n_dir %d, "
                 "%d inflow states, %d controls, %d stations), the model has %d elements of width %d",
                 a->n_elements, a->nz, a->n_dir, a->n_inflow, a->n_controls, a->n_stations, n_elements, elem_width);
        return FB_ERR_DATA;
    }
    if (fb_data_get(d, "aero.n_stall")) {
        rd_int(&r, "aero.n_stall", &a->n_stall);
        if (r.rc) return r.rc;
        if (a->n_stall < 0) {
            snprintf(msg, FB_MSG_LEN, "aero data have %d dynamic-stall states per strip", a->n_stall);
            return FB_ERR_DATA;
        }
    }
    rd_all(&r, a);                      /* sizing pass */
    if (r.rc) return r.rc;
    int ns = a->strips.n, nf = a->n_fus, nr = a->rigid.n;
    int top_u = a->u_controls + a->n_controls;
    if (a->u_wind + 3 > top_u) top_u = a->u_wind + 3;
    if (a->u_density + 1 > top_u) top_u = a->u_density + 1;
    if (a->n_stations && a->u_station_wind + 3 * a->n_stations > top_u)
        top_u = a->u_station_wind + 3 * a->n_stations;
    if (top_u > a->n_u || a->u_density < 0 || a->u_wind < 0 || a->u_controls < 0 || a->u_station_wind < 0
        || (a->n_stations && (a->station_strips + ns > a->n_stations || a->station_fus + nf > a->n_stations
                              || a->station_rigid + nr > a->n_stations))) {
        snprintf(msg, FB_MSG_LEN, "aero input layout is inconsistent: %d inputs, density at %d, wind at %d, "
                 "controls at %d, %d stations at %d", a->n_u, a->u_density, a->u_wind, a->u_controls,
                 a->n_stations, a->u_station_wind);
        return FB_ERR_DATA;
    }
    size_t bytes = r.used;
    a->block = malloc(bytes ? bytes : 1);
    if (!a->block) {
        snprintf(msg, FB_MSG_LEN, "out of memory allocating %zu bytes of aero data", bytes);
        return FB_ERR_MEMORY;
    }
    r.pool = a->block;
    r.used = 0;
    rd_all(&r, a);                      /* filling pass */
    if (!r.rc && a->n_stall) return check_stall(a, msg);
    return r.rc;
}

size_t fb_aero_size(void)
{
    return sizeof(fb_aero);
}

void fb_aero_free(fb_aero *a)
{
    free(a->block);
    memset(a, 0, sizeof *a);
}

/* ------------------------------------------------------------------ inputs */

/* Inertial wind of station `station` (uniform plus per-station), w[3]. */
static void station_wind(const fb_aero *a, const double *u, int station, double *w)
{
    for (int j = 0; j < 3; j++) {
        w[j] = u[a->u_wind + j];
        if (a->n_stations) w[j] += u[a->u_station_wind + 3 * station + j];
    }
}

/* Wind in a local frame whose inertial axes are D (nd, 3): sum_k w_k d_k (AeroCoupling._wind). */
static int local_wind(const fb_aero *a, const double *w, const double *D, double *out, char *msg,
                      const char *kind, int i)
{
    if (a->n_dir == 3) {
        for (int j = 0; j < 3; j++) out[j] = w[0] * D[j] + w[1] * D[3 + j] + w[2] * D[6 + j];
        return FB_OK;
    }
    if (w[0] != 0.0 || w[1] != 0.0 || w[2] != 0.0) {
        if (msg) snprintf(msg, FB_MSG_LEN, "a wind input (at %s %d) needs the three inertial axes, which this model "
                 "does not carry (build the System with inertial_axes=True)", kind, i);
        return FB_ERR_INPUT;
    }
    out[0] = out[1] = out[2] = 0.0;
    return FB_OK;
}

static double deflection(const fb_aero *a, const fb_strips *P, int i, const double *u)
{
    int c = P->ctrl[i];
    if (a->n_controls == 0 || c < 0) return 0.0;
    return P->gain[i] * u[a->u_controls + c];
}

/* AeroCoupling.strip_wind of strip i (host frame): the effective wind and its derivatives.
 * Requires nd = 3 for a nonzero wind (local_wind's message otherwise). */
typedef struct strip_wind_t {
    double wind[3];
    double dD[3][3][3];          /* [k][j][c]: d wind_j / d (d_k)_c */
    double dU[3][3], dS[3][3];   /* [j][k]: d wind_j / d uniform / station wind_k (inertial) */
    double dg[3][FB_GUST_MAX];   /* [j][l]: d wind_j / d g_l */
    double wg, wg_dD[3][3], wg_dS[3]; /* gust normalwash, d / d (d_k)_c, d / d station wind_k */
} strip_wind_t;

static int strip_wind(const fb_aero *a, int i, const double *D, const double *u, const double *g,
                      strip_wind_t *sw, char *msg)
{
    memset(sw, 0, sizeof *sw);
    const int ng = a->n_gust;
    double Wu[3], Ws[3] = {0.0, 0.0, 0.0}, w[3];
    for (int k = 0; k < 3; k++) {
        Wu[k] = u[a->u_wind + k];
        if (a->n_stations) Ws[k] = u[a->u_station_wind + 3 * (a->station_strips + i) + k];
        w[k] = Wu[k] + Ws[k];
    }
    int rc = local_wind(a, w, D, sw->wind, msg, "strip", i);
    if (rc || a->n_dir != 3) return rc;
    for (int j = 0; j < 3; j++)
        for (int k = 0; k < 3; k++) sw->dU[j][k] = D[3 * k + j];
    if (ng == 0) {
        memcpy(sw->dS, sw->dU, sizeof sw->dS);
        for (int k = 0; k < 3; k++)
            for (int j = 0; j < 3; j++) sw->dD[k][j][j] = w[k];
        return FB_OK;
    }
    const double *R = a->strips.R + 9 * i;
    double a3[3], Wsh[3];
    for (int j = 0; j < 3; j++) {
        a3[j] = R[3 * j + 2];
        Wsh[j] = Ws[0] * D[j] + Ws[1] * D[3 + j] + Ws[2] * D[6 + j];
    }
    const double wg = a3[0] * Wsh[0] + a3[1] * Wsh[1] + a3[2] * Wsh[2];
    double gA = 0.0;
    for (int l = 0; l < ng; l++) gA += g[(size_t)i * ng + l] * a->gust_A[l];
    const double weff = a->gust_direct * wg + gA;
    for (int j = 0; j < 3; j++) sw->wind[j] += (weff - wg) * a3[j];
    const double lag = 1.0 - a->gust_direct;
    double Pm[3][3];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) Pm[r][c] = (r == c ? 1.0 : 0.0) - lag * (a3[r] * a3[c]);
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++) sw->dS[r][k] = Pm[r][0] * D[3 * k] + Pm[r][1] * D[3 * k + 1] + Pm[r][2] * D[3 * k + 2];
    for (int k = 0; k < 3; k++)
        for (int j = 0; j < 3; j++)
            for (int c = 0; c < 3; c++) sw->dD[k][j][c] = (j == c ? Wu[k] : 0.0) + Ws[k] * Pm[j][c];
    for (int j = 0; j < 3; j++)
        for (int l = 0; l < ng; l++) sw->dg[j][l] = a3[j] * a->gust_A[l];
    sw->wg = wg;
    for (int k = 0; k < 3; k++) {
        for (int c = 0; c < 3; c++) sw->wg_dD[k][c] = Ws[k] * a3[c];
        sw->wg_dS[k] = D[3 * k] * a3[0] + D[3 * k + 1] * a3[1] + D[3 * k + 2] * a3[2];
    }
    return FB_OK;
}

/* ------------------------------------------------------------------ strip kernel (strip.py) */

typedef struct strip_jac {
    double dY[6][6];      /* d loads / d host [V; Omega] */
    double dwind[6][3];   /* d loads / d host-frame wind */
    double dlam0[6], drho[6], ddelta[6];
    double dstall[6];     /* d loads / d f (dynamic stall; zero without) */
    double dnu[6];        /* d loads / d nu (the lifting line's three-quarter-chord excess) */
} strip_jac;

/* strip_velocity: v = R^T (V - wind + W x r_mc), om = R^T W. */
static void strip_velocity(const fb_strips *P, int i, const double *V, const double *W, const double *wind,
                           double *v, double *om)
{
    const double *R = P->R + 9 * i;
    double c[3], rel[3];
    cross3(W, P->r_mc + 3 * i, c);
    for (int j = 0; j < 3; j++) rel[j] = V[j] - wind[j] + c[j];
    for (int k = 0; k < 3; k++) {
        v[k] = R[k] * rel[0] + R[3 + k] * rel[1] + R[6 + k] * rel[2];
        om[k] = R[k] * W[0] + R[3 + k] * W[1] + R[6 + k] * W[2];
    }
}

/* G = [R 0; skew(r_ac) R  R] of strip i (StripParams.to_host). */
static void to_host(const fb_strips *P, int i, double G[6][6])
{
    const double *R = P->R + 9 * i;
    double S[3][3];
    skew3(P->r_ac + 3 * i, S);
    memset(G, 0, 36 * sizeof(double));
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            G[r][c] = R[3 * r + c];
            G[3 + r][3 + c] = R[3 * r + c];
            G[3 + r][c] = S[r][0] * R[c] + S[r][1] * R[3 + c] + S[r][2] * R[6 + c];
        }
}

/* Rows (v2, v3, w1) per host [V; Omega] of strip i (Kv[1], Kv[2], Kw[0] of StripParams.kin_rows). */
static void kin_rows3(const fb_strips *P, int i, double dkin[3][6])
{
    const double *R = P->R + 9 * i;
    double S[3][3];
    skew3(P->r_mc + 3 * i, S);
    for (int row = 0; row < 2; row++) {
        const int c = row + 1; /* column a2 or a3 of R */
        for (int j = 0; j < 3; j++) {
            dkin[row][j] = R[3 * j + c];
            dkin[row][3 + j] = -(R[c] * S[0][j] + R[3 + c] * S[1][j] + R[6 + c] * S[2][j]);
        }
    }
    for (int j = 0; j < 3; j++) {
        dkin[2][j] = 0.0;
        dkin[2][3 + j] = R[3 * j];
    }
}

/* local_to_host of one row of local derivatives dl (v2, v3, w1, ...): dY (6) on host [V; Omega]
 * and dwind (3) on the host-frame wind. */
static void local_row_to_host(const fb_strips *P, int i, double dkin[3][6], const double *dl, double *dY,
                              double *dwind)
{
    const double *R = P->R + 9 * i;
    for (int c = 0; c < 6; c++) dY[c] = dl[0] * dkin[0][c] + dl[1] * dkin[1][c] + dl[2] * dkin[2][c];
    for (int j = 0; j < 3; j++) dwind[j] = -(dl[0] * R[3 * j + 1] + dl[1] * R[3 * j + 2]);
}

/* strip_loads of one strip: loads[6] (host frame), optionally its Jacobian J and its circulation C
 * (with host derivatives; flexbeam.aero.strip._strip_eval).  nu: the lifting line's
 * three-quarter-chord excess (NULL: strip theory, seed Eqs. 24-25 as they stand). */
typedef struct strip_circ_host {
    double gamma, dY[6], dwind[3], dlam0, ddelta, dnu, dstall;
} strip_circ_host;

static void strip_loads(const fb_strips *P, int i, const double *V, const double *W, const double *wind,
                        double rho, double delta, double lam0, const stall_in *st, const double *nu, double *loads,
                        strip_jac *J, strip_circ_host *CH)
{
    double v[3], om[3];
    strip_velocity(P, i, V, W, wind, v, om);
    const double v2 = v[1], v3 = v[2], w1 = om[0];
    const double b = P->b[i], Cla = P->Cla[i], Cma = P->Cma[i];
    const double VT = sqrt(v2 * v2 + v3 * v3);
    const double cl = P->Cl0[i] + P->Cld[i] * delta;
    const double cm = P->Cm0[i] + P->Cmd[i] * delta;
    const double cd = P->Cd0[i] + P->Cdd2[i] * delta * delta;
    const double q = v3 + lam0;
    const double c2 = 2 * b * b;
    const double nu_ = nu ? *nu : 0.0;
    double fa[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    if (!nu) {
        fa[1] = b * (-cl * VT * v3 + Cla * q * q - cd * VT * v2);
        fa[2] = b * (cl * VT * v2 - Cla * v2 * (q - w1 * b / 2) - cd * VT * v3);
        fa[3] = c2 * (cm * VT * VT - Cma * VT * v3 - b * Cla / 8 * v2 * w1);
    } else { /* nu joins the angle of attack (magnitude), not the flow direction */
        fa[1] = b * (-cl * VT * v3 + Cla * q * (q - nu_) - cd * VT * v2);
        fa[2] = b * (cl * VT * v2 - Cla * v2 * (q - w1 * b / 2 - nu_) - cd * VT * v3);
        fa[3] = c2 * (cm * VT * VT - Cma * VT * (v3 - nu_) - b * Cla / 8 * v2 * w1);
    }
    strip_circ C = {0.0, {0.0}, 0.0};
    C.gamma = b * (cl * VT - Cla * (q - w1 * b / 2 - nu_));
    double dt[6][FB_LOCAL] = {{0.0}}, dfl[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    const int tabled = P->itab[i] >= 0;
    if (tabled) table_loads(P, i, v2, v3, w1, lam0, delta, nu_, st, fa, dt, dfl, &C);
    double G[6][6], unit[6];
    to_host(P, i, G);
    for (int r = 0; r < 6; r++) {
        double s = 0.0;
        for (int c = 0; c < 6; c++) s += G[r][c] * fa[c];
        unit[r] = s;
        loads[r] = rho * s;
    }
    if (CH) CH->gamma = C.gamma;
    if (!J && !CH) return;
    const double VTs = VT != 0.0 ? VT : 1.0; /* still air: V_T is not differentiable at 0, its products are */
    const double t2 = v2 / VTs, t3 = v3 / VTs;
    const double Cld = P->Cld[i], Cdd2 = P->Cdd2[i], Cmd = P->Cmd[i];
    double dkin[3][6];
    kin_rows3(P, i, dkin);
    if (CH) {
        if (!tabled) {
            C.dloc[0] = b * cl * t2;
            C.dloc[1] = b * (cl * t3 - Cla);
            C.dloc[2] = b * Cla * b / 2;
            C.dloc[3] = -b * Cla;
            C.dloc[4] = b * Cld * VT;
            C.dloc[5] = b * Cla;
        }
        local_row_to_host(P, i, dkin, C.dloc, CH->dY, CH->dwind);
        CH->dlam0 = C.dloc[3];
        CH->ddelta = C.dloc[4];
        CH->dnu = C.dloc[5];
        CH->dstall = C.df;
    }
    if (!J) return;
    double d[6][FB_LOCAL];
    memset(d, 0, sizeof d);
    d[1][0] = b * (-cl * v3 * t2 - cd * (VT + v2 * t2));
    d[1][1] = b * (-cl * (VT + v3 * t3) + Cla * (2 * q - nu_) - cd * v2 * t3);
    d[1][3] = b * Cla * (2 * q - nu_);
    d[1][4] = b * (-Cld * VT * v3 - 2 * Cdd2 * delta * VT * v2);
    d[1][5] = -b * Cla * q;
    d[2][0] = b * (cl * (VT + v2 * t2) - Cla * (q - w1 * b / 2 - nu_) - cd * v3 * t2);
    d[2][1] = b * (cl * v2 * t3 - Cla * v2 - cd * (VT + v3 * t3));
    d[2][2] = b * Cla * v2 * b / 2;
    d[2][3] = -b * Cla * v2;
    d[2][4] = b * (Cld * VT * v2 - 2 * Cdd2 * delta * VT * v3);
    d[2][5] = b * Cla * v2;
    d[3][0] = c2 * (2 * cm * VT * t2 - Cma * (v3 - nu_) * t2 - b * Cla / 8 * w1);
    d[3][1] = c2 * (2 * cm * VT * t3 - Cma * (VT + (v3 - nu_) * t3));
    d[3][2] = -c2 * b * Cla / 8 * v2;
    d[3][4] = c2 * Cmd * VT * VT;
    d[3][5] = c2 * Cma * VT;
    if (tabled) memcpy(d, dt, sizeof d);
    double Gd[6][FB_LOCAL];
    for (int r = 0; r < 6; r++)
        for (int c = 0; c < FB_LOCAL; c++) {
            double s = 0.0;
            for (int k = 0; k < 6; k++) s += G[r][k] * d[k][c];
            Gd[r][c] = rho * s;
        }
    for (int r = 0; r < 6; r++) {
        local_row_to_host(P, i, dkin, Gd[r], J->dY[r], J->dwind[r]);
        J->dlam0[r] = Gd[r][3];
        J->drho[r] = unit[r];
        J->ddelta[r] = Gd[r][4];
        J->dnu[r] = Gd[r][5];
        double sg = 0.0;
        for (int k = 0; k < 6; k++) sg += G[r][k] * dfl[k];
        J->dstall[r] = rho * sg;
    }
}

/* ------------------------------------------------------------------ fuselage (fuselage.py) */

/* Loads [f; 0] of one fuselage element with air-relative velocity v (element frame);
 * optionally dv (6 x 3, rows 3..5 zero) and unit = loads / rho. */
static void fuselage_loads(const double *v, double rho, double R, double dR, double cdf, double cdp,
                           double *loads, double dv[6][3], double *unit)
{
    const double v1 = v[0];
    const double vp[3] = {0.0, v[1], v[2]};
    const double sv = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const double sp = sqrt(vp[0] * vp[0] + vp[1] * vp[1] + vp[2] * vp[2]);
    const double k_lift = 2 * FB_PI * R * dR;
    double un[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    for (int j = 0; j < 3; j++) un[j] = (k_lift * v1) * vp[j] - (R * cdf * sv) * v[j] - (R * cdp * sp) * vp[j];
    for (int j = 0; j < 6; j++) loads[j] = rho * un[j];
    if (!dv) return;
    if (unit) memcpy(unit, un, sizeof un);
    const double safe_v = sv > 0 ? sv : 1.0, safe_p = sp > 0 ? sp : 1.0;
    const double Pp[3] = {0.0, 1.0, 1.0};
    memset(dv, 0, 18 * sizeof(double));
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            double eye = r == c ? 1.0 : 0.0;
            double dfric = sv * eye + v[r] * v[c] / safe_v;
            double dcross = (sp * eye + vp[r] * vp[c] / safe_p) * Pp[c];
            double dlift = k_lift * (vp[r] * (c == 0 ? 1.0 : 0.0) + v1 * (r == c ? Pp[c] : 0.0));
            dv[r][c] = rho * (dlift - (R * cdf) * dfric - (R * cdp) * dcross);
        }
}

/* ------------------------------------------------------------------ element loads */

static int need_g(const fb_aero *a, const double *g, char *msg)
{
    if (a->present && a->n_gust && !g) {
        if (msg) snprintf(msg, FB_MSG_LEN, "the model has %d gust-lag states per strip: call the _g function "
                          "with them", a->n_gust);
        return FB_ERR_INPUT;
    }
    return FB_OK;
}

int fb_aero_element_loads(const fb_aero *a, const double *z, const double *u, const double *lam,
                          double *ext, const fb_aero_loads_jac *jac, char *msg)
{
    return fb_aero_element_loads_g(a, z, u, lam, NULL, ext, jac, NULL, msg);
}

static int need_s(const fb_aero *a, const double *s, char *msg)
{
    if (a->present && a->n_stall && !s) {
        if (msg) snprintf(msg, FB_MSG_LEN, "the model has dynamic-stall states on %d strips: call "
                          "fb_aero_element_loads_s with them", a->n_bl);
        return FB_ERR_INPUT;
    }
    return FB_OK;
}

int fb_aero_element_loads_g(const fb_aero *a, const double *z, const double *u, const double *lam,
                            const double *g, double *ext, const fb_aero_loads_jac *jac, double *dgust,
                            char *msg)
{
    return fb_aero_element_loads_s(a, z, u, lam, g, NULL, ext, jac, dgust, NULL, msg);
}

int fb_aero_element_loads_s(const fb_aero *a, const double *z, const double *u, const double *lam,
                            const double *g, const double *s, double *ext, const fb_aero_loads_jac *jac,
                            double *dgust, double *dstall, char *msg)
{
    return fb_aero_element_loads_ll(a, z, u, lam, g, s, NULL, ext, jac, dgust, dstall, NULL, NULL, msg);
}

/* The lifting line's induced velocity w (host frame) of strip i added to its effective wind. */
static void add_induced(const double *ll, int i, strip_wind_t *sw)
{
    if (!ll) return;
    for (int j = 0; j < 3; j++) sw->wind[j] += ll[(size_t)FB_LL_UNKNOWNS * i + 1 + j];
}

static const double *induced_nu(const double *ll, int i)
{
    return ll ? ll + (size_t)FB_LL_UNKNOWNS * i + 4 : NULL;
}

int fb_aero_element_loads_ll(const fb_aero *a, const double *z, const double *u, const double *lam,
                             const double *g, const double *s, const double *ll, double *ext,
                             const fb_aero_loads_jac *jac, double *dgust, double *dstall, double *dll, double *circ,
                             char *msg)
{
    const int E = a->n_elements, nz = a->nz, nd = a->n_dir, N = a->n_inflow, nc = a->n_controls;
    const int ns = a->strips.n, nf = a->n_fus;
    fb_aero_loads_jac none = {NULL, NULL, NULL, NULL, NULL, NULL, NULL};
    const fb_aero_loads_jac *j = jac ? jac : &none;
    const int want = j->dz || j->dlam || j->drho || j->dwind || j->dctrl || j->strip_dwind || j->fus_dwind;
    zero(ext, (size_t)E * 6);
    zero(j->dz, (size_t)E * 6 * nz);
    zero(j->dlam, (size_t)ns * 6 * N);
    zero(j->drho, (size_t)E * 6);
    zero(j->dwind, (size_t)E * 6 * 3);
    zero(j->dctrl, (size_t)E * 6 * nc);
    zero(j->strip_dwind, (size_t)ns * 6 * 3);
    zero(j->fus_dwind, (size_t)nf * 6 * 3);
    zero(dgust, (size_t)ns * 6 * a->n_gust);
    zero(dstall, (size_t)a->n_bl * 6 * 2);
    zero(dll, (size_t)ns * 6 * 4);
    int rc0 = need_g(a, g, msg);
    if (!rc0) rc0 = need_s(a, s, msg);
    if (rc0) return rc0;
    if (!a->present) return FB_OK;
    const int ng = a->n_gust;
    const double rho = u[a->u_density];
    strip_jac J;
    strip_wind_t sw;
    for (int i = 0; i < ns; i++) {
        const int e = a->strip_elems[i];
        const double *ze = z + (size_t)e * nz, *D = ze + 12;
        double loads[6];
        int rc = strip_wind(a, i, D, u, g, &sw, msg);
        if (rc) return rc;
        add_induced(ll, i, &sw);
        const double *wind = sw.wind;
        const double lam0 = inflow_mean(a, lam, i);
        const int wantg = dgust && ng;
        const int wantl = dll && ll;
        stall_in st;
        const int jb = stall_inputs(a, i, s, &st);
        const int wants = dstall && jb >= 0;
        strip_circ_host C;
        strip_loads(&a->strips, i, ze + 6, ze + 9, wind, rho, deflection(a, &a->strips, i, u), lam0,
                    jb >= 0 ? &st : NULL, induced_nu(ll, i), loads, want || wantg || wants || wantl ? &J : NULL,
                    circ ? &C : NULL);
        if (circ) circ[i] = C.gamma;
        for (int r = 0; r < 6; r++) ext[(size_t)e * 6 + r] += loads[r];
        if (wantl)
            for (int r = 0; r < 6; r++) {
                double *o = dll + ((size_t)i * 6 + r) * 4;
                for (int k = 0; k < 3; k++) o[k] = J.dwind[r][k];
                o[3] = J.dnu[r];
            }
        if (wants)
            for (int r = 0; r < 6; r++) dstall[((size_t)jb * 6 + r) * 2 + 1] = J.dstall[r];
        if (wantg)
            for (int r = 0; r < 6; r++)
                for (int l = 0; l < ng; l++)
                    dgust[((size_t)i * 6 + r) * ng + l] = J.dwind[r][0] * sw.dg[0][l] + J.dwind[r][1] * sw.dg[1][l]
                                                          + J.dwind[r][2] * sw.dg[2][l];
        if (!want) continue;
        for (int r = 0; r < 6; r++) {
            if (j->dz) {
                double *row = j->dz + ((size_t)e * 6 + r) * nz;
                for (int c = 0; c < 6; c++) row[6 + c] += J.dY[r][c];
                if (nd == 3)
                    for (int k = 0; k < 3; k++)
                        for (int c = 0; c < 3; c++)
                            row[12 + 3 * k + c] += J.dwind[r][0] * sw.dD[k][0][c] + J.dwind[r][1] * sw.dD[k][1][c]
                                                   + J.dwind[r][2] * sw.dD[k][2][c];
            }
            if (j->dlam)
                for (int k = 0; k < N; k++) j->dlam[((size_t)i * 6 + r) * N + k] = J.dlam0[r] * (0.5 * a->inflow_b[k]);
            if (j->drho) j->drho[(size_t)e * 6 + r] += J.drho[r];
            if (nd == 3 && (j->dwind || j->strip_dwind))
                for (int k = 0; k < 3; k++) {
                    double s = J.dwind[r][0] * sw.dU[0][k] + J.dwind[r][1] * sw.dU[1][k] + J.dwind[r][2] * sw.dU[2][k];
                    double t = J.dwind[r][0] * sw.dS[0][k] + J.dwind[r][1] * sw.dS[1][k] + J.dwind[r][2] * sw.dS[2][k];
                    if (j->dwind) j->dwind[((size_t)e * 6 + r) * 3 + k] += s;
                    if (j->strip_dwind) j->strip_dwind[((size_t)i * 6 + r) * 3 + k] = t;
                }
            if (j->dctrl && a->strips.ctrl[i] >= 0)
                j->dctrl[((size_t)e * 6 + r) * nc + a->strips.ctrl[i]] += J.ddelta[r] * a->strips.gain[i];
        }
    }
    for (int i = 0; i < nf; i++) {
        const int e = a->fus_elems[i];
        const double *ze = z + (size_t)e * nz, *D = ze + 12;
        double w[3], wind[3], v[3], loads[6], dv[6][3], unit[6];
        station_wind(a, u, a->station_fus + i, w);
        int rc = local_wind(a, w, D, wind, msg, "fuselage element", i);
        if (rc) return rc;
        for (int c = 0; c < 3; c++) v[c] = ze[6 + c] - wind[c];
        fuselage_loads(v, rho, a->fus_radius[i], a->fus_dradius[i], a->fus_cdf[i], a->fus_cdp[i], loads,
                       want ? dv : NULL, unit);
        for (int r = 0; r < 6; r++) ext[(size_t)e * 6 + r] += loads[r];
        if (!want) continue;
        for (int r = 0; r < 6; r++) {
            if (j->dz) {
                double *row = j->dz + ((size_t)e * 6 + r) * nz;
                for (int c = 0; c < 3; c++) row[6 + c] += dv[r][c];
                if (nd == 3)
                    for (int k = 0; k < 3; k++)
                        for (int c = 0; c < 3; c++) row[12 + 3 * k + c] -= w[k] * dv[r][c];
            }
            if (j->drho) j->drho[(size_t)e * 6 + r] += unit[r];
            if (nd == 3 && (j->dwind || j->fus_dwind))
                for (int k = 0; k < 3; k++) {
                    double s = dv[r][0] * D[3 * k] + dv[r][1] * D[3 * k + 1] + dv[r][2] * D[3 * k + 2];
                    if (j->dwind) j->dwind[((size_t)e * 6 + r) * 3 + k] -= s;
                    if (j->fus_dwind) j->fus_dwind[((size_t)i * 6 + r) * 3 + k] = -s;
                }
        }
    }
    return FB_OK;
}

/* ------------------------------------------------------------------ lifting line (lifting_line.py) */

int fb_aero_circulation_f(const fb_aero *a, const double *z, const double *u, const double *lam, const double *g,
                          const double *s, const double *ll, double *r, double *dz, double *dlam, double *dgust,
                          double *dstall, double *dll, double *dwind, double *dstation, double *dctrl, char *msg)
{
    const int ns = a->strips.n, nz = a->nz, nd = a->n_dir, N = a->n_inflow, ng = a->n_gust, nc = a->n_controls;
    if (!a->present || !ll) return FB_OK;
    int rc0 = need_g(a, g, msg);
    if (!rc0) rc0 = need_s(a, s, msg);
    if (rc0) return rc0;
    zero(dz, (size_t)ns * nz);
    zero(dlam, (size_t)ns * N);
    zero(dgust, (size_t)ns * ng);
    zero(dstall, (size_t)ns * 2);
    zero(dll, (size_t)ns * FB_LL_UNKNOWNS);
    zero(dwind, (size_t)ns * 3);
    zero(dstation, (size_t)ns * 3);
    zero(dctrl, (size_t)ns * nc);
    const int jac = dz || dlam || dgust || dstall || dll || dwind || dstation || dctrl;
    const double rho = u[a->u_density];
    strip_wind_t sw;
    strip_circ_host C;
    for (int i = 0; i < ns; i++) {
        const int e = a->strip_elems[i];
        const double *ze = z + (size_t)e * nz, *D = ze + 12;
        int rc = strip_wind(a, i, D, u, g, &sw, msg);
        if (rc) return rc;
        add_induced(ll, i, &sw);
        const double lam0 = inflow_mean(a, lam, i);
        stall_in st;
        const int jb = stall_inputs(a, i, s, &st);
        double loads[6];
        strip_loads(&a->strips, i, ze + 6, ze + 9, sw.wind, rho, deflection(a, &a->strips, i, u), lam0,
                    jb >= 0 ? &st : NULL, induced_nu(ll, i), loads, NULL, &C);
        r[i] = ll[(size_t)FB_LL_UNKNOWNS * i] - C.gamma;
        if (!jac) continue;
        if (dz) {
            double *o = dz + (size_t)i * nz;
            for (int c = 0; c < 6; c++) o[6 + c] = -C.dY[c];
            if (nd == 3)
                for (int k = 0; k < 3; k++)
                    for (int c = 0; c < 3; c++)
                        o[12 + 3 * k + c] = -(C.dwind[0] * sw.dD[k][0][c] + C.dwind[1] * sw.dD[k][1][c]
                                              + C.dwind[2] * sw.dD[k][2][c]);
        }
        if (dll) {
            double *o = dll + (size_t)i * FB_LL_UNKNOWNS;
            o[0] = 1.0;
            for (int k = 0; k < 3; k++) o[1 + k] = -C.dwind[k];
            o[4] = -C.dnu;
        }
        if (dstall) dstall[2 * (size_t)i + 1] = -C.dstall;
        if (dlam)
            for (int k = 0; k < N; k++) dlam[(size_t)i * N + k] = -C.dlam0 * (0.5 * a->inflow_b[k]);
        if (dgust)
            for (int l = 0; l < ng; l++)
                dgust[(size_t)i * ng + l] = -(C.dwind[0] * sw.dg[0][l] + C.dwind[1] * sw.dg[1][l] + C.dwind[2] * sw.dg[2][l]);
        if (nd == 3)
            for (int k = 0; k < 3; k++) {
                if (dwind) dwind[3 * (size_t)i + k] = -(C.dwind[0] * sw.dU[0][k] + C.dwind[1] * sw.dU[1][k]
                                                        + C.dwind[2] * sw.dU[2][k]);
                if (dstation) dstation[3 * (size_t)i + k] = -(C.dwind[0] * sw.dS[0][k] + C.dwind[1] * sw.dS[1][k]
                                                              + C.dwind[2] * sw.dS[2][k]);
            }
        if (dctrl && a->strips.ctrl[i] >= 0) dctrl[(size_t)i * nc + a->strips.ctrl[i]] = -C.ddelta * a->strips.gain[i];
    }
    return FB_OK;
}

void fb_aero_inflow_ll_rate_rows(const fb_aero *a, double *out)
{
    const int ns = a->strips.n, N = a->n_inflow;
    if (!a->present || N == 0) return;
    for (int i = 0; i < ns; i++) {
        const double *R = a->strips.R + 9 * i;
        const double row[4] = {R[2], R[5], R[8], 1.0}; /* [a3 (host), 1] */
        for (int n = 0; n < N; n++)
            for (int c = 0; c < 4; c++) out[((size_t)i * N + n) * 4 + c] = -a->inflow_c[n] * row[c];
    }
}

/* ------------------------------------------------------------------ rates (apparent mass, inflow forcing) */

/* rate_rows of strip i: v3' and omega1' rows on [Vdot; Omegadot; d_kdot], each ncol. */
static void rate_rows(const fb_aero *a, int i, const double *u, double *v3, double *w1)
{
    const fb_strips *P = &a->strips;
    const double *R = P->R + 9 * i;
    double S[3][3];
    skew3(P->r_mc + 3 * i, S);
    const int ncol = 6 + 3 * a->n_dir;
    for (int c = 0; c < ncol; c++) v3[c] = w1[c] = 0.0;
    for (int j = 0; j < 3; j++) {
        v3[j] = R[3 * j + 2];
        v3[3 + j] = -(R[2] * S[0][j] + R[5] * S[1][j] + R[8] * S[2][j]);
        w1[j] = 0.0;
        w1[3 + j] = R[3 * j];
    }
    if (a->n_dir == 3) {
        double w[3];
        station_wind(a, u, a->station_strips + i, w);
        if (a->n_gust) /* AeroCoupling._rate_wind: the gust acts through the gust-lag states */
            for (int k = 0; k < 3; k++) w[k] = u[a->u_wind + k];
        for (int k = 0; k < 3; k++)
            for (int j = 0; j < 3; j++) v3[6 + 3 * k + j] = -w[k] * R[3 * j + 2];
    }
}

void fb_aero_element_rate(const fb_aero *a, const double *u, double *out)
{
    const int ns = a->strips.n, ncol = 6 + 3 * a->n_dir;
    zero(out, (size_t)ns * 6 * ncol);
    if (!a->present || a->n_inflow == 0) return;
    const double rho = u[a->u_density];
    double v3[18], w1[18], rows[6][18], G[6][6];
    for (int i = 0; i < ns; i++) {
        const double b = a->strips.b[i], Cla = a->strips.Cla[i];
        rate_rows(a, i, u, v3, w1);
        memset(rows, 0, sizeof rows);
        const double k2 = -b * Cla * b / 2, k3 = -2 * b * b * Cla, s32 = b * b / 32, s8 = b / 8;
        for (int c = 0; c < ncol; c++) {
            rows[2][c] = k2 * v3[c];
            rows[3][c] = k3 * (s32 * w1[c] - s8 * v3[c]);
        }
        to_host(&a->strips, i, G);
        for (int r = 0; r < 6; r++)
            for (int c = 0; c < ncol; c++) {
                double s = 0.0;
                for (int k = 0; k < 6; k++) s += G[r][k] * rows[k][c];
                out[((size_t)i * 6 + r) * ncol + c] = rho * s;
            }
    }
}

void fb_aero_inflow_rate_rows(const fb_aero *a, const double *u, double *out)
{
    const int ns = a->strips.n, N = a->n_inflow, ncol = 6 + 3 * a->n_dir;
    if (!a->present || N == 0) return;
    double v3[18], w1[18];
    for (int i = 0; i < ns; i++) {
        const double hb = a->strips.b[i] / 2;
        rate_rows(a, i, u, v3, w1);
        for (int n = 0; n < N; n++)
            for (int c = 0; c < ncol; c++)
                out[((size_t)i * N + n) * ncol + c] = -a->inflow_c[n] * (-v3[c] + hb * w1[c]);
    }
}

/* ------------------------------------------------------------------ inflow and gust-lag equations */

/* AeroCoupling._strip_airspeed of strip i: V_T with the effective wind and its derivatives. */
typedef struct airspeed_t {
    double VT, dY[6], dD[3][3], dU[3], dS[3], dg[FB_GUST_MAX], dll[4];
} airspeed_t;

static int strip_airspeed(const fb_aero *a, int i, const double *z, const double *u, const double *g,
                          const double *ll, strip_wind_t *sw, airspeed_t *s, int with_jacobian, char *msg)
{
    const fb_strips *P = &a->strips;
    const int e = a->strip_elems[i];
    const double *ze = z + (size_t)e * a->nz, *D = ze + 12;
    int rc = strip_wind(a, i, D, u, g, sw, msg);
    if (rc) return rc;
    add_induced(ll, i, sw);
    double v[3], om[3];
    strip_velocity(P, i, ze + 6, ze + 9, sw->wind, v, om);
    s->VT = sqrt(v[1] * v[1] + v[2] * v[2]);
    if (!with_jacobian) return FB_OK;
    const double VTs = s->VT != 0.0 ? s->VT : 1.0;
    const double t2 = v[1] / VTs, t3 = v[2] / VTs;
    const double *R = P->R + 9 * i;
    double S[3][3], dw[3];
    skew3(P->r_mc + 3 * i, S);
    for (int j = 0; j < 3; j++) {
        s->dY[j] = t2 * R[3 * j + 1] + t3 * R[3 * j + 2];
        s->dY[3 + j] = t2 * -(R[1] * S[0][j] + R[4] * S[1][j] + R[7] * S[2][j])
                     + t3 * -(R[2] * S[0][j] + R[5] * S[1][j] + R[8] * S[2][j]);
        dw[j] = -(t2 * R[3 * j + 1] + t3 * R[3 * j + 2]); /* d V_T / d host wind */
        s->dll[j] = dw[j];
    }
    s->dll[3] = 0.0;
    for (int k = 0; k < 3; k++) {
        for (int c = 0; c < 3; c++) s->dD[k][c] = dw[0] * sw->dD[k][0][c] + dw[1] * sw->dD[k][1][c] + dw[2] * sw->dD[k][2][c];
        s->dU[k] = dw[0] * sw->dU[0][k] + dw[1] * sw->dU[1][k] + dw[2] * sw->dU[2][k];
        s->dS[k] = dw[0] * sw->dS[0][k] + dw[1] * sw->dS[1][k] + dw[2] * sw->dS[2][k];
    }
    for (int l = 0; l < a->n_gust; l++) s->dg[l] = dw[0] * sw->dg[0][l] + dw[1] * sw->dg[1][l] + dw[2] * sw->dg[2][l];
    return FB_OK;
}

/* AeroCoupling._rate_dz of one row: coef times the derivatives of V_T on z columns (row nz). */
static void rate_dz(const fb_aero *a, double coef, const airspeed_t *s, double *row)
{
    for (int c = 0; c < 6; c++) row[6 + c] = coef * s->dY[c];
    for (int k = 0; k < a->n_dir; k++)
        for (int c = 0; c < 3; c++) row[12 + 3 * k + c] = coef * s->dD[k][c];
}

int fb_aero_inflow_f(const fb_aero *a, const double *z, const double *u, const double *lam,
                     double *r, double *dz, double *dlam, double *dwind, char *msg)
{
    return fb_aero_inflow_f_g(a, z, u, lam, NULL, r, dz, dlam, dwind, NULL, NULL, msg);
}

int fb_aero_inflow_f_g(const fb_aero *a, const double *z, const double *u, const double *lam,
                       const double *g, double *r, double *dz, double *dlam, double *dwind,
                       double *dstation, double *dgust, char *msg)
{
    return fb_aero_inflow_f_ll(a, z, u, lam, g, NULL, r, dz, dlam, dwind, dstation, dgust, NULL, msg);
}

int fb_aero_inflow_f_ll(const fb_aero *a, const double *z, const double *u, const double *lam,
                        const double *g, const double *ll, double *r, double *dz, double *dlam, double *dwind,
                        double *dstation, double *dgust, double *dll, char *msg)
{
    const int ns = a->strips.n, N = a->n_inflow, nz = a->nz, nd = a->n_dir, ng = a->n_gust;
    if (!a->present || N == 0) return FB_OK;
    int rc0 = need_g(a, g, msg);
    if (rc0) return rc0;
    zero(dz, (size_t)ns * N * nz);
    zero(dlam, (size_t)ns * N * N);
    zero(dwind, (size_t)ns * N * 3);
    zero(dstation, (size_t)ns * N * 3);
    zero(dgust, (size_t)ns * N * ng);
    zero(dll, (size_t)ns * N * 4);
    const int jac = dz || dlam || dwind || dstation || dgust || (dll && ll);
    strip_wind_t sw;
    airspeed_t s;
    for (int i = 0; i < ns; i++) {
        int rc = strip_airspeed(a, i, z, u, g, ll, &sw, &s, jac, msg);
        if (rc) return rc;
        const double b = a->strips.b[i], VT = s.VT;
        const double *li = lam + (size_t)i * N;
        for (int n = 0; n < N; n++) r[(size_t)i * N + n] = (VT / b) * li[n];
        if (!jac) continue;
        for (int n = 0; n < N; n++) {
            const double c = li[n] / b;
            const size_t q = (size_t)i * N + n;
            if (dz) rate_dz(a, c, &s, dz + q * nz);
            if (dlam) dlam[q * N + n] = VT / b;
            if (nd == 3)
                for (int k = 0; k < 3; k++) {
                    if (dwind) dwind[q * 3 + k] = c * s.dU[k];
                    if (dstation) dstation[q * 3 + k] = c * s.dS[k];
                }
            if (dgust)
                for (int l = 0; l < ng; l++) dgust[q * ng + l] = c * s.dg[l];
            if (dll && ll)
                for (int k = 0; k < 4; k++) dll[q * 4 + k] = c * s.dll[k];
        }
    }
    return FB_OK;
}

int fb_aero_gust_f(const fb_aero *a, const double *z, const double *u, const double *g, double *r,
                   double *dz, double *dg, double *dwind, double *dstation, char *msg)
{
    return fb_aero_gust_f_ll(a, z, u, g, NULL, r, dz, dg, dwind, dstation, NULL, msg);
}

int fb_aero_gust_f_ll(const fb_aero *a, const double *z, const double *u, const double *g, const double *ll,
                      double *r, double *dz, double *dg, double *dwind, double *dstation, double *dll, char *msg)
{
    const int ns = a->strips.n, nz = a->nz, ng = a->n_gust;
    if (!a->present || ng == 0) return FB_OK;
    int rc0 = need_g(a, g, msg);
    if (rc0) return rc0;
    zero(dz, (size_t)ns * ng * nz);
    zero(dg, (size_t)ns * ng * ng);
    zero(dwind, (size_t)ns * ng * 3);
    zero(dstation, (size_t)ns * ng * 3);
    zero(dll, (size_t)ns * ng * 4);
    const int jac = dz || dg || dwind || dstation || (dll && ll);
    strip_wind_t sw;
    airspeed_t s;
    for (int i = 0; i < ns; i++) {
        int rc = strip_airspeed(a, i, z, u, g, ll, &sw, &s, jac, msg);
        if (rc) return rc;
        const double b = a->strips.b[i];
        for (int l = 0; l < ng; l++) {
            const size_t q = (size_t)i * ng + l;
            const double rate = a->gust_beta[l] * (s.VT / b);
            const double dev = g[q] - sw.wg;
            r[q] = rate * dev;
            if (!jac) continue;
            const double c = a->gust_beta[l] * dev / b;
            if (dz) {
                double *row = dz + q * nz;
                rate_dz(a, c, &s, row);
                for (int k = 0; k < 3; k++)
                    for (int cc = 0; cc < 3; cc++) row[12 + 3 * k + cc] -= rate * sw.wg_dD[k][cc];
            }
            if (dg)
                for (int m = 0; m < ng; m++) dg[q * ng + m] = c * s.dg[m] + (m == l ? rate : 0.0);
            for (int k = 0; k < 3; k++) {
                if (dwind) dwind[q * 3 + k] = c * s.dU[k];
                if (dstation) dstation[q * 3 + k] = c * s.dS[k] - rate * sw.wg_dS[k];
            }
            if (dll && ll)
                for (int k = 0; k < 4; k++) dll[q * 4 + k] = c * s.dll[k];
        }
    }
    return FB_OK;
}

/* ------------------------------------------------------------------ dynamic-stall equations (stall.py) */

/* flexbeam.aero.stall.wrap: the angle in (-pi, pi] (rounding half to even, as numpy). */
static double wrap_angle(double x)
{
    const double two_pi = 6.283185307179586;
    return x - two_pi * nearbyint(x / two_pi);
}

int fb_aero_stall_f(const fb_aero *a, const double *z, const double *u, const double *lam, const double *g,
                    const double *s, double *r, double *dz, double *dlam, double *dgust, double *ds,
                    double *dwind, double *dstation, char *msg)
{
    return fb_aero_stall_f_ll(a, z, u, lam, g, s, NULL, r, dz, dlam, dgust, ds, dwind, dstation, NULL, msg);
}

int fb_aero_stall_f_ll(const fb_aero *a, const double *z, const double *u, const double *lam, const double *g,
                       const double *s, const double *ll, double *r, double *dz, double *dlam, double *dgust,
                       double *ds, double *dwind, double *dstation, double *dll, char *msg)
{
    const int nb = a->n_bl, nz = a->nz, nd = a->n_dir, N = a->n_inflow, ng = a->n_gust;
    if (!a->present || a->n_stall == 0) return FB_OK;
    int rc0 = need_g(a, g, msg);
    if (!rc0) rc0 = need_s(a, s, msg);
    if (rc0) return rc0;
    zero(dz, (size_t)nb * 2 * nz);
    zero(dlam, (size_t)nb * 2 * N);
    zero(dgust, (size_t)nb * 2 * ng);
    zero(ds, (size_t)nb * 4);
    zero(dwind, (size_t)nb * 2 * 3);
    zero(dstation, (size_t)nb * 2 * 3);
    zero(dll, (size_t)nb * 2 * 4);
    const int jac = dz || dlam || dgust || ds || dwind || dstation || (dll && ll);
    const fb_strips *P = &a->strips;
    strip_wind_t sw;
    for (int j = 0; j < nb; j++) {
        const int i = a->stall_strips[j], e = a->strip_elems[i];
        const double *ze = z + (size_t)e * nz, *D = ze + 12;
        int rc = strip_wind(a, i, D, u, g, &sw, msg);
        if (rc) return rc;
        add_induced(ll, i, &sw);
        double v[3], om[3];
        strip_velocity(P, i, ze + 6, ze + 9, sw.wind, v, om);
        double lam0 = 0.0;
        for (int k = 0; k < N; k++) lam0 += lam[(size_t)i * N + k] * a->inflow_b[k];
        lam0 *= 0.5;
        /* effective_flow: alpha_E and U of the table model */
        const double b = P->b[i], v2 = v[1], w1 = om[0];
        const double nu = ll ? *induced_nu(ll, i) : 0.0;
        const double q = v[2] + lam0, w = q - w1 * b / 2 - nu;
        const double aE = atan2(-w, v2), U = sqrt(v2 * v2 + q * q);
        const double aF = s[2 * (size_t)j], f = s[2 * (size_t)j + 1];
        double sv[3], sd[3];
        table_eval(P, P->itab[i], a->sep_y, a->sep_m, aF, sv, sd);
        const double fst = sv[0], dfst = sd[0];
        const double Tp = a->stall_Tp[j], Tf = a->stall_Tf[j];
        const double kp = U / (b * Tp), kf = U / (b * Tf);
        const double dev = wrap_angle(aF - aE);
        r[2 * (size_t)j] = kp * dev;
        r[2 * (size_t)j + 1] = kf * (f - fst);
        if (!jac) continue;
        const double Us = U != 0.0 ? U : 1.0;
        double r2 = v2 * v2 + w * w;
        if (r2 == 0.0) r2 = 1.0;
        const double e_v2[FB_LOCAL] = {1, 0, 0, 0, 0, 0};
        const double dq[FB_LOCAL] = {0, 1, 0, 1, 0, 0}, dw[FB_LOCAL] = {0, 1, -b / 2, 1, 0, -1};
        double dloc[2][FB_LOCAL];
        for (int c = 0; c < FB_LOCAL; c++) {
            const double da = (w / r2) * e_v2[c] - (v2 / r2) * dw[c];
            const double dU = (v2 / Us) * e_v2[c] + (q / Us) * dq[c];
            dloc[0][c] = (dev / (b * Tp)) * dU - kp * da;
            dloc[1][c] = ((f - fst) / (b * Tf)) * dU;
        }
        /* local_to_host and the wind chain of AeroCoupling.stall_f */
        double dkin[3][6];
        kin_rows3(P, i, dkin);
        const double *R = P->R + 9 * i;
        for (int row = 0; row < 2; row++) {
            const size_t qr = (size_t)j * 2 + row;
            const double *dl = dloc[row];
            double dwh[3];
            for (int k = 0; k < 3; k++) dwh[k] = -(dl[0] * R[3 * k + 1] + dl[1] * R[3 * k + 2]);
            if (dz) {
                double *o = dz + qr * nz;
                for (int c = 0; c < 6; c++) o[6 + c] = dl[0] * dkin[0][c] + dl[1] * dkin[1][c] + dl[2] * dkin[2][c];
                if (nd == 3)
                    for (int k = 0; k < 3; k++)
                        for (int c = 0; c < 3; c++)
                            o[12 + 3 * k + c] = dwh[0] * sw.dD[k][0][c] + dwh[1] * sw.dD[k][1][c] + dwh[2] * sw.dD[k][2][c];
            }
            if (dlam)
                for (int k = 0; k < N; k++) dlam[qr * N + k] = dl[3] * (0.5 * a->inflow_b[k]);
            if (dgust)
                for (int l = 0; l < ng; l++)
                    dgust[qr * ng + l] = dwh[0] * sw.dg[0][l] + dwh[1] * sw.dg[1][l] + dwh[2] * sw.dg[2][l];
            if (nd == 3)
                for (int k = 0; k < 3; k++) {
                    if (dwind) dwind[qr * 3 + k] = dwh[0] * sw.dU[0][k] + dwh[1] * sw.dU[1][k] + dwh[2] * sw.dU[2][k];
                    if (dstation)
                        dstation[qr * 3 + k] = dwh[0] * sw.dS[0][k] + dwh[1] * sw.dS[1][k] + dwh[2] * sw.dS[2][k];
                }
            if (dll && ll) {
                for (int k = 0; k < 3; k++) dll[qr * 4 + k] = dwh[k];
                dll[qr * 4 + 3] = dl[5];
            }
        }
        if (ds) {
            double *o = ds + (size_t)j * 4;
            o[0] = kp;
            o[1] = 0.0;
            o[2] = -kf * dfst;
            o[3] = kf;
        }
    }
    return FB_OK;
}

/* ------------------------------------------------------------------ rigid surfaces */

int fb_aero_node_loads(const fb_aero *a, const double *V, const double *W, const double *D,
                       const double *u, double *loads, const fb_aero_node_jac *jac, char *msg)
{
    const int nr = a->rigid.n, nd = a->n_dir, nc = a->n_controls;
    fb_aero_node_jac none = {NULL, NULL, NULL, NULL, NULL};
    const fb_aero_node_jac *j = jac ? jac : &none;
    const int want = j->dY || j->dD || j->drho || j->dwind || j->dctrl;
    zero(loads, (size_t)nr * 6);
    zero(j->dY, (size_t)nr * 36);
    zero(j->dD, (size_t)nr * 6 * nd * 3);
    zero(j->drho, (size_t)nr * 6);
    zero(j->dwind, (size_t)nr * 18);
    zero(j->dctrl, (size_t)nr * 6 * nc);
    if (!a->present) return FB_OK;
    const double rho = u[a->u_density];
    strip_jac J;
    for (int i = 0; i < nr; i++) {
        const int n = a->rigid_nodes[i];
        const double *Dn = D + (size_t)n * nd * 3;
        const double span = a->rigid_span[i];
        double w[3], wind[3], l[6];
        station_wind(a, u, a->station_rigid + i, w);
        int rc = local_wind(a, w, Dn, wind, msg, "rigid surface", i);
        if (rc) return rc;
        strip_loads(&a->rigid, i, V + 3 * (size_t)n, W + 3 * (size_t)n, wind, rho, deflection(a, &a->rigid, i, u),
                    0.0, NULL, NULL, l, want ? &J : NULL, NULL);
        for (int r = 0; r < 6; r++) loads[(size_t)i * 6 + r] = span * l[r];
        if (!want) continue;
        for (int r = 0; r < 6; r++) {
            if (j->dY)
                for (int c = 0; c < 6; c++) j->dY[((size_t)i * 6 + r) * 6 + c] = span * J.dY[r][c];
            if (j->dD && nd == 3)
                for (int k = 0; k < 3; k++)
                    for (int c = 0; c < 3; c++)
                        j->dD[(((size_t)i * 6 + r) * 3 + k) * 3 + c] = span * (w[k] * J.dwind[r][c]);
            if (j->drho) j->drho[(size_t)i * 6 + r] = span * J.drho[r];
            if (j->dwind && nd == 3)
                for (int k = 0; k < 3; k++)
                    j->dwind[((size_t)i * 6 + r) * 3 + k] =
                        span * (J.dwind[r][0] * Dn[3 * k] + J.dwind[r][1] * Dn[3 * k + 1] + J.dwind[r][2] * Dn[3 * k + 2]);
            if (j->dctrl && a->rigid.ctrl[i] >= 0)
                j->dctrl[((size_t)i * 6 + r) * nc + a->rigid.ctrl[i]] = span * (J.ddelta[r] * a->rigid.gain[i]);
        }
    }
    return FB_OK;
}

/* ------------------------------------------------------------------ angles of attack (validity) */

int fb_aero_strip_angles(const fb_aero *a, const double *z, const double *u, const double *lam, const double *g,
                         double *alpha, char *msg)
{
    return fb_aero_strip_angles_ll(a, z, u, lam, g, NULL, alpha, msg);
}

int fb_aero_strip_angles_ll(const fb_aero *a, const double *z, const double *u, const double *lam, const double *g,
                            const double *ll, double *alpha, char *msg)
{
    if (!a->present) return FB_OK;
    int rc = need_g(a, g, msg);
    if (rc) return rc;
    const int nz = a->nz;
    strip_wind_t sw;
    for (int i = 0; i < a->strips.n; i++) {
        const double *ze = z + (size_t)a->strip_elems[i] * nz;
        if ((rc = strip_wind(a, i, ze + 12, u, g, &sw, msg))) return rc;
        add_induced(ll, i, &sw);
        double v[3], om[3];
        const double lam0 = inflow_mean(a, lam, i);
        strip_velocity(&a->strips, i, ze + 6, ze + 9, sw.wind, v, om);
        double w = v[2] + lam0 - om[0] * a->strips.b[i] / 2;
        if (ll) w = w - *induced_nu(ll, i);
        alpha[i] = atan2(-w, v[1]);
    }
    return FB_OK;
}

int fb_aero_rigid_angles(const fb_aero *a, const double *V, const double *W, const double *D, const double *u,
                         double *alpha, char *msg)
{
    if (!a->present) return FB_OK;
    const int nd = a->n_dir;
    for (int i = 0; i < a->rigid.n; i++) {
        const int n = a->rigid_nodes[i];
        double w[3], wind[3], v[3], om[3];
        station_wind(a, u, a->station_rigid + i, w);
        int rc = local_wind(a, w, D + (size_t)n * nd * 3, wind, msg, "rigid surface", i);
        if (rc) return rc;
        strip_velocity(&a->rigid, i, V + 3 * (size_t)n, W + 3 * (size_t)n, wind, v, om);
        alpha[i] = atan2(-(v[2] - om[0] * a->rigid.b[i] / 2), v[1]);
    }
    return FB_OK;
}
