/* Trim of a free aircraft at a flight condition (trim.h): flexbeam.trim._TrimProblem in C. */
#include "trim.h"

#include "fb_dae.h"
#include "kinematics.h"
#include "border.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NB 3        /* bordered unknowns: alpha, thrust or gamma, control */
#define NAME_LEN 64

struct fb_trim {
    fb_model *model;
    int mode;                    /* 0: trim of a free aircraft; 1: static equilibrium in a tunnel */
    int n, nu, nd, nnz, glide;
    int n_nodes;                 /* vel_cols has 3 n_nodes entries */
    /* start trim */
    double *x0, start[6];        /* U, rho, gamma, alpha, thrust, control */
    int u_density, u_thrust, n_eng, u_ctrl, u_wind; /* u_wind: tunnel mode */
    double lo, hi, alpha_max;
    double tol, divergence, min_step;
    int max_iter;
    int node_rows[6], v_cols[3], w_cols[3], root_rows[3 * FB_KIN_MAX_DIR], d_cols[3 * FB_KIN_MAX_DIR];
    int *vel_cols;
    double dir_axes[3 * FB_KIN_MAX_DIR], fwd[3], up[3], pitch[3], Cref[9];
    double force[2];
    double *xs_c, *xs_a, *xs_b, *rs_c, *rs_a, *rs_b;
    char control[NAME_LEN];
    /* the bordered matrix's sparse part M0 ((n + 6) square) */
    int m, mnnz;
    int *mcolptr, *mrowidx, *jmap, ones[3 * FB_KIN_MAX_DIR + 12], n_ones;
    fb_blu *lu;
    /* work (allocated once) */
    double *jv, *mv, *z, *zacc, *r, *dz, *zs, *rs, *Y, *u, *B, *xd0;
    double U, rho, gamma;        /* the condition being solved */
    double gf;                   /* weight fraction: u[0] (a solve from scratch marches it 0 -> 1) */
    int gf_on;                   /* 1: u[0] = gf; 0: u[0] of the base inputs */
};

/* ------------------------------------------------------------------ data */

static int bad(char *msg, const char *what)
{
    snprintf(msg, FB_MSG_LEN, "model data: trim array '%s' is missing or inconsistent (write it again with this "
             "version of flexbeam: flexbeam.engine.trim_data)", what);
    return FB_ERR_DATA;
}

static int read_i32(const fb_data *d, const char *name, int64_t n, int *out, int lim, char *msg)
{
    const int32_t *p = fb_data_i32(d, name, n, msg);
    if (!p) return bad(msg, name);
    for (int64_t i = 0; i < n; i++) {
        if (p[i] < 0 || p[i] >= lim) return bad(msg, name);
        out[i] = p[i];
    }
    return FB_OK;
}

static int read_f64(const fb_data *d, const char *name, int64_t n, double *out, char *msg)
{
    const double *p = fb_data_f64(d, name, n, msg);
    if (!p) return bad(msg, name);
    for (int64_t i = 0; i < n; i++) {
        if (!isfinite(p[i])) return bad(msg, name);
        out[i] = p[i];
    }
    return FB_OK;
}

static double *dalloc(size_t n, int *ok)
{
    double *p = calloc(n > 0 ? n : 1, sizeof(double));
    if (!p) *ok = 0;
    return p;
}

void fb_trim_free(fb_trim *t)
{
    if (!t) return;
    fb_blu_destroy(t->lu);
    double *bufs[] = {t->x0, t->xs_c, t->xs_a, t->xs_b, t->rs_c, t->rs_a, t->rs_b, t->jv, t->mv, t->z, t->zacc,
                      t->r, t->dz, t->zs, t->rs, t->Y, t->u, t->B, t->xd0};
    for (size_t i = 0; i < sizeof bufs / sizeof bufs[0]; i++) free(bufs[i]);
    free(t->vel_cols);
    free(t->mcolptr);
    free(t->mrowidx);
    free(t->jmap);
    free(t);
}

/* The solver of a size-m matrix with the model's lifting-line circulations (fb_model_border,
 * indices below n) split off as a dense border (border.h). */
static int border_lu(fb_trim *t, int m, const int *colptr, const int *rowidx, char *msg)
{
    const int nb = fb_model_n_border(t->model);
    if (nb <= 0) return fb_blu_create(m, colptr, rowidx, 0, NULL, NULL, &t->lu, msg);
    return fb_blu_create(m, colptr, rowidx, nb, fb_model_border(t->model), fb_model_border(t->model), &t->lu, msg);
}

/* M0's pattern: dR/dx without the direction rows of the reference node, plus the ones of
 * D_ref (root rows), lambda (node rows), V_ref and Omega_ref (rows n .. n + 5). */
