/* The implicit time stepper; see march.h.  The order of operations follows
 * flexbeam/integrate.py (Stepper._coefficients, _solve, _step) so that the two agree to
 * rounding; only the linear solver differs. */
#include "march.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lu.h"

#define HEADER 7               /* magic, version, n, nu, t, dt_prev, has_prev */
#define FAILED (-1)            /* internal: this attempt did not converge (halve the step) */
#define N_FACTORS 2            /* Newton factors kept, one per coefficient a (see factor) */

/* One march state: what MarchState holds. */
typedef struct state {
    double t, dt_prev;
    int has_prev;
    double *x, *xdot, *x_prev, *u; /* n, n, n, nu */
    double position[3], quaternion[4];
} state;

/* A factor of a E(uE_fac) + dR/dx(x_jac, u_jac) with its key a.  Two are kept, the one in
 * use (cur) and the one used before it: after an input jump the implicit Euler restart
 * (a = 1 / dt) and the BDF2 steps that follow (a = 3 / (2 dt)) each find their own factor
 * again, instead of refactorising twice per restart (Stepper._factors). */
typedef struct factor {
    fb_lu *lu;
    int valid;
    double a;
    double *x_jac, *u_jac, *uE_fac;
} factor;

struct fb_march {
    fb_dae dae;                    /* copy; colptr/rowidx point to our copies */
    int n, nu, nnz;
    int *colptr, *rowidx;
    int method, max_iter, max_halvings, reuse, n_keys;
    double tol;
    double *x_scale;               /* n */
    int *keys;                     /* n_keys input indices E depends on */
    fb_kinematics kin;
    double *Ev, *Jv, *Sv;          /* E values, Jacobian / Newton matrix values, scratch (nnz) */
    int E_valid;                   /* Ev holds E(u_E) */
    double *u_E;                   /* nu */
    factor fac[N_FACTORS];         /* fac[cur] in use, the other the one used before it */
    int cur;
    state s, backup;               /* the march state, and a copy kept during a step */
    int has_state;
    double *xn, *c, *xd, *r, *fx;  /* Newton iterate, history term, rates, residual / step, f (n each) */
    fb_march_stats stats;
    double fail_t, fail_dt, fail_res;
    char msg[FB_MSG_LEN];
};

/* ------------------------------------------------------------------ small helpers */

static void set_msg(char *msg, const char *text)
{
    if (msg) {
        snprintf(msg, FB_MSG_LEN, "%s", text);
    }
}

