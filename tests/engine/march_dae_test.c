/* Pure-C test of the engine's stepper (march.c, lu.c, kinematics.c) on a small DAE with an
 * analytic solution; built with -std=c99 -Wall -Wextra -Werror -fsanitize=address,undefined by
 * tests/engine/test_march_c.py.  Exit code 0 when every check passes.
 *
 * The DAE (n = 4, nu = 1): a damped oscillator m v' + c v + k p = u, p' = v, an algebraic
 * unknown z = p^2 (nonlinear, so Newton iterates) and an algebraic y = 0 (the reference node's
 * angular velocity for the kinematics: the attitude must stay the identity):
 *   R = E xdot + f,  E = diag(1, m, 0, 0),  f = (-v, k p + c v - u, z - p^2, y).
 * With u = 0, p(0) = p0, v(0) = v0 and zeta = c / (2 sqrt(k m)) < 1 the solution is
 *   p(t) = exp(-zeta w t) (p0 cos(wd t) + (v0 + zeta w p0) / wd sin(wd t)),
 * w = sqrt(k / m), wd = w sqrt(1 - zeta^2) (free vibration with viscous damping: S. S. Rao,
 * Mechanical Vibrations, 5th ed., 2011, sec. 2.6).  BDF2 and the trapezoidal rule are second
 * order (Hairer & Wanner, Solving ODEs II, 2nd ed., 1996, sec. V.1 and VI.1), so halving dt
 * must divide the error by about 4.  The position integrates V = v by the trapezoidal rule
 * (implicit Euler on the restart step): each component must follow p(t) - p0 to O(dt^2).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fb_dae.h"
#include "march.h"

#define M_MASS 2.0
#define K_STIFF 50.0
#define C_DAMP 1.0
#define P0 1.0
#define V0 0.5

typedef struct ctx {
    int poison;   /* 1: f returns NaN (a step that cannot converge) */
    int jac_fail; /* nonzero: the Jacobian callback returns this code */
    long calls;
} ctx;

static const int COLPTR[5] = {0, 3, 5, 6, 7};
static const int ROWIDX[7] = {0, 1, 2, 0, 1, 2, 3};

static int f_cb(void *c, const double *x, const double *u, double *out)
{
    ctx *k = c;
    k->calls++;
    out[0] = -x[1];
    out[1] = K_STIFF * x[0] + C_DAMP * x[1] - u[0];
    out[2] = x[2] - x[0] * x[0];
    out[3] = x[3];
    if (k->poison) {
        out[1] = NAN;
    }
    return 0;
}

static int jac_cb(void *c, const double *x, const double *u, double *vals)
{
    ctx *k = c;
    (void)u;
    vals[0] = 0.0, vals[1] = K_STIFF, vals[2] = -2.0 * x[0]; /* column p */
    vals[3] = -1.0, vals[4] = C_DAMP;                        /* column v */
    vals[5] = 1.0;                                           /* column z */
    vals[6] = 1.0;                                           /* column y */
    return k->jac_fail;
}

static int rate_cb(void *c, const double *u, double *vals)
{
    (void)c, (void)u;
    vals[0] = 1.0, vals[1] = 0.0, vals[2] = 0.0, vals[3] = 0.0, vals[4] = M_MASS, vals[5] = 0.0, vals[6] = 0.0;
    return 0;
}

static int failures = 0;