static int build_pattern(fb_trim *t, char *msg)
{
    int n = t->n, m = n + 6, nr = 3 * t->nd;
    const int *cp = fb_model_colptr(t->model), *ri = fb_model_rowidx(t->model);
    char *is_root = calloc((size_t)n, 1);
    t->mcolptr = malloc(sizeof(int) * (size_t)(m + 1));
    t->mrowidx = malloc(sizeof(int) * (size_t)(t->nnz + nr + 12 + 1));
    t->jmap = malloc(sizeof(int) * (size_t)(t->nnz + 1));
    if (!is_root || !t->mcolptr || !t->mrowidx || !t->jmap) {
        free(is_root);
        snprintf(msg, FB_MSG_LEN, "out of memory creating the trim solver");
        return FB_ERR_MEMORY;
    }
    for (int k = 0; k < nr; k++) is_root[t->root_rows[k]] = 1;
    int q = 0;
    t->n_ones = 0;
    for (int j = 0; j < n; j++) {
        t->mcolptr[j] = q;
        int extra = -1; /* a root row whose D column is j */
        for (int k = 0; k < nr; k++)
            if (t->d_cols[k] == j) extra = t->root_rows[k];
        for (int p = cp[j]; p < cp[j + 1]; p++) {
            if (extra >= 0 && extra < ri[p]) { /* keep the rows sorted */
                t->ones[t->n_ones++] = q;
                t->mrowidx[q++] = extra;
                extra = -1;
            }
            if (is_root[ri[p]]) {
                t->jmap[p] = -1;
                continue;
            }
            t->jmap[p] = q;
            t->mrowidx[q++] = ri[p];
        }
        if (extra >= 0) {
            t->ones[t->n_ones++] = q;
            t->mrowidx[q++] = extra;
        }
        for (int k = 0; k < 3; k++) {
            if (t->v_cols[k] == j) { t->ones[t->n_ones++] = q; t->mrowidx[q++] = n + k; }
            if (t->w_cols[k] == j) { t->ones[t->n_ones++] = q; t->mrowidx[q++] = n + 3 + k; }
        }
    }
    for (int k = 0; k < 6; k++) { /* lambda k: a force / moment at the reference node */
        t->mcolptr[n + k] = q;
        t->ones[t->n_ones++] = q;
        t->mrowidx[q++] = t->node_rows[k];
    }
    t->mcolptr[m] = q;
    t->m = m;
    t->mnnz = q;
    free(is_root);
    if (t->n_ones != nr + 12) return bad(msg, "root_rows/d_cols/v_cols/w_cols");
    return border_lu(t, m, t->mcolptr, t->mrowidx, msg);
}

/* the arrays both modes read: start, Newton rules, scales */
static int read_common(fb_trim *t, const fb_data *d, double *newton, char *msg)
{
    int n = t->n, rc = read_f64(d, "trim.start", 6, t->start, msg);
    if (!rc) rc = read_f64(d, "trim.newton", 4, newton, msg);
    if (!rc) rc = read_f64(d, "trim.force", 2, t->force, msg);
    if (rc) return rc;
    t->tol = newton[0];
    t->max_iter = (int)newton[1];
    t->divergence = newton[2];
    t->min_step = newton[3];
    if (!(t->tol > 0) || t->max_iter < 1 || t->max_iter > 1000 || !(t->min_step > 0)) return bad(msg, "trim.newton");
    int ok = 1;
    t->x0 = dalloc((size_t)n, &ok);
    t->xs_c = dalloc((size_t)n, &ok); t->xs_a = dalloc((size_t)n, &ok); t->xs_b = dalloc((size_t)n, &ok);
    t->rs_c = dalloc((size_t)n, &ok); t->rs_a = dalloc((size_t)n, &ok); t->rs_b = dalloc((size_t)n, &ok);
    if (!ok) return FB_ERR_MEMORY;
    if ((rc = read_f64(d, "trim.x0", n, t->x0, msg))) return rc;
    const double *xs = fb_data_f64(d, "trim.x_scale", 3 * (int64_t)n, msg);
    const double *rs = xs ? fb_data_f64(d, "trim.r_scale", 3 * (int64_t)n, msg) : NULL;
    if (!xs || !rs) return bad(msg, xs ? "trim.r_scale" : "trim.x_scale");
    for (int i = 0; i < n; i++) {
        t->xs_c[i] = xs[i]; t->xs_a[i] = xs[n + i]; t->xs_b[i] = xs[2 * n + i];
        t->rs_c[i] = rs[i]; t->rs_a[i] = rs[n + i]; t->rs_b[i] = rs[2 * n + i];
        if (!(t->xs_c[i] > 0) || !(t->rs_c[i] > 0)) return bad(msg, "trim.x_scale/r_scale");
    }
    return FB_OK;
}

/* tunnel mode: Newton on f(x, u) = 0 itself, factorised in the model's own pattern */
static int create_static(fb_trim *t, const fb_data *d, char *msg)
{
    int slots[4], ok = 1, n = t->n;
    double newton[4];
    int rc = read_i32(d, "trim.slots", 4, slots, t->nu, msg);
    if (!rc) rc = read_common(t, d, newton, msg);
    if (rc) return rc == FB_ERR_MEMORY ? (snprintf(msg, FB_MSG_LEN, "out of memory creating the trim solver"), rc) : rc;
    t->u_density = slots[0];
    t->u_wind = slots[1];
    if (t->u_wind + 3 > t->nu || !(t->start[0] > 0)) return bad(msg, "trim.slots/trim.start");
    snprintf(t->control, NAME_LEN, "%s", "");
    t->m = n;
    t->jv = dalloc((size_t)t->nnz, &ok);
    t->z = dalloc((size_t)n, &ok); t->zacc = dalloc((size_t)n, &ok);
    t->r = dalloc((size_t)n, &ok); t->dz = dalloc((size_t)n, &ok); t->zs = dalloc((size_t)n, &ok);
    t->rs = dalloc((size_t)n, &ok); t->u = dalloc((size_t)t->nu, &ok);
    if (!ok) {
        snprintf(msg, FB_MSG_LEN, "out of memory creating the trim solver");
        return FB_ERR_MEMORY;
    }
    return border_lu(t, n, fb_model_colptr(t->model), fb_model_rowidx(t->model), msg);
}