static int all_finite(const double *v, int n)
{
    int i;
    for (i = 0; i < n; i++) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

/* A callback's nonzero code as returned to the caller: negative codes (outside the contract)
 * become FB_ERR_DATA, so they cannot be mistaken for the internal FAILED. */
static int callback_code(int rc)
{
    return rc < 0 ? FB_ERR_DATA : rc;
}

static void copy_state(state *dst, const state *src, int n, int nu)
{
    dst->t = src->t;
    dst->dt_prev = src->dt_prev;
    dst->has_prev = src->has_prev;
    memcpy(dst->x, src->x, sizeof(double) * (size_t)n);
    memcpy(dst->xdot, src->xdot, sizeof(double) * (size_t)n);
    memcpy(dst->x_prev, src->x_prev, sizeof(double) * (size_t)n);
    memcpy(dst->u, src->u, sizeof(double) * (size_t)nu);
    memcpy(dst->position, src->position, sizeof src->position);
    memcpy(dst->quaternion, src->quaternion, sizeof src->quaternion);
}

/* ------------------------------------------------------------------ creation */

static int check_options(const fb_dae *dae, const fb_march_options *o, char *msg)
{
    int i;
    if (o->method != FB_METHOD_BDF2 && o->method != FB_METHOD_TRAPEZOID) {
        set_msg(msg, "march: method must be FB_METHOD_BDF2 (0) or FB_METHOD_TRAPEZOID (1)");
        return FB_ERR_INPUT;
    }
    if (!(o->tol > 0) || !isfinite(o->tol) || o->max_iter < 1 || o->max_halvings < 0 || o->max_halvings > 60) {
        set_msg(msg, "march: need tol > 0, max_iter >= 1 and 0 <= max_halvings <= 60");
        return FB_ERR_INPUT;
    }
    if (!o->x_scale || (o->n_rate_keys > 0 && !o->rate_keys) || o->n_rate_keys < 0) {
        set_msg(msg, "march: x_scale (and rate_keys when n_rate_keys > 0) must be given");
        return FB_ERR_INPUT;
    }
    for (i = 0; i < dae->n; i++) {
        if (!(o->x_scale[i] > 0) || !isfinite(o->x_scale[i])) {
            if (msg) {
                snprintf(msg, FB_MSG_LEN, "march: x_scale[%d] = %g must be positive and finite", i, o->x_scale[i]);
            }
            return FB_ERR_INPUT;
        }
    }
    for (i = 0; i < o->n_rate_keys; i++) {
        if (o->rate_keys[i] < 0 || o->rate_keys[i] >= dae->nu) {
            if (msg) {
                snprintf(msg, FB_MSG_LEN, "march: rate_keys[%d] = %d outside the %d inputs", i, o->rate_keys[i],
                         dae->nu);
            }
            return FB_ERR_INPUT;
        }
    }
    return fb_kinematics_check(&o->kin, dae->n, msg);
}

static int check_dae(const fb_dae *dae, char *msg)
{
    if (!dae || dae->n <= 0 || dae->nu < 0 || !dae->colptr || !dae->rowidx || !dae->f || !dae->jac
        || !dae->rate) {
        set_msg(msg, "march: the fb_dae is incomplete (n <= 0, nu < 0, or a NULL pattern or callback)");
        return FB_ERR_INPUT;
    }
    if (dae->colptr[0] != 0 || dae->colptr[dae->n] != dae->nnz) {
        set_msg(msg, "march: the fb_dae pattern is inconsistent (colptr[0] != 0 or colptr[n] != nnz)");
        return FB_ERR_INPUT;
    }
    return FB_OK;
}

static double *alloc_doubles(size_t count, int *ok)
{
    double *p = calloc(count > 0 ? count : 1, sizeof(double));
    if (!p) {
        *ok = 0;
    }
    return p;
}

static void alloc_state(state *s, int n, int nu, int *ok)
{
    s->x = alloc_doubles((size_t)n, ok);
    s->xdot = alloc_doubles((size_t)n, ok);
    s->x_prev = alloc_doubles((size_t)n, ok);
    s->u = alloc_doubles((size_t)nu, ok);
}

static void free_state(state *s)
{
    free(s->x);
    free(s->xdot);
    free(s->x_prev);
    free(s->u);
}

int fb_march_create(const fb_dae *dae, const fb_march_options *opt, fb_march **out, char *msg)
{
    fb_march *m;
    int rc, ok = 1, n, nu, nnz;
    if (!out || !opt) {
        set_msg(msg, "march: NULL options or output pointer");
        return FB_ERR_INPUT;
    }
    *out = NULL;
    if ((rc = check_dae(dae, msg)) || (rc = check_options(dae, opt, msg))) {
        return rc;
    }
    n = dae->n, nu = dae->nu, nnz = dae->nnz;
    m = calloc(1, sizeof *m);
    if (!m) {
        set_msg(msg, "march: out of memory");
        return FB_ERR_MEMORY;
    }
    m->n = n, m->nu = nu, m->nnz = nnz;
    m->dae = *dae;
    m->method = opt->method, m->tol = opt->tol, m->max_iter = opt->max_iter;
    m->max_halvings = opt->max_halvings, m->reuse = opt->reuse != 0, m->n_keys = opt->n_rate_keys;
    m->kin = opt->kin;
    m->colptr = malloc(sizeof(int) * (size_t)(n + 1));
    m->rowidx = malloc(sizeof(int) * (size_t)(nnz > 0 ? nnz : 1));
    m->keys = malloc(sizeof(int) * (size_t)(m->n_keys > 0 ? m->n_keys : 1));
    ok = m->colptr && m->rowidx && m->keys;
    m->x_scale = alloc_doubles((size_t)n, &ok);
    m->Ev = alloc_doubles((size_t)nnz, &ok);
    m->Jv = alloc_doubles((size_t)nnz, &ok);
    m->Sv = alloc_doubles((size_t)nnz, &ok);
    m->u_E = alloc_doubles((size_t)nu, &ok);
    for (int k = 0; k < N_FACTORS; k++) {
        m->fac[k].x_jac = alloc_doubles((size_t)n, &ok);
        m->fac[k].u_jac = alloc_doubles((size_t)nu, &ok);
        m->fac[k].uE_fac = alloc_doubles((size_t)nu, &ok);
    }
    m->xn = alloc_doubles((size_t)n, &ok);
    m->c = alloc_doubles((size_t)n, &ok);
    m->xd = alloc_doubles((size_t)n, &ok);
    m->r = alloc_doubles((size_t)n, &ok);
    m->fx = alloc_doubles((size_t)n, &ok);
    alloc_state(&m->s, n, nu, &ok);
    alloc_state(&m->backup, n, nu, &ok);
    if (!ok) {
        fb_march_free(m);
        set_msg(msg, "march: out of memory");
        return FB_ERR_MEMORY;
    }
    memcpy(m->colptr, dae->colptr, sizeof(int) * (size_t)(n + 1));
    memcpy(m->rowidx, dae->rowidx, sizeof(int) * (size_t)nnz);
    memcpy(m->keys, opt->rate_keys, sizeof(int) * (size_t)m->n_keys);
    memcpy(m->x_scale, opt->x_scale, sizeof(double) * (size_t)n);
    m->dae.colptr = m->colptr;
    m->dae.rowidx = m->rowidx;
    for (int k = 0; k < N_FACTORS; k++) {
        rc = fb_lu_create(n, m->colptr, m->rowidx, &m->fac[k].lu, msg);
        if (rc) {
            fb_march_free(m);
            return rc;
        }
    }
    *out = m;
    return FB_OK;
}

int fb_march_configure(fb_march *m, int method, double tol, int max_iter, int max_halvings)
{
    if (!m) return FB_ERR_INPUT;
    if ((method != FB_METHOD_BDF2 && method != FB_METHOD_TRAPEZOID) || !(tol > 0) || !isfinite(tol) || max_iter < 1 ||
        max_halvings < 0 || max_halvings > 60) {
        set_msg(m->msg, "march: need method 0 or 1, tol > 0, max_iter >= 1 and 0 <= max_halvings <= 60");
        return FB_ERR_INPUT;
    }
    m->method = method, m->tol = tol, m->max_iter = max_iter, m->max_halvings = max_halvings;
    return FB_OK;
}

void fb_march_free(fb_march *m)
{
    if (!m) {
        return;
    }
    for (int k = 0; k < N_FACTORS; k++) {
        fb_lu_free(m->fac[k].lu);
        free(m->fac[k].x_jac);
        free(m->fac[k].u_jac);
        free(m->fac[k].uE_fac);
    }
    free(m->colptr);
    free(m->rowidx);
    free(m->keys);
    free(m->x_scale);
    free(m->Ev);
    free(m->Jv);
    free(m->Sv);
    free(m->u_E);
    free(m->xn);
    free(m->c);
    free(m->xd);
    free(m->r);
    free(m->fx);
    free_state(&m->s);
    free_state(&m->backup);
    free(m);
}

int fb_march_init(fb_march *m, double t, const double *x, const double *xdot, const double *u,
                  const double position[3], const double quaternion[4])
{
    static const double origin[3] = {0.0, 0.0, 0.0}, identity[4] = {1.0, 0.0, 0.0, 0.0};
    const double *pos = position ? position : origin, *q = quaternion ? quaternion : identity;
    if (!x || !u || !isfinite(t) || !all_finite(x, m->n) || (xdot && !all_finite(xdot, m->n))
        || !all_finite(u, m->nu) || !all_finite(pos, 3) || !all_finite(q, 4)) {
        set_msg(m->msg, "march: initial state missing or not finite");
        return FB_ERR_INPUT;
    }
    m->s.t = t;
    m->s.dt_prev = 0.0;
    m->s.has_prev = 0;
    memcpy(m->s.x, x, sizeof(double) * (size_t)m->n);
    if (xdot) {
        memcpy(m->s.xdot, xdot, sizeof(double) * (size_t)m->n);
    } else {
        memset(m->s.xdot, 0, sizeof(double) * (size_t)m->n);
    }
    memcpy(m->s.x_prev, x, sizeof(double) * (size_t)m->n); /* unused while has_prev == 0 */
    memcpy(m->s.u, u, sizeof(double) * (size_t)m->nu);
    memcpy(m->s.position, pos, sizeof m->s.position);
    memcpy(m->s.quaternion, q, sizeof m->s.quaternion);
    m->has_state = 1;
    m->msg[0] = '\0';
    return FB_OK;
}

/* ------------------------------------------------------------------ the Newton solve */

/* xdot_new = a x_new + c (Stepper._coefficients): implicit Euler at a (re)start, without
 * history or beyond the step-ratio bound 1 + sqrt(2) of variable-step BDF2. */
static double coefficients(fb_march *m, double dt, int first)
{
    const state *s = &m->s;
    double a, w;
    int i;
    if (m->method == FB_METHOD_TRAPEZOID) {
        a = 2.0 / dt;
        for (i = 0; i < m->n; i++) {
            m->c[i] = -a * s->x[i] - s->xdot[i];
        }
        return a;
    }
    w = s->dt_prev > 0 ? dt / s->dt_prev : INFINITY;
    if (first || !s->has_prev || w > 1 + sqrt(2.0)) {
        for (i = 0; i < m->n; i++) {
            m->c[i] = -s->x[i] / dt;
        }
        return 1.0 / dt;
    }
    a = (1 + 2 * w) / ((1 + w) * dt);
    for (i = 0; i < m->n; i++) {
        m->c[i] = (-(1 + w) * s->x[i] + w * w / (1 + w) * s->x_prev[i]) / dt;
    }
    return a;
}

/* E(u), re-evaluated when an input it depends on changed (Stepper._rate_matrix). */
static int rate_matrix(fb_march *m, const double *u)
{
    int k, same = m->E_valid, rc;
    for (k = 0; same && k < m->n_keys; k++) {
        same = u[m->keys[k]] == m->u_E[m->keys[k]];
    }
    if (same) {
        return FB_OK;
    }
    m->E_valid = 0;
    rc = callback_code(m->dae.rate(m->dae.ctx, u, m->Ev));
    if (rc) {
        snprintf(m->msg, FB_MSG_LEN, "march: the model's rate-matrix callback failed (code %d) at t = %g s", rc,
                 m->s.t);
        return rc;
    }
    memcpy(m->u_E, u, sizeof(double) * (size_t)m->nu);
    m->E_valid = 1;
    return FB_OK;
}

/* r = E xd + f(x, u), the product in CSC column order (as scipy's). */
static int residual(fb_march *m, const double *x, const double *xd, const double *u)
{
    int j, k, rc;
    rc = callback_code(m->dae.f(m->dae.ctx, x, u, m->fx));
    if (rc) {
        snprintf(m->msg, FB_MSG_LEN, "march: the model's residual callback failed (code %d) at t = %g s", rc,
                 m->s.t);
        return rc;
    }
    memset(m->r, 0, sizeof(double) * (size_t)m->n);
    for (j = 0; j < m->n; j++) {
        for (k = m->colptr[j]; k < m->colptr[j + 1]; k++) {
            m->r[m->rowidx[k]] += m->Ev[k] * xd[j];
        }
    }
    for (j = 0; j < m->n; j++) {
        m->r[j] = m->r[j] + m->fx[j];
    }
    return FB_OK;
}

/* Forget every factor (a failed step: the next one factorises afresh). */
static void drop_factors(fb_march *m)
{
    for (int k = 0; k < N_FACTORS; k++) {
        m->fac[k].valid = 0;
    }
}

/* Make fac[cur] the factor of key a if one is kept (returns 1), else the slot to factorise
 * into: the one not in use if the one in use is valid, so that it is kept (returns 0). */
static int select_factor(fb_march *m, double a)
{
    int k;
    for (k = 0; k < N_FACTORS; k++) {
        int j = (m->cur + k) % N_FACTORS;
        if (m->fac[j].valid && m->fac[j].a == a) {
            m->cur = j;
            return 1;
        }
    }
    if (m->fac[m->cur].valid) {
        m->cur = (m->cur + 1) % N_FACTORS;
    }
    return 0;
}

/* Factorise a E(uE) + dR/dx(x, u) with E values Ev (which may be m->Sv) into fac[cur].
 * Returns FB_OK, FAILED (singular: the factor is dropped) or a callback's code. */
static int factorize(fb_march *m, double a, const double *Ev, const double *x, const double *u, const double *uE)
{
    factor *f = &m->fac[m->cur];
    int k, rc = callback_code(m->dae.jac(m->dae.ctx, x, u, m->Jv));
    if (rc) {
        snprintf(m->msg, FB_MSG_LEN, "march: the model's Jacobian callback failed (code %d) at t = %g s", rc,
                 m->s.t);
        return rc;
    }
    m->stats.jacobians++;
    for (k = 0; k < m->nnz; k++) {
        m->Jv[k] = a * Ev[k] + m->Jv[k];
    }
    f->valid = 0;
    if (fb_lu_factor(f->lu, m->Jv)) {
        return FAILED;
    }
    m->stats.factorizations++;
    f->valid = 1;
    f->a = a;
    memcpy(f->x_jac, x, sizeof(double) * (size_t)m->n);
    memcpy(f->u_jac, u, sizeof(double) * (size_t)m->nu);
    memcpy(f->uE_fac, uE, sizeof(double) * (size_t)m->nu);
    return FB_OK;
}

/* max_i |dx_i| / x_scale_i, NaN if any is NaN (as numpy's max). */
static double scaled_norm(const fb_march *m, const double *dx)
{
    double norm = 0.0;
    int i;
    for (i = 0; i < m->n; i++) {
        double v = fabs(dx[i]) / m->x_scale[i];
        if (v > norm || isnan(v)) {
            norm = v;
            if (isnan(v)) {
                break;
            }
        }
    }
    return norm;
}

/* Newton iterations for one step (Stepper._solve): the solution in m->xn and FB_OK, FAILED
 * (with *res the last scaled step) or a callback's code.  The march state is not changed. */
static int solve_step(fb_march *m, const double *u, double dt, int first, double a, double *res)
{
    const int n = m->n;
    double rate = 0.0, dx_prev = 0.0, norm;
    int have_prev = 0, it, i, rc;
    double *x = m->xn;
    *res = INFINITY;
    if ((rc = rate_matrix(m, u))) {
        return rc;
    }
    for (i = 0; i < n; i++) { /* predictor */
        x[i] = first ? m->s.x[i] : m->s.x[i] + dt * m->s.xdot[i];
    }
    for (it = 0; it < m->max_iter; it++) {
        for (i = 0; i < n; i++) {
            m->xd[i] = a * x[i] + m->c[i];
        }
        if ((rc = residual(m, x, m->xd, u))) {
            return rc;
        }
        if (!all_finite(m->r, n)) {
            *res = INFINITY;
            return FAILED;
        }
        if (!select_factor(m, a) || !m->reuse || rate > 0.3) {
            rc = factorize(m, a, m->Ev, x, u, m->u_E);
            if (rc) {
                *res = INFINITY;
                return rc;
            }
            rate = 0.0;
        }
        for (i = 0; i < n; i++) {
            m->r[i] = -m->r[i];
        }
        if ((rc = fb_lu_solve(m->fac[m->cur].lu, m->r))) {
            *res = INFINITY;
            return rc;
        }
        for (i = 0; i < n; i++) {
            x[i] = x[i] + m->r[i];
        }
        m->stats.iterations++;
        norm = scaled_norm(m, m->r);
        if (have_prev && dx_prev > 0) {
            rate = norm / dx_prev;
        }
        dx_prev = norm;
        have_prev = 1;
        *res = norm;
        if (norm < m->tol) {
            return FB_OK;
        }
        if (!isfinite(norm) || norm > 1e6) {
            return FAILED;
        }
    }
    drop_factors(m); /* force a fresh factorisation next time */
    return FAILED;
}

/* ------------------------------------------------------------------ stepping */

/* One attempt of a step of dt; on success the march state advances.  FB_OK, FAILED or an
 * error code. */
static int attempt(fb_march *m, const double *u, double dt, int restart, double *res)
{
    state *s = &m->s;
    double a = coefficients(m, dt, restart), q[4], pos[3], *tmp;
    int i, rc = solve_step(m, u, dt, restart, a, res);
    if (rc) {
        return rc;
    }
    for (i = 0; i < m->n; i++) { /* the new rates: xdot = a x_new + c (c still of this step) */
        m->c[i] = a * m->xn[i] + m->c[i];
    }
    if (!all_finite(m->xn, m->n) || !all_finite(m->c, m->n)) { /* overflow: never a NaN state */
        *res = INFINITY;
        return FAILED;
    }
    rc = fb_kinematics_step(&m->kin, s->quaternion, s->position, s->x, m->xn, dt,
                            (restart || !s->has_prev) ? 0.0 : 0.5, q, pos);
    if (rc) {
        snprintf(m->msg, FB_MSG_LEN, "march: the carried directions are degenerate at t = %g s (no attitude "
                 "can be fitted to them)", s->t + dt);
        return rc;
    }
    /* rotate buffers: x_prev <- x, x <- x_new, xdot <- rates (the old buffers become scratch) */
    tmp = s->x_prev;
    s->x_prev = s->x;
    s->x = m->xn;
    m->xn = tmp;
    tmp = s->xdot;
    s->xdot = m->c;
    m->c = tmp;
    s->t = s->t + dt;
    s->dt_prev = dt;
    s->has_prev = 1;
    memcpy(s->u, u, sizeof(double) * (size_t)m->nu);
    memcpy(s->quaternion, q, sizeof q);
    memcpy(s->position, pos, sizeof pos);
    m->stats.steps++;
    return FB_OK;
}

/* A step with recursive halving (Stepper._step). */
static int advance(fb_march *m, const double *u, double dt, int restart, int depth)
{
    double res;
    int rc = attempt(m, u, dt, restart, &res);
    if (rc != FAILED) {
        return rc;
    }
    m->stats.rejected++;
    drop_factors(m);
    if (depth >= m->max_halvings) {
        m->fail_t = m->s.t, m->fail_dt = dt, m->fail_res = res;
        snprintf(m->msg, FB_MSG_LEN, "time step from t = %.6g s failed after %d halvings (step %.3g s, scaled "
                 "Newton step %.3g); the motion may be diverging, or the inputs too abrupt", m->s.t, depth, dt, res);
        return FB_ERR_NEWTON;
    }
    rc = advance(m, u, 0.5 * dt, restart, depth + 1);
    if (rc) {
        return rc;
    }
    return advance(m, u, 0.5 * dt, 0, depth + 1);
}

int fb_march_step(fb_march *m, const double *u, double dt, int restart)
{
    int rc;
    m->msg[0] = '\0';
    if (!m->has_state) {
        set_msg(m->msg, "march: no state yet (call fb_march_init or fb_march_set_state first)");
        return FB_ERR_STATE;
    }
    if (!u || !all_finite(u, m->nu)) {
        snprintf(m->msg, FB_MSG_LEN, "inputs are not finite at t = %g s", m->s.t);
        m->fail_t = m->s.t, m->fail_dt = dt, m->fail_res = INFINITY;
        return FB_ERR_INPUT;
    }
    if (!(dt > 0) || !isfinite(dt)) {
        snprintf(m->msg, FB_MSG_LEN, "time step dt = %g s at t = %g s must be positive and finite", dt, m->s.t);
        m->fail_t = m->s.t, m->fail_dt = dt, m->fail_res = INFINITY;
        return FB_ERR_INPUT;
    }
    copy_state(&m->backup, &m->s, m->n, m->nu);
    rc = advance(m, u, dt, restart != 0, 0);
    if (rc) {
        copy_state(&m->s, &m->backup, m->n, m->nu);
    }
    return rc;
}

/* ------------------------------------------------------------------ state access */

size_t fb_march_state_len(const fb_march *m)
{
    return HEADER + 3 * (size_t)m->n + (size_t)m->nu + 7;
}

size_t fb_march_save_len(const fb_march *m)
{
    return fb_march_state_len(m) + 1 + (size_t)m->nu + N_FACTORS * (2 + (size_t)m->n + 2 * (size_t)m->nu);
}

/* Write n doubles from src at *p and advance it. */
static void put(double **p, const double *src, int n)
{
    memcpy(*p, src, sizeof(double) * (size_t)n);
    *p += n;
}

static void get(const double **p, double *dst, int n)
{
    memcpy(dst, *p, sizeof(double) * (size_t)n);
    *p += n;
}

int fb_march_get_state(const fb_march *m, double *buf, size_t len)
{
    double *p = buf;
    const state *s = &m->s;
    if (!m->has_state || !buf || len < fb_march_state_len(m)) {
        return FB_ERR_STATE;
    }
    *p++ = FB_MARCH_MAGIC, *p++ = FB_MARCH_VERSION, *p++ = m->n, *p++ = m->nu;
    *p++ = s->t, *p++ = s->dt_prev, *p++ = s->has_prev;
    put(&p, s->x, m->n);
    put(&p, s->xdot, m->n);
    put(&p, s->x_prev, m->n);
    put(&p, s->u, m->nu);
    put(&p, s->position, 3);
    put(&p, s->quaternion, 4);
    return FB_OK;
}

/* Why a march state image is not one this stepper can be in, or NULL: header, sizes, finite
 * values, |t| <= FB_TIME_MAX, dt_prev >= 0, |position| <= FB_POSITION_MAX, a unit quaternion
 * (to FB_QUATERNION_TOL); with the caches (len = fb_march_save_len), their flags 0 or 1, finite
 * values and a positive coefficient of every factor. */
static const char *invalid_image(const fb_march *m, const double *buf, size_t len)
{
    const size_t body = fb_march_state_len(m), n = (size_t)m->n, nu = (size_t)m->nu;
    if (!buf || (len != body && len != fb_march_save_len(m))) return "a length other than this stepper's";
    if (buf[0] != FB_MARCH_MAGIC || buf[1] != FB_MARCH_VERSION || buf[2] != m->n || buf[3] != m->nu)
        return "a wrong magic, version or sizes";
    if (!all_finite(buf + 4, (int)(body - 4))) return "non-finite values";
    if (buf[6] != 0.0 && buf[6] != 1.0) return "a history flag other than 0 or 1";
    if (!(fabs(buf[4]) <= FB_TIME_MAX) || !(buf[5] >= 0.0)) return "a time beyond FB_TIME_MAX or a negative previous step";
    const double *pos = buf + HEADER + 3 * n + nu, *q = pos + 3;
    if (!(fabs(pos[0]) <= FB_POSITION_MAX && fabs(pos[1]) <= FB_POSITION_MAX && fabs(pos[2]) <= FB_POSITION_MAX))
        return "a position beyond FB_POSITION_MAX";
    if (!(fabs(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] - 1.0) <= FB_QUATERNION_TOL))
        return "a quaternion that is not of unit length";
    if (len == body) return NULL;
    const double *p = buf + body;
    const size_t slot = 2 + n + 2 * nu;
    if (!all_finite(p, (int)(len - body))) return "non-finite cache values";
    if (p[0] != 0.0 && p[0] != 1.0) return "a cache flag other than 0 or 1";
    for (int k = 0; k < N_FACTORS; k++) {
        const double *f = p + 1 + nu + k * slot;
        if ((f[0] != 0.0 && f[0] != 1.0) || (f[0] != 0.0 && !(f[1] > 0.0))) return "an invalid Newton factor record";
    }
    return NULL;
}