#define CHECK(cond, ...)                                     \
    do {                                                     \
        if (!(cond)) {                                       \
            if (failures++ < 20) {                           \
                printf("FAIL line %d: %s: ", __LINE__, #cond); \
                printf(__VA_ARGS__);                         \
                printf("\n");                                \
            }                                                \
        }                                                    \
    } while (0)

static double exact_p(double t)
{
    double w = sqrt(K_STIFF / M_MASS), z = C_DAMP / (2.0 * sqrt(K_STIFF * M_MASS)), wd = w * sqrt(1.0 - z * z);
    return exp(-z * w * t) * (P0 * cos(wd * t) + (V0 + z * w * P0) / wd * sin(wd * t));
}

static fb_dae make_dae(ctx *k)
{
    fb_dae d;
    d.n = 4, d.nu = 1, d.nnz = 7, d.colptr = COLPTR, d.rowidx = ROWIDX, d.ctx = k;
    d.f = f_cb, d.jac = jac_cb, d.rate = rate_cb;
    return d;
}

static const double SCALE[4] = {1.0, 1.0, 1.0, 1.0};
static const int KEYS[1] = {0};

static fb_march_options make_options(int method)
{
    fb_march_options o;
    memset(&o, 0, sizeof o);
    o.method = method, o.tol = 1e-10, o.max_iter = 10, o.max_halvings = 3, o.reuse = 1;
    o.x_scale = SCALE, o.n_rate_keys = 1, o.rate_keys = KEYS;
    o.kin.v_col[0] = o.kin.v_col[1] = o.kin.v_col[2] = 1; /* V = (v, v, v) */
    o.kin.w_col[0] = o.kin.w_col[1] = o.kin.w_col[2] = 3; /* Omega = (y, y, y) = 0 */
    o.kin.n_dir = 0, o.kin.project = 0;
    return o;
}

static fb_march *start(ctx *k, fb_dae *d, int method)
{
    fb_march_options o = make_options(method);
    fb_march *m = NULL;
    char msg[FB_MSG_LEN];
    double x[4] = {P0, V0, P0 * P0, 0.0};
    double xdot[4] = {V0, -(K_STIFF * P0 + C_DAMP * V0) / M_MASS, 2.0 * P0 * V0, 0.0}, u[1] = {0.0};
    int rc;
    *d = make_dae(k);
    rc = fb_march_create(d, &o, &m, msg);
    CHECK(rc == FB_OK, "create: %s", msg);
    if (rc) {
        exit(1);
    }
    rc = fb_march_init(m, 0.0, x, xdot, u, NULL, NULL);
    CHECK(rc == FB_OK, "init");
    return m;
}

/* March to t_end with steps dt; return the largest error of p against the analytic solution
 * and check the algebraic unknown, the kinematics and the state read-back on the way. */
static double march_error(int method, double dt, double t_end)
{
    ctx k = {0, 0, 0};
    fb_dae d;
    fb_march *m = start(&k, &d, method);
    double u[1] = {0.0}, worst = 0.0, buf[64];
    int i, steps = (int)(t_end / dt + 0.5);
    size_t len = fb_march_state_len(m);
    CHECK(len <= 64, "state length %lu", (unsigned long)len);
    for (i = 0; i < steps; i++) {
        int rc = fb_march_step(m, u, dt, i == 0);
        double t, p, z, *q, *pos;
        CHECK(rc == FB_OK, "step %d: %s", i, fb_march_message(m));
        CHECK(fb_march_get_state(m, buf, len) == FB_OK, "fb_march_get_state");
        t = buf[4], p = buf[7], z = buf[9];
        pos = buf + 7 + 12 + 1, q = pos + 3;
        if (fabs(p - exact_p(t)) > worst) {
            worst = fabs(p - exact_p(t));
        }
        CHECK(fabs(z - p * p) < 1e-9, "algebraic z = p^2 violated at t = %g: %g", t, z - p * p);
        CHECK(q[0] == 1.0 && q[1] == 0.0 && q[2] == 0.0 && q[3] == 0.0, "attitude left the identity");
        CHECK(fabs(pos[0] - (p - P0)) < 20 * dt * dt + 1e-9 && pos[1] == pos[0], "position %g vs p - p0 = %g",
              pos[0], p - P0);
    }
    fb_march_free(m);
    return worst;
}

static void test_accuracy_and_order(void)
{
    int method;
    for (method = 0; method < 2; method++) {
        double e1 = march_error(method, 2e-3, 2.0), e2 = march_error(method, 1e-3, 2.0);
        printf("method %d: max |p - exact| = %.3e (dt 2e-3), %.3e (dt 1e-3), ratio %.2f\n", method, e1, e2, e1 / e2);
        CHECK(e2 < 1e-3, "error %g", e2);
        CHECK(e1 / e2 > 3.5 && e1 / e2 < 4.5, "not second order: ratio %g", e1 / e2);
    }
}

static void test_failing_step(void)
{
    ctx k = {0, 0, 0};
    fb_dae d;
    fb_march *m = start(&k, &d, FB_METHOD_BDF2);
    double u[1] = {0.0}, before[64], after[64], t, dt, res;
    size_t len = fb_march_state_len(m);
    fb_march_stats s;
    int rc;
    rc = fb_march_step(m, u, 0.01, 1);
    CHECK(rc == FB_OK, "first step");
    CHECK(fb_march_get_state(m, before, len) == FB_OK, "fb_march_get_state");
    k.poison = 1;
    rc = fb_march_step(m, u, 0.01, 0);
    CHECK(rc == FB_ERR_NEWTON, "poisoned step returned %d", rc);
    CHECK(strstr(fb_march_message(m), "failed after 3 halvings") != NULL, "message: %s", fb_march_message(m));
    fb_march_failure(m, &t, &dt, &res);
    CHECK(t == 0.01 && dt == 0.01 / 8 && isinf(res), "failure details t %g dt %g res %g", t, dt, res);
    fb_march_get_stats(m, &s);
    CHECK(s.rejected == 4 && s.steps == 1, "rejected %ld steps %ld", s.rejected, s.steps);
    CHECK(fb_march_get_state(m, after, len) == FB_OK, "fb_march_get_state");
    CHECK(memcmp(before, after, len * sizeof(double)) == 0, "state changed by a failed step");
    k.poison = 0;
    rc = fb_march_step(m, u, 0.01, 0);
    CHECK(rc == FB_OK, "step after the failure: %s", fb_march_message(m));
    k.jac_fail = FB_ERR_DATA;
    rc = fb_march_step(m, u, 0.01, 1); /* the factor was dropped: a Jacobian is needed */
    CHECK(rc == FB_ERR_DATA, "callback code not propagated: %d", rc);
    fb_march_free(m);
}

static void test_bad_inputs(void)
{
    ctx k = {0, 0, 0};
    fb_dae d;
    fb_march *m = start(&k, &d, FB_METHOD_BDF2);
    double u[1] = {NAN}, before[64], after[64];
    size_t len = fb_march_state_len(m);
    CHECK(fb_march_get_state(m, before, len) == FB_OK, "fb_march_get_state");
    CHECK(fb_march_step(m, u, 0.01, 0) == FB_ERR_INPUT, "NaN input accepted");
    CHECK(strstr(fb_march_message(m), "not finite") != NULL, "message: %s", fb_march_message(m));
    u[0] = INFINITY;
    CHECK(fb_march_step(m, u, 0.01, 0) == FB_ERR_INPUT, "infinite input accepted");
    u[0] = 0.0;
    CHECK(fb_march_step(m, u, NAN, 0) == FB_ERR_INPUT, "NaN dt accepted");
    CHECK(fb_march_step(m, u, -1.0, 0) == FB_ERR_INPUT, "negative dt accepted");
    CHECK(fb_march_get_state(m, after, len) == FB_OK, "fb_march_get_state");
    CHECK(memcmp(before, after, len * sizeof(double)) == 0, "state changed by refused steps");
    before[7] = NAN;
    CHECK(fb_march_set_state(m, before, len) == FB_ERR_STATE, "NaN state accepted");
    CHECK(fb_march_set_state(m, before, len - 1) == FB_ERR_STATE, "short state accepted");
    fb_march_free(m);
}

static void test_save_restore(void)
{
    ctx k = {0, 0, 0};
    fb_dae d;
    fb_march *m = start(&k, &d, FB_METHOD_BDF2), *other = start(&k, &d, FB_METHOD_BDF2);
    double u[1] = {0.0}, saved[128], a[64], b[64];
    size_t len = fb_march_state_len(m), slen = fb_march_save_len(m);
    int i;
    CHECK(slen <= 128, "save length %lu", (unsigned long)slen);
    for (i = 0; i < 20; i++) {
        CHECK(fb_march_step(m, u, 0.01, i == 0) == FB_OK, "fb_march_step");
    }
    CHECK(fb_march_save(m, saved, slen) == FB_OK, "save");
    for (i = 0; i < 15; i++) {
        u[0] = 0.1 * i;
        CHECK(fb_march_step(m, u, i < 7 ? 0.01 : 0.004, i == 3) == FB_OK, "fb_march_step");
    }
    CHECK(fb_march_get_state(m, a, len) == FB_OK, "fb_march_get_state");
    u[0] = 0.0;
    CHECK(fb_march_step(other, u, 0.05, 1) == FB_OK, "fb_march_step"); /* other caches */
    CHECK(fb_march_restore(other, saved, slen) == FB_OK, "restore: %s", fb_march_message(other));
    for (i = 0; i < 15; i++) {
        u[0] = 0.1 * i;
        CHECK(fb_march_step(other, u, i < 7 ? 0.01 : 0.004, i == 3) == FB_OK, "fb_march_step");
    }
    CHECK(fb_march_get_state(other, b, len) == FB_OK, "fb_march_get_state");
    CHECK(memcmp(a, b, len * sizeof(double)) == 0, "restored run differs");
    saved[0] = 1.0;
    CHECK(fb_march_restore(other, saved, slen) == FB_ERR_STATE, "foreign buffer accepted");
    fb_march_free(m);
    fb_march_free(other);
}

static void test_creation_errors_and_loop(void)
{
    ctx k = {0, 0, 0};
    fb_dae d = make_dae(&k), bad = d;
    fb_march_options o = make_options(FB_METHOD_BDF2);
    fb_march *m = NULL;
    char msg[FB_MSG_LEN];
    double x[4] = {P0, V0, P0 * P0, 0.0}, u[1] = {0.0}, scale[4] = {1, 1, 0, 1};
    static const int sing_colptr[5] = {0, 1, 2, 3, 4}, sing_rows[4] = {0, 0, 2, 3};
    int i;
    o.tol = -1.0;
    CHECK(fb_march_create(&d, &o, &m, msg) == FB_ERR_INPUT && m == NULL, "negative tol accepted");
    o = make_options(FB_METHOD_BDF2);
    o.x_scale = scale;
    CHECK(fb_march_create(&d, &o, &m, msg) == FB_ERR_INPUT, "zero x_scale accepted");
    o = make_options(FB_METHOD_BDF2);
    o.kin.v_col[0] = 9;
    CHECK(fb_march_create(&d, &o, &m, msg) == FB_ERR_INPUT, "kinematics column out of range accepted");
    o = make_options(FB_METHOD_BDF2);
    bad.colptr = sing_colptr, bad.rowidx = sing_rows, bad.nnz = 4;
    CHECK(fb_march_create(&bad, &o, &m, msg) == FB_ERR_SINGULAR, "structurally singular pattern: %s", msg);
    bad = d;
    bad.f = NULL;
    CHECK(fb_march_create(&bad, &o, &m, msg) == FB_ERR_INPUT, "NULL callback accepted");
    CHECK(fb_march_create(&d, &o, &m, msg) == FB_OK, "create");
    CHECK(fb_march_step(m, u, 0.01, 0) == FB_ERR_STATE, "step before init accepted");
    fb_march_free(m);
    for (i = 0; i < 500; i++) { /* leaks show under the address sanitizer */
        CHECK(fb_march_create(&d, &o, &m, msg) == FB_OK, "create %d", i);
        CHECK(fb_march_init(m, 0.0, x, NULL, u, NULL, NULL) == FB_OK, "fb_march_init");
        CHECK(fb_march_step(m, u, 0.01, 1) == FB_OK, "fb_march_step");
        fb_march_free(m);
    }
    fb_march_free(NULL);
}

int main(void)
{
    test_accuracy_and_order();
    test_failing_step();
    test_bad_inputs();
    test_save_restore();
    test_creation_errors_and_loop();
    printf("%s (%d failures)\n", failures ? "FAILED" : "OK", failures);
    return failures ? 1 : 0;
}