int fb_trim_create(const fb_data *d, fb_model *model, fb_trim **out, char *msg)
{
    *out = NULL;
    if (!fb_data_get(d, "trim.format")) return FB_OK;
    int fmt = 0;
    if (fb_data_int(d, "trim.format", &fmt, msg)) return FB_ERR_DATA;
    if (fmt != FB_TRIM_FORMAT) {
        snprintf(msg, FB_MSG_LEN, "model data 'trim.format' = %d, this engine reads %d: write the data again with "
                 "this version of flexbeam", fmt, FB_TRIM_FORMAT);
        return FB_ERR_DATA;
    }
    fb_trim *t = calloc(1, sizeof *t);
    if (!t) {
        snprintf(msg, FB_MSG_LEN, "out of memory creating the trim solver");
        return FB_ERR_MEMORY;
    }
    t->model = model;
    t->n = fb_model_n(model);
    t->nu = fb_model_nu(model);
    t->nnz = fb_model_nnz(model);
    int n = t->n, nu = t->nu, rc = FB_OK, slots[4];
    if (fb_data_get(d, "trim.mode") && (fb_data_int(d, "trim.mode", &t->mode, msg) || t->mode < 0 || t->mode > 1))
        rc = bad(msg, "trim.mode");
    if (!rc && t->mode == 1) {
        rc = create_static(t, d, msg);
        if (rc) {
            fb_trim_free(t);
            return rc;
        }
        *out = t;
        return FB_OK;
    }
    const fb_entry *ax = fb_data_get(d, "trim.dir_axes");
    const fb_entry *vc = fb_data_get(d, "trim.vel_cols");
    const fb_entry *cn = fb_data_get(d, "trim.control_name");
    t->nd = ax ? (int)(ax->size / 3) : 0;
    if (!ax || ax->size % 3 || t->nd < 1 || t->nd > FB_KIN_MAX_DIR) rc = bad(msg, "trim.dir_axes");
    if (!rc && (!vc || vc->size % 3 || vc->size < 3)) rc = bad(msg, "trim.vel_cols");
    if (!rc && (!cn || cn->dtype != FB_I32 || cn->size < 1 || cn->size > NAME_LEN)) rc = bad(msg, "trim.control_name");
    if (!rc) {
        const int32_t *c = cn->data;
        for (int64_t i = 0; i < cn->size; i++) t->control[i] = (char)(c[i] > 0 && c[i] < 256 ? c[i] : 0);
        t->control[NAME_LEN - 1] = '\0';
        t->n_nodes = (int)(vc->size / 3);
        t->vel_cols = malloc(sizeof(int) * (size_t)vc->size);
        if (!t->vel_cols) rc = FB_ERR_MEMORY;
    }
    int nr = 3 * t->nd;
    double lim[3], newton[4], axes[9];
    if (!rc) rc = fb_data_int(d, "trim.glide", &t->glide, msg) ? bad(msg, "trim.glide") : FB_OK;
    if (!rc) rc = read_i32(d, "trim.slots", 4, slots, nu + 1, msg);
    if (!rc) rc = read_i32(d, "trim.node_rows", 6, t->node_rows, n, msg);
    if (!rc) rc = read_i32(d, "trim.root_rows", nr, t->root_rows, n, msg);
    if (!rc) rc = read_i32(d, "trim.v_cols", 3, t->v_cols, n, msg);
    if (!rc) rc = read_i32(d, "trim.w_cols", 3, t->w_cols, n, msg);
    if (!rc) rc = read_i32(d, "trim.d_cols", nr, t->d_cols, n, msg);
    if (!rc) rc = read_i32(d, "trim.vel_cols", 3 * t->n_nodes, t->vel_cols, n, msg);
    if (!rc) rc = read_f64(d, "trim.dir_axes", nr, t->dir_axes, msg);
    if (!rc) rc = read_f64(d, "trim.limits", 3, lim, msg);
    if (!rc) rc = read_f64(d, "trim.axes", 9, axes, msg);
    if (!rc) rc = read_f64(d, "trim.C_ref", 9, t->Cref, msg);
    if (!rc) rc = read_common(t, d, newton, msg);
    int ok = 1;
    if (!rc) {
        t->u_density = slots[0];
        t->u_thrust = slots[1];
        t->n_eng = slots[2];
        t->u_ctrl = slots[3];
        if (t->u_density >= nu || t->u_ctrl >= nu || t->u_thrust + t->n_eng > nu || (t->glide != (t->n_eng == 0)))
            rc = bad(msg, "trim.slots");
        t->lo = lim[0];
        t->hi = lim[1];
        t->alpha_max = lim[2];
        for (int k = 0; k < 3; k++) {
            t->fwd[k] = axes[k];
            t->up[k] = axes[3 + k];
            t->pitch[k] = axes[6 + k];
        }
    }
    if (!rc) rc = build_pattern(t, msg);
    if (!rc) {
        size_t N = (size_t)n + 6 + NB;
        t->jv = dalloc((size_t)t->nnz, &ok);
        t->mv = dalloc((size_t)t->mnnz, &ok);
        t->z = dalloc(N, &ok); t->zacc = dalloc(N, &ok);
        t->r = dalloc(N, &ok); t->dz = dalloc(N, &ok); t->zs = dalloc(N, &ok); t->rs = dalloc(N, &ok);
        t->Y = dalloc((size_t)(NB + 1) * (size_t)t->m, &ok);
        t->u = dalloc((size_t)nu, &ok);
        t->B = dalloc((size_t)n * (size_t)nu, &ok); /* dR/du, column-major (fb_model_input_jac) */
        t->xd0 = dalloc((size_t)n, &ok);            /* a steady state's rate: zero */
        if (!ok) rc = FB_ERR_MEMORY;
    }
    if (rc) {
        if (rc == FB_ERR_MEMORY) snprintf(msg, FB_MSG_LEN, "out of memory creating the trim solver");
        fb_trim_free(t);
        return rc;
    }
    *out = t;
    return FB_OK;
}