const char *fb_march_check(const fb_march *m, const double *buf, size_t len)
{
    return invalid_image(m, buf, len);
}

static int check_state_buffer(fb_march *m, const double *buf, size_t len, size_t need)
{
    const char *why = len == need ? invalid_image(m, buf, len) : "a length other than this stepper's";
    if (why) {
        snprintf(m->msg, FB_MSG_LEN, "march: unreadable state (length %lu, expected %lu): %s", (unsigned long)len,
                 (unsigned long)need, why);
        return FB_ERR_STATE;
    }
    return FB_OK;
}

static const double *read_state(fb_march *m, const double *buf)
{
    const double *p = buf + 4;
    state *s = &m->s;
    s->t = *p++, s->dt_prev = *p++, s->has_prev = *p++ != 0.0;
    get(&p, s->x, m->n);
    get(&p, s->xdot, m->n);
    get(&p, s->x_prev, m->n);
    get(&p, s->u, m->nu);
    get(&p, s->position, 3);
    get(&p, s->quaternion, 4);
    m->has_state = 1;
    return p;
}

int fb_march_set_state(fb_march *m, const double *buf, size_t len)
{
    int rc = check_state_buffer(m, buf, len, fb_march_state_len(m));
    if (rc) {
        return rc;
    }
    read_state(m, buf);
    return FB_OK;
}