/* ------------------------------------------------------------------ the problem */

/* body -> inertial rotation by the pitch angle th about the pitch axis, and its derivative */
static void pitch_rotation(const fb_trim *t, double th, double R[9], double dR[9])
{
    const double *k = t->pitch;
    double K[9] = {0, -k[2], k[1], k[2], 0, -k[0], -k[1], k[0], 0}, K2[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) K2[3 * i + j] = K[3 * i] * K[j] + K[3 * i + 1] * K[3 + j] + K[3 * i + 2] * K[6 + j];
    double s = sin(th), c = cos(th);
    for (int i = 0; i < 9; i++) {
        R[i] = (i % 4 == 0 ? 1.0 : 0.0) + s * K[i] + (1 - c) * K2[i];
        if (dR) dR[i] = c * K[i] + s * K2[i];
    }
}

/* C_ref^T v */
static void to_node(const fb_trim *t, const double v[3], double out[3])
{
    for (int i = 0; i < 3; i++) out[i] = t->Cref[i] * v[0] + t->Cref[3 + i] * v[1] + t->Cref[6 + i] * v[2];
}

/* targets of V_ref (node frame) and the directions D_ref at (alpha, gamma), and their
 * derivatives by alpha (velocity) and by the pitch angle (directions) */
static void targets(const fb_trim *t, double alpha, double gamma, double vt[3], double *dt, double dv[3],
                    double *dd)
{
    double vb[3], dvb[3], R[9], dR[9], ca = cos(alpha), sa = sin(alpha);
    for (int i = 0; i < 3; i++) {
        vb[i] = t->U * (ca * t->fwd[i] - sa * t->up[i]);
        dvb[i] = t->U * (-sa * t->fwd[i] - ca * t->up[i]);
    }
    to_node(t, vb, vt);
    if (dv) to_node(t, dvb, dv);
    pitch_rotation(t, alpha + gamma, R, dR);
    for (int k = 0; k < t->nd; k++) {
        const double *a = t->dir_axes + 3 * k;
        double b[3], db[3];
        for (int i = 0; i < 3; i++) { /* R^T a */
            b[i] = R[i] * a[0] + R[3 + i] * a[1] + R[6 + i] * a[2];
            db[i] = dR[i] * a[0] + dR[3 + i] * a[1] + dR[6 + i] * a[2];
        }
        to_node(t, b, dt + 3 * k);
        if (dd) to_node(t, db, dd + 3 * k);
    }
}

/* selector of longitudinal multiplier i (forward, vertical force; pitching moment) */
static void long_row(const fb_trim *t, int i, double row[6])
{
    double v[3];
    to_node(t, i == 0 ? t->fwd : i == 1 ? t->up : t->pitch, v);
    for (int k = 0; k < 6; k++) row[k] = 0.0;
    for (int k = 0; k < 3; k++) row[(i == 2 ? 3 : 0) + k] = v[k];
}

static double z_gamma(const fb_trim *t, const double *z) { return t->glide ? z[t->n + 7] : t->gamma; }

/* the input vector at z (the start's, with density, thrust per engine and the control) */
static void inputs(fb_trim *t, const double *u_base, const double *z, double *u)
{
    memcpy(u, u_base, sizeof(double) * (size_t)t->nu);
    if (t->gf_on) u[0] = t->gf;
    u[t->u_density] = t->rho;
    for (int k = 0; k < t->n_eng; k++) u[t->u_thrust + k] = z[t->n + 7] / t->n_eng;
    u[t->u_ctrl] = z[t->n + 8];
}

static int residual(fb_trim *t, const double *u_base, const double *z, double *r)
{
    int n = t->n, nr = 3 * t->nd;
    inputs(t, u_base, z, t->u);
    int rc = fb_model_f(t->model, z, t->u, r);
    if (rc) return rc;
    const double *lam = z + n;
    for (int k = 0; k < 6; k++) r[t->node_rows[k]] += lam[k];
    double vt[3], dt[3 * FB_KIN_MAX_DIR];
    targets(t, z[n + 6], z_gamma(t, z), vt, dt, NULL, NULL);
    for (int k = 0; k < nr; k++) r[t->root_rows[k]] = z[t->d_cols[k]] - dt[k];
    for (int k = 0; k < 3; k++) {
        r[n + k] = z[t->v_cols[k]] - vt[k];
        r[n + 3 + k] = z[t->w_cols[k]];
    }
    for (int i = 0; i < 3; i++) {
        double row[6], s = 0.0;
        long_row(t, i, row);
        for (int k = 0; k < 6; k++) s += row[k] * lam[k];
        r[n + 6 + i] = s;
    }
    return FB_OK;
}

/* tunnel mode: the start's inputs with the density and the tunnel flow scaled to U */
static void static_inputs(fb_trim *t, const double *u_base, double *u)
{
    memcpy(u, u_base, sizeof(double) * (size_t)t->nu);
    u[t->u_density] = t->rho;
    for (int k = 0; k < 3; k++) u[t->u_wind + k] = u_base[t->u_wind + k] * (t->U / t->start[0]);
}

static int any_residual(fb_trim *t, const double *u_base, const double *z, double *r)
{
    if (t->mode == 0) return residual(t, u_base, z, r);
    static_inputs(t, u_base, t->u);
    return fb_model_f(t->model, z, t->u, r);
}

static int static_step(fb_trim *t, const double *u_base, const double *z, const double *r, double *dz)
{
    static_inputs(t, u_base, t->u);
    int rc = fb_model_jac(t->model, z, t->u, t->jv);
    if (rc) return rc;
    if (fb_blu_factor(t->lu, t->jv)) return FB_ERR_SINGULAR;
    for (int i = 0; i < t->n; i++) dz[i] = -r[i];
    return fb_blu_solve(t->lu, dz);
}

/* column of dR/du (analytic, t->B at the current point) by the inputs in slots [s0, s0 + cnt),
 * each moved by w per unit of the border unknown; the rows of D - target and of V, Omega have none */
static void input_column(fb_trim *t, int s0, int cnt, double w, double *col)
{
    const int n = t->n;
    for (int i = 0; i < n; i++) col[i] = 0.0;
    for (int k = 0; k < cnt; k++) {
        const double *Bk = t->B + (size_t)(s0 + k) * n;
        for (int i = 0; i < n; i++) col[i] += w * Bk[i];
    }
    for (int k = 0; k < 3 * t->nd; k++) col[t->root_rows[k]] = 0.0;
    for (int k = 0; k < 6; k++) col[n + k] = 0.0;
}

/* Newton step dz = -J(z)^{-1} r by the bordered elimination (r: the residual at z) */
static int newton_step(fb_trim *t, const double *u_base, const double *z, const double *r, double *dz)
{
    int n = t->n, m = t->m, nr = 3 * t->nd;
    inputs(t, u_base, z, t->u);
    int rc = fb_model_jac(t->model, z, t->u, t->jv);
    if (rc) return rc;
    memset(t->mv, 0, sizeof(double) * (size_t)t->mnnz);
    for (int p = 0; p < t->nnz; p++)
        if (t->jmap[p] >= 0) t->mv[t->jmap[p]] = t->jv[p];
    for (int k = 0; k < t->n_ones; k++) t->mv[t->ones[k]] = 1.0;
    if (fb_blu_factor(t->lu, t->mv)) return FB_ERR_SINGULAR;
    /* the border's columns: alpha, thrust (gamma in a glide), control */
    double vt[3], dt[3 * FB_KIN_MAX_DIR], dv[3], dd[3 * FB_KIN_MAX_DIR];
    targets(t, z[n + 6], z_gamma(t, z), vt, dt, dv, dd);
    double *Ya = t->Y, *Yt = t->Y + m, *Yc = t->Y + 2 * m, *y0 = t->Y + 3 * m;
    memset(t->Y, 0, sizeof(double) * (size_t)(4 * m));
    for (int k = 0; k < nr; k++) Ya[t->root_rows[k]] = -dd[k];
    for (int k = 0; k < 3; k++) Ya[n + k] = -dv[k];
    if ((rc = fb_model_input_jac(t->model, t->xd0, z, t->u, t->B))) return rc;
    if (t->glide) {
        for (int k = 0; k < nr; k++) Yt[t->root_rows[k]] = -dd[k];
    } else {
        input_column(t, t->u_thrust, t->n_eng, 1.0 / t->n_eng, Yt);
    }
    input_column(t, t->u_ctrl, 1, 1.0, Yc);
    for (int i = 0; i < m; i++) y0[i] = -r[i];
    for (int j = 0; j < NB + 1; j++) fb_blu_solve(t->lu, t->Y + (size_t)j * m);
    /* Schur complement S p = g: S = -C Y, g = -r_border - C y0 */
    double S[NB][NB], g[NB], row[6];
    for (int i = 0; i < NB; i++) {
        long_row(t, i, row);
        double cy = 0.0;
        for (int k = 0; k < 6; k++) cy += row[k] * y0[n + k];
        g[i] = -r[m + i] - cy;
        for (int j = 0; j < NB; j++) {
            double s = 0.0;
            for (int k = 0; k < 6; k++) s += row[k] * t->Y[(size_t)j * m + n + k];
            S[i][j] = -s;
        }
    }
    int perm[NB] = {0, 1, 2};
    for (int c = 0; c < NB; c++) { /* Gaussian elimination, partial pivoting */
        int piv = c;
        for (int i = c + 1; i < NB; i++)
            if (fabs(S[i][c]) > fabs(S[piv][c])) piv = i;
        if (!(fabs(S[piv][c]) > 0) || !isfinite(S[piv][c])) return FB_ERR_SINGULAR;
        if (piv != c) {
            for (int j = 0; j < NB; j++) { double tmp = S[c][j]; S[c][j] = S[piv][j]; S[piv][j] = tmp; }
            double tmp = g[c]; g[c] = g[piv]; g[piv] = tmp;
            int ti = perm[c]; perm[c] = perm[piv]; perm[piv] = ti;
        }
        for (int i = c + 1; i < NB; i++) {
            double f = S[i][c] / S[c][c];
            for (int j = c; j < NB; j++) S[i][j] -= f * S[c][j];
            g[i] -= f * g[c];
        }
    }
    double p[NB];
    for (int c = NB - 1; c >= 0; c--) {
        double s = g[c];
        for (int j = c + 1; j < NB; j++) s -= S[c][j] * p[j];
        p[c] = s / S[c][c];
    }
    for (int i = 0; i < m; i++) dz[i] = y0[i] - Ya[i] * p[0] - Yt[i] * p[1] - Yc[i] * p[2];
    for (int j = 0; j < NB; j++) dz[m + j] = p[j];
    return FB_OK;
}