int fb_march_save(const fb_march *m, double *buf, size_t len)
{
    double *p;
    int rc;
    if (len < fb_march_save_len(m)) {
        return FB_ERR_STATE;
    }
    if ((rc = fb_march_get_state(m, buf, len))) {
        return rc;
    }
    p = buf + fb_march_state_len(m);
    *p++ = m->E_valid;
    put(&p, m->u_E, m->nu);
    for (int k = 0; k < N_FACTORS; k++) { /* the factor in use first */
        const factor *f = &m->fac[(m->cur + k) % N_FACTORS];
        *p++ = f->valid;
        *p++ = f->valid ? f->a : 0.0;
        put(&p, f->x_jac, m->n);
        put(&p, f->u_jac, m->nu);
        put(&p, f->uE_fac, m->nu);
    }
    return FB_OK;
}

/* 1 if the n doubles at a and b are bitwise equal. */
static int same_bits(const double *a, const double *b, int n)
{
    return memcmp(a, b, sizeof(double) * (size_t)n) == 0;
}

/* 1 if factor f is the one of the saved slot at p (valid, a, x_jac, u_jac, uE_fac). */
static int same_factor(const fb_march *m, const factor *f, const double *p)
{
    return f->valid && f->a == p[1] && same_bits(f->x_jac, p + 2, m->n) && same_bits(f->u_jac, p + 2 + m->n, m->nu)
           && same_bits(f->uE_fac, p + 2 + m->n + m->nu, m->nu);
}