/* the scales of flexbeam.trim.trim at the condition being solved */
static void scales(fb_trim *t)
{
    int n = t->n;
    double S = t->U > 1.0 ? t->U : 1.0, F = t->force[1] * t->rho * S * S;
    if (F < t->force[0]) F = t->force[0];
    for (int i = 0; i < n; i++) {
        t->zs[i] = t->xs_c[i] * pow(F, t->xs_a[i]) * pow(S, t->xs_b[i]);
        t->rs[i] = t->rs_c[i] * pow(F, t->rs_a[i]) * pow(S, t->rs_b[i]);
    }
    if (t->mode == 1) return; /* solve_static: System.scales as they are */
    double lam[6];
    for (int k = 0; k < 6; k++) lam[k] = t->rs[t->node_rows[k]];
    for (int k = 0; k < 3 * t->nd; k++) t->rs[t->root_rows[k]] = 1.0;
    for (int k = 0; k < 6; k++) t->zs[n + k] = lam[k];
    t->zs[n + 6] = 0.1;
    double f = 1.0;
    for (int k = 0; k < 3; k++) if (lam[k] > f) f = lam[k];
    t->zs[n + 7] = t->glide ? 0.1 : f;
    t->zs[n + 8] = 0.1;
    for (int k = 0; k < 3; k++) {
        t->rs[n + k] = t->U;
        t->rs[n + 3 + k] = 1.0;
    }
    t->rs[n + 6] = lam[0];
    t->rs[n + 7] = lam[1];
    t->rs[n + 8] = lam[5];
}

static double scaled_norm(const double *v, const double *s, int N)
{
    double m = 0.0;
    for (int i = 0; i < N; i++) {
        double a = fabs(v[i]) / s[i];
        if (!(a <= m)) m = a; /* NaN propagates */
    }
    return m;
}

/* flexbeam.newton.newton on t->z at the current condition: FB_OK when converged; why not in msg */
static int newton(fb_trim *t, const double *u_base, int *iterations, double *rnorm, char *msg)
{
    int N = t->mode == 0 ? t->m + NB : t->n, rc;
    *iterations = 0;
    scales(t);
    if ((rc = any_residual(t, u_base, t->z, t->r))) {
        snprintf(msg, FB_MSG_LEN, "the residual could not be evaluated (%s)", fb_model_message(t->model));
        return rc;
    }
    double first = 0.0;
    for (int it = 0; it <= t->max_iter; it++) {
        double rn = scaled_norm(t->r, t->rs, N);
        *rnorm = rn;
        *iterations = it;
        if (it == 0) first = rn;
        if (!isfinite(rn)) {
            snprintf(msg, FB_MSG_LEN, "the residual became NaN or infinite");
            return FB_ERR_NEWTON;
        }
        if (rn < t->tol) return FB_OK;
        if (rn > t->divergence * (first > t->tol ? first : t->tol)) {
            snprintf(msg, FB_MSG_LEN, "the residual grew to %.3g (diverging)", rn);
            return FB_ERR_NEWTON;
        }
        if (it == t->max_iter) break;
        rc = t->mode == 0 ? newton_step(t, u_base, t->z, t->r, t->dz) : static_step(t, u_base, t->z, t->r, t->dz);
        if (rc) {
            snprintf(msg, FB_MSG_LEN, rc == FB_ERR_SINGULAR ? "singular Jacobian" : "the Jacobian could not be "
                     "evaluated (%s)", fb_model_message(t->model));
            return FB_ERR_NEWTON;
        }
        for (int i = 0; i < N; i++)
            if (!isfinite(t->dz[i])) {
                snprintf(msg, FB_MSG_LEN, "the Newton step is not finite (singular Jacobian)");
                return FB_ERR_NEWTON;
            }
        for (int i = 0; i < N; i++) t->z[i] += t->dz[i];
        if ((rc = any_residual(t, u_base, t->z, t->r))) {
            snprintf(msg, FB_MSG_LEN, "the residual could not be evaluated (%s)", fb_model_message(t->model));
            return FB_ERR_NEWTON;
        }
        double step = scaled_norm(t->dz, t->zs, N);
        if (step < t->tol) {
            rn = scaled_norm(t->r, t->rs, N);
            *rnorm = rn;
            *iterations = it + 1;
            if (rn < sqrt(t->tol)) return FB_OK;
            snprintf(msg, FB_MSG_LEN, "the step stalled with a large residual");
            return FB_ERR_NEWTON;
        }
    }
    snprintf(msg, FB_MSG_LEN, "no convergence in %d iterations", t->max_iter);
    return FB_ERR_NEWTON;
}

static void set_condition(fb_trim *t, double s, double U, double rho, double gamma)
{
    t->U = t->start[0] + s * (U - t->start[0]);
    t->rho = t->start[1] + s * (rho - t->start[1]);
    t->gamma = t->start[2] + s * (gamma - t->start[2]);
}

static void attitude(const fb_trim *t, double pitch, double q[4])
{
    double R[9], A[9];
    pitch_rotation(t, pitch, R, NULL);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) A[3 * i + j] = R[3 * i] * t->Cref[j] + R[3 * i + 1] * t->Cref[3 + j] + R[3 * i + 2] * t->Cref[6 + j];
    fb_matrix_quat(A, q);
}

void fb_trim_start_report(const fb_trim *t, double *report, double q[4])
{
    if (!t) return;
    const double *s = t->start;
    if (report) {
        double r[FB_TRIM_REPORT_LEN] = {s[3], s[3] + s[2], s[4], s[5], s[2], s[0], s[1], 0.0, 0.0, 0.0};
        memcpy(report, r, sizeof r);
    }
    if (q && t->mode == 0) attitude(t, s[3] + s[2], q);
}

int fb_trim_mode(const fb_trim *t) { return t ? t->mode : -1; }

/* flexbeam.analysis.newton.continuation: march a parameter from 0 to 1 (the full step first, a
 * failed step halved, a converged one letting the next double, down to the data's smallest step),
 * Newton from the last converged point t->zacc at each; weight = 1: the parameter is the weight
 * fraction (the condition set), else the flight condition from the start trim's to (U, rho,
 * gamma), the velocities scaled with the airspeed (as flexbeam.analysis.trim.trim restarts).
 * Returns the parameter reached (1: converged, t->zacc the solution); the work in total, steps,
 * the last residual norm in rnorm, the last failure's parameter and reason in failed_at, why. */
static double march(fb_trim *t, const double *u_base, int weight, double U, double rho, double gamma, int *total,
                    int *steps, double *rnorm, double *failed_at, char *why)
{
    const int N = t->mode == 0 ? t->m + NB : t->n;
    double s = 0.0, ds = 1.0, U_acc = t->start[0];
    while (s < 1.0) {
        double target = s + ds < 1.0 ? s + ds : 1.0;
        int its = 0;
        if (weight)
            t->gf = target;
        else
            set_condition(t, target, U, rho, gamma);
        memcpy(t->z, t->zacc, sizeof(double) * (size_t)N);
        if (!weight)
            for (int k = 0; k < 3 * t->n_nodes; k++) t->z[t->vel_cols[k]] *= t->U / U_acc;
        int rc = newton(t, u_base, &its, rnorm, why);
        *total += its;
        if (rc == FB_OK) {
            s = target;
            U_acc = t->U;
            memcpy(t->zacc, t->z, sizeof(double) * (size_t)N);
            (*steps)++;
            ds = 2 * ds < 1.0 ? 2 * ds : 1.0;
            continue;
        }
        *failed_at = target;
        ds *= 0.5;
        if (ds < t->min_step) break;
    }
    return s;
}

int fb_trim_solve_from(fb_trim *t, const double *u_base, double U, double rho, double gamma, const double *z0,
                       int weight_march, double tol, int max_iter, double *z, double *info, char *msg)
{
    if (!t || !u_base || !z0 || !z || !info || t->mode != 0) {
        if (msg) snprintf(msg, FB_MSG_LEN, "fb_trim_solve_from: NULL argument or a tunnel-mode solver");
        return FB_ERR_INPUT;
    }
    if (!(isfinite(U) && U > 0) || !(isfinite(rho) && rho > 0) || !isfinite(gamma)) {
        snprintf(msg, FB_MSG_LEN, "trim: airspeed %g m/s and density %g kg/m^3 must be positive and finite", U, rho);
        return FB_ERR_INPUT;
    }
    if (!(tol > 0 && tol < 1) || max_iter < 1 || max_iter > 1000) {
        snprintf(msg, FB_MSG_LEN, "trim: tolerance %g must be in (0, 1) and max_iter %d in 1..1000", tol, max_iter);
        return FB_ERR_INPUT;
    }
    const int N = t->m + NB;
    const double tol_data = t->tol;
    const int max_iter_data = t->max_iter;
    t->tol = tol;
    t->max_iter = max_iter;
    t->U = U;
    t->rho = rho;
    t->gamma = gamma;
    memcpy(t->zacc, z0, sizeof(double) * (size_t)N);
    double s = 0.0, rnorm = 0.0, failed_at = 1.0;
    int total = 0, steps = 0;
    char why[FB_MSG_LEN] = "";
    t->gf_on = 1;
    if (weight_march) {
        s = march(t, u_base, 1, U, rho, gamma, &total, &steps, &rnorm, &failed_at, why);
    } else { /* one Newton solve at the full weight (a restart) */
        t->gf = 1.0;
        memcpy(t->z, t->zacc, sizeof(double) * (size_t)N);
        if (newton(t, u_base, &total, &rnorm, why) == FB_OK) {
            memcpy(t->zacc, t->z, sizeof(double) * (size_t)N);
            s = 1.0;
            steps = 1;
        }
    }
    t->gf_on = 0;
    t->tol = tol_data;
    t->max_iter = max_iter_data;
    info[0] = (double)total;
    info[1] = rnorm;
    info[2] = (double)steps;
    info[3] = s;
    memcpy(z, t->zacc, sizeof(double) * (size_t)N);
    if (s < 1.0) {
        if (weight_march)
            snprintf(msg, FB_MSG_LEN, "weight fraction %.3f: %.400s", failed_at, why);
        else
            snprintf(msg, FB_MSG_LEN, "%.500s", why);
        return FB_ERR_NEWTON;
    }
    msg[0] = '\0';
    return FB_OK;
}