int fb_march_restore(fb_march *m, const double *buf, size_t len)
{
    const int n = m->n, nu = m->nu;
    const size_t slot = 2 + (size_t)n + 2 * (size_t)nu;
    const double *p = buf + fb_march_state_len(m), *uE, *saved[N_FACTORS];
    factor old[N_FACTORS];
    int has_E, taken[N_FACTORS] = {0}, placed[N_FACTORS] = {0}, k, j, rc = check_state_buffer(m, buf, len, fb_march_save_len(m));
    if (rc) {
        return rc;
    }
    has_E = p[0] != 0.0, uE = p + 1;
    for (k = 0; k < N_FACTORS; k++) {
        saved[k] = p + 1 + nu + k * slot;
    }
    read_state(m, buf);
    /* saved slot k goes to fac[k] (fac[0] in use): a factor already held is moved there, the
     * others are factorised again from what they were computed from */
    for (k = 0; k < N_FACTORS; k++) {
        old[k] = m->fac[k];
    }
    for (k = 0; k < N_FACTORS; k++) {
        for (j = 0; j < N_FACTORS && saved[k][0] != 0.0; j++) {
            if (!taken[j] && same_factor(m, &old[j], saved[k])) {
                m->fac[k] = old[j];
                taken[j] = placed[k] = 1;
                break;
            }
        }
    }
    for (k = 0; k < N_FACTORS; k++) {
        if (placed[k]) {
            continue;
        }
        for (j = 0; taken[j]; j++) {
        }
        m->fac[k] = old[j];
        taken[j] = 1;
        m->fac[k].valid = 0;
    }
    for (k = 0; k < N_FACTORS; k++) {
        const double *f = saved[k];
        if (placed[k] || f[0] == 0.0) {
            continue;
        }
        const double *xj = f + 2, *uj = xj + n, *uEf = uj + nu;
        if ((rc = callback_code(m->dae.rate(m->dae.ctx, uEf, m->Sv)))) {
            set_msg(m->msg, "march: the model's rate-matrix callback failed while restoring");
            return rc;
        }
        m->cur = k;
        rc = factorize(m, f[1], m->Sv, xj, uj, uEf);
        if (rc) {
            set_msg(m->msg, "march: the saved Newton matrix could not be factorised again");
            return rc == FAILED ? FB_ERR_SINGULAR : rc;
        }
    }
    m->cur = 0;
    if (has_E && !(m->E_valid && same_bits(m->u_E, uE, nu))) {
        m->E_valid = 0;
        if ((rc = callback_code(m->dae.rate(m->dae.ctx, uE, m->Ev)))) {
            set_msg(m->msg, "march: the model's rate-matrix callback failed while restoring");
            return rc;
        }
        memcpy(m->u_E, uE, sizeof(double) * (size_t)nu);
        m->E_valid = 1;
    } else if (!has_E) {
        m->E_valid = 0;
    }
    return FB_OK;
}