int fb_trim_solve(fb_trim *t, const double *u_base, double U, double rho, double gamma, double *x, double *u,
                  double q[4], double *report, char *msg)
{
    if (!t || !u_base || !x || !u || !q || !report) {
        if (msg) snprintf(msg, FB_MSG_LEN, "fb_trim_solve: NULL argument");
        return FB_ERR_INPUT;
    }
    if (!(isfinite(U) && U > 0) || !(isfinite(rho) && rho > 0)) {
        snprintf(msg, FB_MSG_LEN, "trim: airspeed %g m/s and density %g kg/m^3 must be positive and finite", U, rho);
        return FB_ERR_INPUT;
    }
    if (!(isfinite(gamma) && fabs(gamma) < 0.5 * 3.14159265358979323846)) {
        snprintf(msg, FB_MSG_LEN, "trim: the flight-path angle %g rad must be finite and within +-pi/2", gamma);
        return FB_ERR_INPUT;
    }
    int n = t->n, N = t->mode == 0 ? t->m + NB : n;
    if (t->glide || t->mode == 1) gamma = t->start[2]; /* solved for / none: only the march's end point */
    /* the start trim as z */
    memset(t->zacc, 0, sizeof(double) * (size_t)N);
    memcpy(t->zacc, t->x0, sizeof(double) * (size_t)n);
    if (t->mode == 0) {
        t->zacc[n + 6] = t->start[3];
        t->zacc[n + 7] = t->glide ? t->start[2] : t->start[4];
        t->zacc[n + 8] = t->start[5];
    }
    double rnorm = 0.0, failed_at = 0.0;
    int total = 0, steps = 0;
    char why[FB_MSG_LEN] = "";
    double s = march(t, u_base, 0, U, rho, gamma, &total, &steps, &rnorm, &failed_at, why);
    if (s < 1.0 && t->mode == 1) {
        snprintf(msg, FB_MSG_LEN, "static equilibrium in a %g m/s tunnel flow, density %g kg/m^3 did not converge: "
                 "from the start's (%g m/s, %g kg/m^3) the march reached %.3f of the way (at %.3f: %.150s). The wing "
                 "may diverge at that speed", U, rho, t->start[0], t->start[1], s, failed_at, why);
        return FB_ERR_NEWTON;
    }
    if (t->mode == 1) {
        memcpy(x, t->zacc, sizeof(double) * (size_t)n);
        static_inputs(t, u_base, u);
        double r[FB_TRIM_REPORT_LEN] = {0.0, 0.0, 0.0, 0.0, 0.0, U, rho, rnorm, (double)total, (double)steps};
        memcpy(report, r, sizeof r);
        msg[0] = '\0';
        return FB_OK;
    }
    if (s < 1.0) {
        snprintf(msg, FB_MSG_LEN, "trim at %g m/s, density %g kg/m^3, flight-path angle %g rad did not converge: from "
                 "the start trim (%g m/s, %g kg/m^3, %g rad) the march reached %.3f of the way (at %.3f: %.150s). The "
                 "airspeed may be too low for the lift available, or the trim control may saturate",
                 U, rho, gamma, t->start[0], t->start[1], t->start[2], s, failed_at, why);
        return FB_ERR_NEWTON;
    }
    const double *z = t->zacc;
    double alpha = z[n + 6], g = t->glide ? z[n + 7] : gamma, thrust = t->glide ? 0.0 : z[n + 7], delta = z[n + 8];
    const double deg = 180.0 / 3.14159265358979323846;
    if (!(delta >= t->lo && delta <= t->hi)) {
        snprintf(msg, FB_MSG_LEN, "trim needs %s = %.2f deg, outside its limits [%.1f, %.1f] deg: the control "
                 "saturates at %g m/s", t->control, delta * deg, t->lo * deg, t->hi * deg, U);
        return FB_ERR_NEWTON;
    }
    if (fabs(alpha) > t->alpha_max) {
        snprintf(msg, FB_MSG_LEN, "trim needs an angle of attack of %.1f deg: the airspeed %g m/s is too low for "
                 "the lift available", alpha * deg, U);
        return FB_ERR_NEWTON;
    }
    memcpy(x, z, sizeof(double) * (size_t)n);
    inputs(t, u_base, z, u);
    attitude(t, alpha + g, q);
    double r[FB_TRIM_REPORT_LEN] = {alpha, alpha + g, thrust, delta, g, U, rho, rnorm, (double)total, (double)steps};
    memcpy(report, r, sizeof r);
    msg[0] = '\0';
    return FB_OK;
}