void fb_march_forget_caches(const fb_march *m, double *buf)
{
    const size_t slot = 2 + (size_t)m->n + 2 * (size_t)m->nu;
    double *p = buf + fb_march_state_len(m);
    p[0] = 0.0; /* no E cached */
    for (int k = 0; k < N_FACTORS; k++) {
        p[1 + m->nu + k * slot] = 0.0; /* no factor */
    }
}

/* ------------------------------------------------------------------ diagnostics */

const char *fb_march_message(const fb_march *m)
{
    return m->msg;
}

void fb_march_failure(const fb_march *m, double *t, double *dt, double *residual)
{
    if (t) {
        *t = m->fail_t;
    }
    if (dt) {
        *dt = m->fail_dt;
    }
    if (residual) {
        *residual = m->fail_res;
    }
}

void fb_march_get_stats(const fb_march *m, fb_march_stats *stats)
{
    *stats = m->stats;
}

void fb_march_reset_stats(fb_march *m)
{
    memset(&m->stats, 0, sizeof m->stats);
}

void fb_march_solver_info(const fb_march *m, int *kl, int *ku, size_t *bytes)
{
    fb_lu_bandwidth(m->fac[0].lu, kl, ku);
    if (bytes) {
        *bytes = N_FACTORS * fb_lu_memory(m->fac[0].lu);
    }
}
