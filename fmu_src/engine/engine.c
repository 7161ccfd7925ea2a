/* The engine: one aircraft, one march, named inputs and outputs (fb_engine.h).
 *
 * Composes the model (model.c: f, dR/dx, E(u) as an fb_dae), the stepper (march.c: the step of
 * flexbeam.integrate.Stepper, decision for decision, on the banded LU of lu.c, with the
 * reference node's kinematics of kinematics.c), the outputs and the aerodynamic stations
 * (outputs.c, gust.c), and what flexbeam.simulate adds around the stepper: named inputs put into
 * the input vector, the gust winds at the stations, restarts at input jumps, internal sub-steps.
 *
 * Every buffer is allocated by fb_engine_create; stepping, outputs and state calls allocate
 * nothing (changing one of the stepper's options rebuilds the stepper: see fb_engine.h).
 * C99, libc and libm only.
 */
#include "fb_engine.h"

#include "fb_dae.h"
#include "fb_data.h"
#include "gust.h"
#include "march.h"
#include "model.h"
#include "outputs.h"
#include "trim.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define STATE_MAGIC "FBSTATE"
#define STATE_VERSION 3 /* 3: the stepper keeps two Newton factors */
#define MAX_HALVINGS_CAP 40
#define N_OPTIONS FB_N_OPTIONS
#define MS_HEAD 7 /* march state layout (march.h): magic, version, n, nu, t, dt_prev, has_prev, ... */

enum { OPT_DT = FB_OPT_INTERNAL_STEP, OPT_METHOD = FB_OPT_METHOD, OPT_TOL = FB_OPT_TOL, OPT_MAXIT = FB_OPT_MAX_ITER,
       OPT_HALV = FB_OPT_MAX_HALVINGS, OPT_ALT = FB_OPT_INITIAL_ALTITUDE };
static const char *OPTION_NAMES[N_OPTIONS] = {FB_OPT_INTERNAL_STEP_NAME, FB_OPT_METHOD_NAME, FB_OPT_TOL_NAME,
                                              FB_OPT_MAX_ITER_NAME, FB_OPT_MAX_HALVINGS_NAME,
                                              FB_OPT_INITIAL_ALTITUDE_NAME};

struct fb_engine {
    char msg[FB_MSG_LEN];
    uint64_t model_hash;          /* FNV-1a of the model data image: states carry it */
    fb_model *model;
    fb_march *march;
    fb_outputs out;
    fb_stations stations;
    int out_ready, stations_ready;
    int n, nu, nd, n_in, n_out, u_density, u_wind;
    /* start state and constants from the data */
    double *x0, *u0, *x_scale, *dir_axes;
    double q0[4], pos0[3];
    int project, ref_cols[6], *dir_cols, rate_keys[4];
    char *in_buf, *out_buf;
    const char **in_names, **out_names;
    int *in_slot;
    double *in_sign, *in_start;
    double opt_default[N_OPTIONS];
    /* options (part of the saved state) */
    double opt[N_OPTIONS];
    int auto_restart;
    /* the march state, mirrored from the stepper after every change (march.h layout) */
    double *ms;                   /* ms_len doubles */
    size_t ms_len, save_len;
    double *x, *xdot, *x_prev, *u, *pos, *quat; /* views into ms */
    /* what the engine adds */
    int fresh;                    /* inputs set now also change those in force (see fb_engine.h) */
    double *inval;                /* named inputs, physical units */
    double *du_prev;              /* last input change (jump detection, as flexbeam.simulate) */
    int gust_on;
    double gust_par[6];           /* amplitude, length, front, direction */
    fb_gust gust;
    /* scratch */
    double *save;                 /* save_len: fb_march_save buffer */
    double *ustep, *du, *y;
    /* Kuessner gust-lag states (sys.n_gust > 0): a wind input goes to every station's wind
     * (flexbeam.simulate._input_schedule), the outputs see it as the uniform wind */
    int n_gust;
    double *ufield, *uout;        /* nu: the gust field's station winds; the outputs' inputs */
    /* validity monitoring (flexbeam.aero.validity), updated by fb_engine_outputs: per surface
     * the largest |alpha| and the first time a strip was outside its range (NAN: never), the
     * same for the sideslip; which events were reported by fb_engine_validity_message */
    double *alpha_s, *alpha_r;    /* n_strips, n_rigid: scratch */
    double *val;                  /* 2 n_surfaces + 2: [max |alpha|, first outside] per surface, then beta's */
    int val_said;                 /* bit 1: a surface's event reported, bit 2: the sideslip's */
    int val_paused;               /* outputs evaluated now leave the record alone */
    /* re-trim at another flight condition (trim.c; NULL without "trim.*" data): the start
     * above is then the last trim's, the build-time start is kept here */
    fb_trim *trim;
    double *x0b, *u0b, *in_start_b, q0b[4], *tx, *tu;
    double trim_rep[FB_TRIM_REPORT_LEN];
};

/* ------------------------------------------------------------------ helpers */

static int fail(fb_engine *e, int code, const char *fmt, const char *what)
{
    snprintf(e->msg, FB_MSG_LEN, fmt, what);
    return code;
}

static void matvec3(const double *C, const double *v, double *out)
{
    for (int i = 0; i < 3; i++) out[i] = C[3 * i] * v[0] + C[3 * i + 1] * v[1] + C[3 * i + 2] * v[2];
}

static int all_finite(const double *a, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(a[i])) return 0;
    return 1;
}

/* Refresh the mirror of the stepper's state. */
static void mirror(fb_engine *e)
{
    fb_march_get_state(e->march, e->ms, e->ms_len);
}

/* A stepper for the current options (replacing any previous one, whose state and caches it
 * takes over). */
static int build_march(fb_engine *e)
{
    fb_march_options o;
    memset(&o, 0, sizeof o);
    o.method = e->opt[OPT_METHOD] != 0.0 ? FB_METHOD_TRAPEZOID : FB_METHOD_BDF2;
    o.tol = e->opt[OPT_TOL];
    o.max_iter = (int)e->opt[OPT_MAXIT];
    o.max_halvings = (int)e->opt[OPT_HALV];
    o.reuse = 1;
    o.x_scale = e->x_scale;
    o.n_rate_keys = 4;
    o.rate_keys = e->rate_keys;
    for (int k = 0; k < 3; k++) {
        o.kin.v_col[k] = e->ref_cols[k];
        o.kin.w_col[k] = e->ref_cols[3 + k];
    }
    o.kin.n_dir = e->nd;
    for (int k = 0; k < 3 * e->nd; k++) {
        o.kin.d_col[k] = e->dir_cols[k];
        o.kin.axes[k] = e->dir_axes[k];
    }
    o.kin.project = e->project;
    fb_march *m = NULL;
    int rc = fb_march_create(fb_model_dae(e->model), &o, &m, e->msg);
    if (rc) return rc;
    if (e->march) { /* carry the state and caches over (the work counters restart) */
        if (fb_march_save(e->march, e->save, e->save_len) == FB_OK) fb_march_restore(m, e->save, e->save_len);
        fb_march_destroy(e->march);
    }
    e->march = m;
    return FB_OK;
}

/* The internal input vector at time t: start inputs, named inputs in their slots (a wind input
 * adds to the start's wind: the tunnel flow of a clamped wing), then the gust winds of the
 * stations at the current position, the field carried by the start's wind (flexbeam.simulate's
 * u_at and with_gust: X - t w_0, so the tunnel flow sweeps the field past a clamped wing). */
static int compose_inputs_at(fb_engine *e, double *u, double t)
{
    memcpy(u, e->u0, sizeof(double) * e->nu);
    const fb_stations *st = &e->stations;
    for (int i = 0; i < e->n_in; i++) {
        int slot = e->in_slot[i];
        int wind = slot >= e->u_wind && slot < e->u_wind + 3;
        if (wind && e->n_gust) {
            /* with gust-lag states a wind input reaches every station (it builds the strips' lift
             * through their gust-lag states); the uniform wind stays the start's */
            for (int k = 0; k < st->n; k++) u[st->u_offset + 3 * k + (slot - e->u_wind)] += e->in_sign[i] * e->inval[i];
        } else {
            u[slot] = (wind ? e->u0[slot] : 0.0) + e->in_sign[i] * e->inval[i];
        }
    }
    if (e->gust_on) {
        double X[3];
        for (int k = 0; k < 3; k++) X[k] = e->pos[k] - t * e->u0[e->u_wind + k];
        /* the field adds to the station winds (on top of a routed wind input) */
        int rc = fb_stations_wind(st, &e->gust, X, e->quat, e->ufield);
        if (rc) return fail(e, rc, "%s", "the gust winds could not be evaluated at the stations");
        for (int k = 0; k < 3 * st->n; k++) u[st->u_offset + k] += e->ufield[st->u_offset + k];
    }
    return FB_OK;
}

static int compose_inputs(fb_engine *e, double *u) { return compose_inputs_at(e, u, e->ms[4]); }

/* Make the inputs in force (the stepper's u) those now composed (before the first step). */
static int refresh_start_inputs(fb_engine *e)
{
    int rc = compose_inputs(e, e->u);
    if (rc) return rc;
    if (fb_march_set_state(e->march, e->ms, e->ms_len)) return fail(e, FB_ERR_STATE, "%s", fb_march_message(e->march));
    return FB_OK;
}

/* ------------------------------------------------------------------ creation */
static int read_names(fb_engine *e, const fb_data *d, const char *key, int count, char **buf, const char ***names)
{
    const fb_entry *en = fb_data_get(d, key);
    if (!en || en->dtype != FB_I32) return fail(e, FB_ERR_DATA, "model data has no int32 array '%s'", key);
    const int32_t *raw = en->data;
    *buf = malloc((size_t)en->size + 1);
    *names = malloc(sizeof(char *) * (size_t)(count > 0 ? count : 1));
    if (!*buf || !*names) return fail(e, FB_ERR_MEMORY, "out of memory reading '%s'", key);
    int k = 0;
    size_t start = 0;
    for (int64_t i = 0; i < en->size; i++) {
        if (raw[i] < 0 || raw[i] > 127) return fail(e, FB_ERR_DATA, "model array '%s' is not ASCII names", key);
        (*buf)[i] = (char)raw[i];
        if (raw[i] == 0) {
            if (k >= count) return fail(e, FB_ERR_DATA, "model array '%s' has more names than its table", key);
            (*names)[k++] = *buf + start;
            start = (size_t)i + 1;
        }
    }
    (*buf)[en->size] = '\0';
    if (k != count) return fail(e, FB_ERR_DATA, "model array '%s' has fewer names than its table", key);
    return FB_OK;
}

static double *copy_f64(fb_engine *e, const fb_data *d, const char *key, int64_t n, int *rc)
{
    if (*rc) return NULL;
    const double *p = fb_data_f64(d, key, n, e->msg);
    double *out = malloc(sizeof(double) * (size_t)(n > 0 ? n : 1));
    if (!p) { *rc = FB_ERR_DATA; free(out); return NULL; }
    if (!out) { *rc = fail(e, FB_ERR_MEMORY, "out of memory copying '%s'", key); return NULL; }
    for (int64_t i = 0; i < n; i++) {
        if (!isfinite(p[i])) {
            *rc = fail(e, FB_ERR_DATA, "model array '%s' has non-finite values", key);
            free(out);
            return NULL;
        }
        out[i] = p[i];
    }
    return out;
}

static double *zalloc(fb_engine *e, size_t n, int *rc)
{
    if (*rc) return NULL;
    double *p = calloc(n > 0 ? n : 1, sizeof(double));
    if (!p) *rc = fail(e, FB_ERR_MEMORY, "%s", "out of memory creating the engine");
    return p;
}

static int build(fb_engine *e, const fb_data *d)
{
    int rc = FB_OK, fmt;
    if (fb_data_int(d, "engine.format", &fmt, e->msg)) return FB_ERR_DATA;
    if (fmt != FB_DATA_ENGINE_FORMAT) {
        snprintf(e->msg, FB_MSG_LEN, "model data 'engine.format' = %d, this engine reads %d: write the data again with "
                 "this version of flexbeam", fmt, FB_DATA_ENGINE_FORMAT);
        return FB_ERR_DATA;
    }
    if ((rc = fb_model_open(d, &e->model, e->msg))) return rc;
    e->n = fb_model_n(e->model);
    e->nu = fb_model_nu(e->model);
    if ((rc = fb_outputs_init(&e->out, d, e->msg))) return rc;
    e->out_ready = 1;
    if (e->out.n_x != e->n || e->out.n_u != e->nu)
        return fail(e, FB_ERR_DATA, "%s", "model data: the outputs' sizes differ from the model's");
    if ((rc = fb_stations_init(&e->stations, d, &e->out, e->msg))) return rc;
    e->stations_ready = 1;
    int n = e->n, nu = e->nu;
    if (fb_data_int(d, "sys.n_dir", &e->nd, e->msg) || fb_data_int(d, "engine.project", &e->project, e->msg))
        return FB_ERR_DATA;
    /* input vector layout: u = [gravity factor, 6 per load, density, wind (3), ...] */
    int nl;
    if (fb_data_int(d, "sys.n_loads", &nl, e->msg)) return FB_ERR_DATA;
    e->u_density = 1 + 6 * nl;
    e->u_wind = e->u_density + 1;
    if (e->u_wind + 3 > nu) return fail(e, FB_ERR_DATA, "%s", "model data: the input vector is too short");
    e->x0 = copy_f64(e, d, "engine.x0", n, &rc);
    e->u0 = copy_f64(e, d, "engine.u0", nu, &rc);
    e->x_scale = copy_f64(e, d, "engine.x_scale", n, &rc);
    e->dir_axes = copy_f64(e, d, "engine.dir_axes", 3 * e->nd, &rc);
    if (rc) return rc;
    for (int i = 0; i < n; i++)
        if (!(e->x_scale[i] > 0)) return fail(e, FB_ERR_DATA, "%s", "model array 'engine.x_scale' has non-positive values");
    const double *q0 = fb_data_f64(d, "engine.quaternion0", 4, e->msg);
    const double *p0 = fb_data_f64(d, "engine.position0", 3, e->msg);
    const double *opt = fb_data_f64(d, "engine.options", N_OPTIONS, e->msg);
    const int32_t *rc6 = fb_data_i32(d, "engine.ref_cols", 6, e->msg);
    const int32_t *dc = fb_data_i32(d, "engine.dir_cols", 3 * e->nd, e->msg);
    if (!q0 || !p0 || !opt || !rc6 || !dc) return FB_ERR_DATA;
    double qn = 0.0;
    for (int i = 0; i < 4; i++) { e->q0[i] = q0[i]; qn += q0[i] * q0[i]; }
    if (!(fabs(qn - 1.0) < 1e-6)) return fail(e, FB_ERR_DATA, "%s", "model array 'engine.quaternion0' is not a unit quaternion");
    for (int i = 0; i < 3; i++) e->pos0[i] = p0[i];
    for (int i = 0; i < N_OPTIONS; i++) e->opt_default[i] = opt[i];
    for (int i = 0; i < 6; i++) {
        if (rc6[i] < 0 || rc6[i] >= n) return fail(e, FB_ERR_DATA, "%s", "model array 'engine.ref_cols' is out of range");
        e->ref_cols[i] = rc6[i];
    }
    e->dir_cols = malloc(sizeof(int) * (size_t)(3 * e->nd + 1));
    if (!e->dir_cols) return fail(e, FB_ERR_MEMORY, "%s", "out of memory");
    for (int i = 0; i < 3 * e->nd; i++) {
        if (dc[i] < 0 || dc[i] >= n) return fail(e, FB_ERR_DATA, "%s", "model array 'engine.dir_cols' is out of range");
        e->dir_cols[i] = dc[i];
    }
    /* named inputs */
    const fb_entry *slot = fb_data_get(d, "engine.in_slot");
    if (!slot || slot->dtype != FB_I32) return fail(e, FB_ERR_DATA, "%s", "model data has no int32 array 'engine.in_slot'");
    e->n_in = (int)slot->size;
    e->in_slot = malloc(sizeof(int) * (size_t)(e->n_in + 1));
    if (!e->in_slot) return fail(e, FB_ERR_MEMORY, "%s", "out of memory");
    for (int i = 0; i < e->n_in; i++) {
        int s = ((const int32_t *)slot->data)[i];
        if (s < 0 || s >= nu) return fail(e, FB_ERR_DATA, "%s", "model array 'engine.in_slot' is out of range");
        e->in_slot[i] = s;
    }
    e->in_sign = copy_f64(e, d, "engine.in_sign", e->n_in, &rc);
    e->in_start = copy_f64(e, d, "engine.in_start", e->n_in, &rc);
    if (rc) return rc;
    if ((rc = read_names(e, d, "engine.in_names", e->n_in, &e->in_buf, &e->in_names))) return rc;
    e->n_out = e->out.n_out;
    if ((rc = read_names(e, d, "engine.out_names", e->n_out, &e->out_buf, &e->out_names))) return rc;
    e->rate_keys[0] = e->u_density;
    for (int k = 0; k < 3; k++) e->rate_keys[1 + k] = e->u_wind + k;
    /* the stepper, its state mirror and scratch */
    for (int i = 0; i < N_OPTIONS; i++) e->opt[i] = e->opt_default[i];
    if ((rc = build_march(e))) return rc;
    e->ms_len = fb_march_state_len(e->march);
    e->save_len = fb_march_save_len(e->march);
    e->ms = zalloc(e, e->ms_len, &rc);
    e->save = zalloc(e, e->save_len, &rc);
    e->inval = zalloc(e, e->n_in, &rc);
    e->du_prev = zalloc(e, nu, &rc);
    e->ustep = zalloc(e, nu, &rc);
    e->du = zalloc(e, nu, &rc);
    e->y = zalloc(e, e->n_out, &rc);
    e->ufield = zalloc(e, nu, &rc);
    e->uout = zalloc(e, nu, &rc);
    e->alpha_s = zalloc(e, (size_t)e->out.n_strips, &rc);
    e->alpha_r = zalloc(e, (size_t)e->out.n_rigid, &rc);
    e->val = zalloc(e, 2 * (size_t)e->out.n_surfaces + 2, &rc);
    if (rc) return rc;
    if (e->out.n_surfaces && (e->out.n_strips != fb_model_n_strips(e->model)
                              || e->out.n_rigid != fb_model_n_rigid(e->model)))
        return fail(e, FB_ERR_DATA, "%s", "model data: the validity monitoring's strips or rigid surfaces differ "
                    "from the model's");
    e->n_gust = 0;
    if (fb_data_get(d, "sys.n_gust") && fb_data_int(d, "sys.n_gust", &e->n_gust, e->msg)) return FB_ERR_DATA;
    e->x = e->ms + MS_HEAD;
    e->xdot = e->x + n;
    e->x_prev = e->xdot + n;
    e->u = e->x_prev + n;
    e->pos = e->u + nu;
    e->quat = e->pos + 3;
    /* station positions from the start state's shape (as flexbeam.simulate) */
    if ((rc = fb_stations_set_from_state(&e->stations, &e->out, e->x0)))
        return fail(e, rc, "%s", "the start state's shape could not be recovered");
    if ((rc = fb_trim_create(d, e->model, &e->trim, e->msg))) return rc;
    e->x0b = zalloc(e, n, &rc);
    e->u0b = zalloc(e, nu, &rc);
    e->in_start_b = zalloc(e, e->n_in, &rc);
    e->tx = zalloc(e, n, &rc);
    e->tu = zalloc(e, nu, &rc);
    if (rc) return rc;
    memcpy(e->x0b, e->x0, sizeof(double) * n);
    memcpy(e->u0b, e->u0, sizeof(double) * nu);
    memcpy(e->in_start_b, e->in_start, sizeof(double) * e->n_in);
    memcpy(e->q0b, e->q0, sizeof e->q0b);
    if (e->trim) fb_trim_start_report(e->trim, e->trim_rep, NULL);
    return fb_engine_reset(e);
}

fb_engine *fb_engine_create(const unsigned char *data, size_t len, char *msg)
{
    char local[FB_MSG_LEN];
    if (!msg) msg = local;
    msg[0] = '\0';
    if (!data || len == 0) {
        snprintf(msg, FB_MSG_LEN, "fb_engine_create: no model data given");
        return NULL;
    }
    fb_engine *e = calloc(1, sizeof *e);
    if (!e) {
        snprintf(msg, FB_MSG_LEN, "out of memory creating the engine");
        return NULL;
    }
    fb_data d;
    memset(&d, 0, sizeof d);
    int rc = fb_data_parse(data, len, &d, e->msg);
    if (!rc) {
        e->model_hash = fb_fnv1a(data, len);
        rc = build(e, &d);
    }
    fb_data_free(&d);
    if (rc) {
        snprintf(msg, FB_MSG_LEN, "%s", e->msg[0] ? e->msg : "the engine could not be created");
        fb_engine_free(e);
        return NULL;
    }
    e->msg[0] = '\0';
    return e;
}

void fb_engine_free(fb_engine *e)
{
    if (!e) return;
    fb_march_destroy(e->march);
    fb_trim_free(e->trim);
    if (e->model) fb_model_free(e->model);
    if (e->stations_ready) fb_stations_free(&e->stations);
    if (e->out_ready) fb_outputs_free(&e->out);
    double *bufs[] = {e->x0, e->u0, e->x_scale, e->dir_axes, e->in_sign, e->in_start, e->ms, e->save, e->inval,
                      e->du_prev, e->ustep, e->du, e->y, e->ufield, e->uout, e->alpha_s, e->alpha_r, e->val,
                      e->x0b, e->u0b, e->in_start_b, e->tx, e->tu};
    for (size_t i = 0; i < sizeof bufs / sizeof bufs[0]; i++) free(bufs[i]);
    free(e->dir_cols);
    free(e->in_slot);
    free(e->in_buf);
    free(e->out_buf);
    free((void *)e->in_names);
    free((void *)e->out_names);
    free(e);
}

const char *fb_engine_message(const fb_engine *e) { return e ? e->msg : "no engine"; }

/* ------------------------------------------------------------------ signals */

int fb_engine_n_inputs(const fb_engine *e) { return e ? e->n_in : 0; }
int fb_engine_n_outputs(const fb_engine *e) { return e ? e->n_out : 0; }

const char *fb_engine_input_name(const fb_engine *e, int i)
{
    return e && i >= 0 && i < e->n_in ? e->in_names[i] : NULL;
}

const char *fb_engine_output_name(const fb_engine *e, int i)
{
    return e && i >= 0 && i < e->n_out ? e->out_names[i] : NULL;
}

int fb_engine_input_index(const fb_engine *e, const char *name)
{
    if (!e || !name) return -1;
    for (int i = 0; i < e->n_in; i++)
        if (strcmp(e->in_names[i], name) == 0) return i;
    return -1;
}

int fb_engine_output_index(const fb_engine *e, const char *name)
{
    if (!e || !name) return -1;
    for (int i = 0; i < e->n_out; i++)
        if (strcmp(e->out_names[i], name) == 0) return i;
    return -1;
}


int fb_engine_set_option(fb_engine *e, const char *name, double value)
{
    if (!e) return FB_ERR_INPUT;
    if (!name) return fail(e, FB_ERR_INPUT, "%s", "fb_engine_set_option: no option name");
    if (!isfinite(value)) {
        snprintf(e->msg, FB_MSG_LEN, "option '%s' = %g is not finite", name, value);
        return FB_ERR_INPUT;
    }
    if (strcmp(name, FB_OPT_AUTO_RESTART_NAME) == 0) {
        e->auto_restart = value != 0.0;
        return FB_OK;
    }
    for (int k = 0; k < N_OPTIONS; k++) {
        if (strcmp(name, OPTION_NAMES[k]) != 0) continue;
        int ok = 1;
        switch (k) {
        case OPT_DT: ok = value > 0; break;
        case OPT_METHOD: ok = value == 0.0 || value == 1.0; break;
        case OPT_TOL: ok = value > 0; break;
        case OPT_MAXIT: ok = value >= 1 && value <= 1000 && value == floor(value); break;
        case OPT_HALV: ok = value >= 0 && value <= MAX_HALVINGS_CAP && value == floor(value); break;
        default: break;
        }
        if (!ok) {
            snprintf(e->msg, FB_MSG_LEN, "option '%s' = %g is out of range (internal_step_s > 0, method 0 or 1, tol > 0, "
                     "max_iter 1..1000, max_halvings 0..%d)", name, value, MAX_HALVINGS_CAP);
            return FB_ERR_INPUT;
        }
        double old = e->opt[k];
        e->opt[k] = value;
        if (k == OPT_ALT) fb_outputs_set_altitude(&e->out, value);
        if ((k == OPT_METHOD || k == OPT_TOL || k == OPT_MAXIT || k == OPT_HALV) && value != old) {
            int rc = build_march(e); /* the stepper's options are fixed at its creation */
            if (rc) {
                e->opt[k] = old;
                return rc;
            }
        }
        return FB_OK;
    }
    snprintf(e->msg, FB_MSG_LEN, "unknown option '%s' (internal_step_s, method, tol, max_iter, max_halvings, "
             "initial_altitude_m, auto_restart)", name);
    return FB_ERR_INPUT;
}

static void validity_reset(fb_engine *e)
{
    int ns = e->out.n_surfaces;
    for (int i = 0; i <= ns; i++) {
        e->val[2 * i] = 0.0;
        e->val[2 * i + 1] = NAN;
    }
    e->val_said = 0;
}

/* The angles of attack of the current state into the outputs' surface quantities (before
 * fb_outputs_eval), with the inputs of the march (AlphaMonitor sees the step's inputs). */
static int validity_angles(fb_engine *e)
{
    if (!e->out.n_surfaces) return FB_OK;
    int rc = fb_model_angles(e->model, e->x, e->u, e->alpha_s, e->alpha_r);
    if (rc) return fail(e, rc, "the angles of attack: %s", fb_model_message(e->model));
    fb_outputs_angles(&e->out, e->alpha_s, e->alpha_r);
    return FB_OK;
}

/* After fb_outputs_eval: the run's record (AlphaMonitor.report). */
static void validity_update(fb_engine *e)
{
    int ns = e->out.n_surfaces;
    if (!ns || e->val_paused) return;
    double t = e->ms[4];
    const double *Q = fb_outputs_quantities(&e->out) + e->out.n_quantities - ns;
    for (int s = 0; s < ns; s++) {
        double a = fabs(Q[s]);
        if (a > e->val[2 * s]) e->val[2 * s] = a;
        if (e->out.outside[s] && isnan(e->val[2 * s + 1])) e->val[2 * s + 1] = t;
    }
    double beta = fabs(fb_outputs_quantities(&e->out)[18]);
    if (isfinite(beta)) {
        if (beta > e->val[2 * ns]) e->val[2 * ns] = beta;
        if (beta > e->out.sideslip_limit && isnan(e->val[2 * ns + 1])) e->val[2 * ns + 1] = t;
    }
}

int fb_engine_reset(fb_engine *e)
{
    if (!e) return FB_ERR_INPUT;
    memcpy(e->inval, e->in_start, sizeof(double) * e->n_in);
    memset(e->du_prev, 0, sizeof(double) * e->nu);
    e->gust_on = 0;
    e->fresh = 1;
    fb_outputs_set_altitude(&e->out, e->opt[OPT_ALT]);
    e->msg[0] = '\0';
    /* the start state, at rest in the scheme's history, and fresh caches (as a new Stepper) */
    memcpy(e->pos, e->pos0, sizeof(double) * 3);
    memcpy(e->quat, e->q0, sizeof(double) * 4);
    int rc = compose_inputs(e, e->ustep);
    if (rc) return rc;
    if ((rc = fb_march_init(e->march, 0.0, e->x0, NULL, e->ustep, e->pos0, e->q0)))
        return fail(e, rc, "%s", fb_march_message(e->march));
    fb_march_save(e->march, e->save, e->save_len);
    fb_march_forget_caches(e->march, e->save);
    if ((rc = fb_march_restore(e->march, e->save, e->save_len))) return fail(e, rc, "%s", fb_march_message(e->march));
    fb_march_reset_stats(e->march);
    mirror(e);
    validity_reset(e);
    return FB_OK;
}

int fb_engine_set_input(fb_engine *e, int i, double value)
{
    if (!e) return FB_ERR_INPUT;
    if (i < 0 || i >= e->n_in) {
        snprintf(e->msg, FB_MSG_LEN, "input index %d is out of range (0..%d)", i, e->n_in - 1);
        return FB_ERR_INPUT;
    }
    if (!isfinite(value)) {
        snprintf(e->msg, FB_MSG_LEN, "input '%s' = %g is not finite; the input keeps %g", e->in_names[i], value,
                 e->inval[i]);
        return FB_ERR_INPUT;
    }
    int slot = e->in_slot[i];
    if (e->nd != 3 && slot >= e->u_wind && slot < e->u_wind + 3 && value != 0.0) {
        snprintf(e->msg, FB_MSG_LEN, "input '%s': a wind needs the three inertial axes in the model (write the model "
                 "data from a System built with inertial_axes=True)", e->in_names[i]);
        return FB_ERR_INPUT;
    }
    e->inval[i] = value;
    return e->fresh ? refresh_start_inputs(e) : FB_OK;
}

double fb_engine_get_input(const fb_engine *e, int i)
{
    return e && i >= 0 && i < e->n_in ? e->inval[i] : NAN;
}

int fb_engine_set_gust_field(fb_engine *e, double amplitude_m_s, double length_m, double front_m, const double *dir)
{
    if (!e) return FB_ERR_INPUT;
    if (!dir) return fail(e, FB_ERR_INPUT, "%s", "fb_engine_set_gust: no direction given");
    if (e->nd != 3 && e->stations.n > 0)
        return fail(e, FB_ERR_INPUT, "%s", "a gust needs the three inertial axes in the model: write the model data "
                    "from a System built with inertial_axes=True");
    int rc = fb_gust_discrete(&e->gust, amplitude_m_s, length_m, front_m, dir, e->msg);
    if (rc) return rc;
    e->gust_par[0] = amplitude_m_s;
    e->gust_par[1] = length_m;
    e->gust_par[2] = front_m;
    for (int k = 0; k < 3; k++) e->gust_par[3 + k] = dir[k];
    e->gust_on = 1;
    return e->fresh ? refresh_start_inputs(e) : FB_OK;
}

int fb_engine_set_gust(fb_engine *e, double amplitude_m_s, double length_m, double start_s, const double *dir)
{
    if (!e) return FB_ERR_INPUT;
    if (!isfinite(start_s)) return fail(e, FB_ERR_INPUT, "%s", "fb_engine_set_gust: start time is not finite");
    /* front where the reference node gets at start_s at its current inertial velocity along x */
    double C[9], v[3], V[3];
    for (int k = 0; k < 3; k++) V[k] = e->x[e->ref_cols[k]];
    fb_quat_matrix(e->quat, C);
    matvec3(C, V, v);
    return fb_engine_set_gust_field(e, amplitude_m_s, length_m, e->pos[0] + v[0] * (start_s - e->ms[4]), dir);
}

void fb_engine_clear_gust(fb_engine *e)
{
    if (!e) return;
    e->gust_on = 0;
    if (e->fresh) refresh_start_inputs(e);
}

/* ------------------------------------------------------------------ stepping */

/* One internal step with u = e->ustep (the stepper restores its state on failure). */
static int substep(fb_engine *e, double h, int restart)
{
    int rc = fb_march_step(e->march, e->ustep, h, restart);
    e->fresh = 0;
    if (rc) {
        snprintf(e->msg, FB_MSG_LEN, "%s", fb_march_message(e->march));
        return rc;
    }
    mirror(e);
    return FB_OK;
}

int fb_engine_step(fb_engine *e, double dt, int restart)
{
    if (!e) return FB_ERR_INPUT;
    if (!(dt > 0) || !isfinite(dt)) {
        snprintf(e->msg, FB_MSG_LEN, "step size %g s must be positive and finite", dt);
        return FB_ERR_INPUT;
    }
    double ratio = dt / e->opt[OPT_DT];
    int m = (int)ceil(ratio - 1e-9);
    if (m < 1) m = 1;
    if (ratio > 1e8) return fail(e, FB_ERR_INPUT, "%s", "step too large for internal_step_s (over 1e8 sub-steps)");
    double sub = dt / m, t_end = e->ms[4] + dt;
    for (int k = 0; k < m; k++) {
        int rc = compose_inputs_at(e, e->ustep, k == m - 1 ? t_end : e->ms[4] + sub);
        if (rc) return rc;
        if (!all_finite(e->ustep, e->nu)) return fail(e, FB_ERR_INPUT, "%s", "the inputs are not finite");
        int jump = restart && k == 0;
        for (int i = 0; i < e->nu; i++) {
            e->du[i] = e->ustep[i] - e->u[i];
            if (e->auto_restart && fabs(e->du[i]) > 10 * fabs(e->du_prev[i]) + 1e-12 * (1 + fabs(e->ustep[i]))) jump = 1;
        }
        /* m equal internal steps: equal steps keep the BDF2 coefficient, so the Newton factor is
         * reused (an end step of t_end - t, an ulp off, would refactorise) */
        rc = substep(e, sub, jump);
        if (!rc) memcpy(e->du_prev, e->du, sizeof(double) * e->nu);
        if (rc) return rc;
    }
    e->msg[0] = '\0';
    return FB_OK;
}

double fb_engine_time(const fb_engine *e) { return e ? e->ms[4] : NAN; }

int fb_engine_outputs(fb_engine *e, double *y)
{
    if (!e) return FB_ERR_INPUT;
    if (!y) return fail(e, FB_ERR_INPUT, "%s", "fb_engine_outputs: no output buffer");
    double w[3], *wp = NULL;
    if (e->gust_on) {
        double X[3]; /* the field carried by the start's wind, as in compose_inputs_at */
        for (int k = 0; k < 3; k++) X[k] = e->pos[k] - e->ms[4] * e->u0[e->u_wind + k];
        fb_gust_eval(&e->gust, X, w);
        wp = w;
    }
    e->fresh = 0; /* the inputs in force at this time are now seen: later changes wait for a step */
    const double *u = e->u;
    if (e->n_gust) {
        /* wind inputs went to the stations' winds: the outputs see them as the uniform wind
         * (flexbeam.simulate's evaluate) */
        memcpy(e->uout, e->u, sizeof(double) * e->nu);
        for (int k = 0; k < 3; k++) e->uout[e->u_wind + k] = e->u0[e->u_wind + k];
        for (int i = 0; i < e->n_in; i++) {
            int slot = e->in_slot[i];
            if (slot >= e->u_wind && slot < e->u_wind + 3) e->uout[slot] += e->in_sign[i] * e->inval[i];
        }
        u = e->uout;
    }
    int rc = validity_angles(e);
    if (rc) return rc;
    rc = fb_outputs_eval(&e->out, e->x, e->xdot, e->pos, e->quat, u, wp, y);
    if (rc) return fail(e, rc, "%s", "an output is not finite (the motion diverged?)");
    validity_update(e);
    return FB_OK;
}

/* ------------------------------------------------------------------ validity monitoring */

int fb_engine_n_surfaces(const fb_engine *e) { return e ? e->out.n_surfaces : 0; }

const char *fb_engine_surface_name(const fb_engine *e, int i) { return e ? fb_outputs_surface_name(&e->out, i) : NULL; }

int fb_engine_validity(const fb_engine *e, double *report)
{
    if (!e || !report) return FB_ERR_INPUT;
    memcpy(report, e->val, sizeof(double) * (2 * (size_t)e->out.n_surfaces + 2));
    return FB_OK;
}

void fb_engine_validity_pause(fb_engine *e, int paused)
{
    if (e) e->val_paused = paused != 0;
}

int fb_engine_validity_message(fb_engine *e, char *buf, size_t len)
{
    if (!e || !buf || len == 0) return 0;
    const fb_outputs *o = &e->out;
    int ns = o->n_surfaces;
    if (!(e->val_said & 1)) {
        int first = -1;
        for (int s = 0; s < ns; s++)
            if (!isnan(e->val[2 * s + 1]) && (first < 0 || e->val[2 * s + 1] < e->val[2 * first + 1])) first = s;
        if (first >= 0) {
            e->val_said |= 1;
            snprintf(buf, len, "surface '%s': angle of attack outside %s [%.3g, %.3g] rad from t = %.6g s (max |alpha| "
                     "so far %.3g rad); later loads there are outside what the aerodynamic model describes (give "
                     "the airfoils tables over the angles met); reported once",
                     fb_outputs_surface_name(o, first),
                     o->alpha_bound[first] ? "its airfoil table's range" : "the attached range alpha_stall_rad (no stall model)",
                     o->alpha_low[first], o->alpha_high[first], e->val[2 * first + 1], e->val[2 * first]);
            return 1;
        }
    }
    if (!(e->val_said & 2) && ns && !isnan(e->val[2 * ns + 1])) {
        e->val_said |= 2;
        snprintf(buf, len, "sideslip beyond %.3g rad from t = %.6g s (max |beta| so far %.3g rad): strip theory with a "
                 "cross-flow drag does not describe a yawed aircraft there; reported once", o->sideslip_limit,
                 e->val[2 * ns + 1], e->val[2 * ns]);
        return 1;
    }
    return 0;
}

int fb_engine_n_unknowns(const fb_engine *e) { return e ? e->n : 0; }
const double *fb_engine_x(const fb_engine *e) { return e ? e->x : NULL; }

/* ------------------------------------------------------------------ serialised state */

/* Layout (little-endian):
 *   8 bytes "FBSTATE\0", uint32 version, uint32 n, uint32 nu, uint32 n_in, uint64 model hash,
 *   doubles: fresh, gust_on, auto_restart, options[6], gust[6], inputs (n_in), du_prev (nu),
 *            stepper stats[5] (informative, not restored), the stepper's save image (fb_march_save: state and caches),
 *   uint64 FNV-1a of every byte before it. */
#define HEAD_BYTES 32
#define N_SCALARS (3 + N_OPTIONS + 6 + 5)

size_t fb_engine_state_size(const fb_engine *e)
{
    if (!e) return 0;
    return HEAD_BYTES + 8 * ((size_t)N_SCALARS + (size_t)e->n_in + (size_t)e->nu + e->save_len) + 8;
}

static void put_u32(unsigned char *p, uint32_t v) { for (int i = 0; i < 4; i++) p[i] = (unsigned char)(v >> (8 * i)); }
static void put_u64(unsigned char *p, uint64_t v) { for (int i = 0; i < 8; i++) p[i] = (unsigned char)(v >> (8 * i)); }
static uint32_t get_u32(const unsigned char *p) { uint32_t v = 0; for (int i = 0; i < 4; i++) v |= (uint32_t)p[i] << (8 * i); return v; }
static uint64_t get_u64(const unsigned char *p) { uint64_t v = 0; for (int i = 0; i < 8; i++) v |= (uint64_t)p[i] << (8 * i); return v; }
static void put_f64(unsigned char **p, double v) { uint64_t b; memcpy(&b, &v, 8); put_u64(*p, b); *p += 8; }
static double get_f64(const unsigned char **p) { uint64_t b = get_u64(*p); double v; memcpy(&v, &b, 8); *p += 8; return v; }
/* On a little-endian host the image's bytes are the doubles' own: copied at once (a rollback
 * state is saved every communication step), else byte by byte. */
static int little_endian(void) { const uint16_t one = 1; unsigned char b; memcpy(&b, &one, 1); return b == 1; }
static void put_arr(unsigned char **p, const double *a, size_t n)
{
    if (little_endian()) { memcpy(*p, a, 8 * n); *p += 8 * n; return; }
    for (size_t i = 0; i < n; i++) put_f64(p, a[i]);
}
static void get_arr(const unsigned char **p, double *a, size_t n)
{
    if (little_endian()) { memcpy(a, *p, 8 * n); *p += 8 * n; return; }
    for (size_t i = 0; i < n; i++) a[i] = get_f64(p);
}

/* The image without its checksum (the last 8 bytes are left as they are). */
static int write_state(const fb_engine *e, unsigned char *buf, size_t len)
{
    if (!e || !buf) return FB_ERR_INPUT;
    size_t size = fb_engine_state_size(e);
    if (len < size) return FB_ERR_INPUT;
    if (fb_march_save(e->march, e->save, e->save_len)) return FB_ERR_STATE;
    memcpy(buf, STATE_MAGIC, 8);
    put_u32(buf + 8, STATE_VERSION);
    put_u32(buf + 12, (uint32_t)e->n);
    put_u32(buf + 16, (uint32_t)e->nu);
    put_u32(buf + 20, (uint32_t)e->n_in);
    put_u64(buf + 24, e->model_hash);
    unsigned char *p = buf + HEAD_BYTES;
    double sc[3] = {e->fresh, e->gust_on, e->auto_restart};
    fb_march_stats st;
    fb_march_get_stats(e->march, &st);
    double stv[5] = {(double)st.steps, (double)st.iterations, (double)st.factorizations, (double)st.jacobians,
                     (double)st.rejected};
    put_arr(&p, sc, 3);
    put_arr(&p, e->opt, N_OPTIONS);
    put_arr(&p, e->gust_par, 6);
    put_arr(&p, e->inval, (size_t)e->n_in);
    put_arr(&p, e->du_prev, (size_t)e->nu);
    put_arr(&p, stv, 5);
    put_arr(&p, e->save, e->save_len);
    return FB_OK;
}

int fb_engine_get_state(const fb_engine *e, unsigned char *buf, size_t len)
{
    int rc = write_state(e, buf, len);
    if (!rc) fb_engine_seal_state(buf, fb_engine_state_size(e));
    return rc;
}

int fb_engine_copy_state(const fb_engine *e, unsigned char *buf, size_t len)
{
    return write_state(e, buf, len);
}

void fb_engine_seal_state(unsigned char *buf, size_t len)
{
    if (buf && len >= 8) put_u64(buf + len - 8, fb_fnv1a(buf, len - 8));
}

static int read_state(fb_engine *e, const unsigned char *buf, size_t len, int verify);

int fb_engine_set_state(fb_engine *e, const unsigned char *buf, size_t len)
{
    return read_state(e, buf, len, 1);
}

int fb_engine_restore_copy(fb_engine *e, const unsigned char *buf, size_t len)
{
    return read_state(e, buf, len, 0);
}

/* fb_engine_set_state; without verify the checksum is not checked (a copy of this process's). */
static int read_state(fb_engine *e, const unsigned char *buf, size_t len, int verify)
{
    if (!e) return FB_ERR_INPUT;
    size_t size = fb_engine_state_size(e);
    if (!buf || len != size) {
        snprintf(e->msg, FB_MSG_LEN, "serialised state has %lu bytes, this engine's has %lu",
                 (unsigned long)(buf ? len : 0), (unsigned long)size);
        return FB_ERR_STATE;
    }
    if (memcmp(buf, STATE_MAGIC, 8) != 0) return fail(e, FB_ERR_STATE, "%s", "serialised state: not an engine state");
    if (verify && get_u64(buf + size - 8) != fb_fnv1a(buf, size - 8))
        return fail(e, FB_ERR_STATE, "%s", "serialised state: checksum mismatch (corrupted)");
    if (get_u32(buf + 8) != STATE_VERSION)
        return fail(e, FB_ERR_STATE, "%s", "serialised state: written by another engine version");
    if (get_u32(buf + 12) != (uint32_t)e->n || get_u32(buf + 16) != (uint32_t)e->nu ||
        get_u32(buf + 20) != (uint32_t)e->n_in || get_u64(buf + 24) != e->model_hash)
        return fail(e, FB_ERR_STATE, "%s", "serialised state: written for another model");
    const unsigned char *p = buf + HEAD_BYTES;
    double sc[3], opt[N_OPTIONS], gp[6], stv[5];
    get_arr(&p, sc, 3);
    get_arr(&p, opt, N_OPTIONS);
    get_arr(&p, gp, 6);
    const unsigned char *inputs = p;
    p += 8 * ((size_t)e->n_in + (size_t)e->nu);
    get_arr(&p, stv, 5);
    if (!all_finite(sc, 3) || !all_finite(opt, N_OPTIONS) || !all_finite(gp, 6) || !(opt[OPT_DT] > 0) ||
        !(opt[OPT_TOL] > 0) || !(opt[OPT_METHOD] == 0.0 || opt[OPT_METHOD] == 1.0) || opt[OPT_MAXIT] < 1 ||
        opt[OPT_MAXIT] > 1000 || opt[OPT_MAXIT] != floor(opt[OPT_MAXIT]) || opt[OPT_HALV] < 0 ||
        opt[OPT_HALV] > MAX_HALVINGS_CAP || opt[OPT_HALV] != floor(opt[OPT_HALV]))
        return fail(e, FB_ERR_STATE, "%s", "serialised state: invalid values");
    fb_gust g;
    if (sc[1] != 0.0 && fb_gust_discrete(&g, gp[0], gp[1], gp[2], gp + 3, e->msg)) return FB_ERR_STATE;
    /* the stepper's options first (a rebuild keeps the current state), then its saved image */
    int rebuild = opt[OPT_METHOD] != e->opt[OPT_METHOD] || opt[OPT_TOL] != e->opt[OPT_TOL] ||
                  opt[OPT_MAXIT] != e->opt[OPT_MAXIT] || opt[OPT_HALV] != e->opt[OPT_HALV];
    double saved_opt[N_OPTIONS];
    memcpy(saved_opt, e->opt, sizeof saved_opt);
    memcpy(e->opt, opt, sizeof opt);
    if (rebuild && build_march(e)) {
        memcpy(e->opt, saved_opt, sizeof saved_opt);
        return FB_ERR_STATE;
    }
    get_arr(&p, e->save, e->save_len);
    if (fb_march_restore(e->march, e->save, e->save_len)) {
        snprintf(e->msg, FB_MSG_LEN, "serialised state: %s", fb_march_message(e->march));
        mirror(e); /* the stepper refused it before changing anything but its caches */
        return FB_ERR_STATE;
    }
    mirror(e);
    e->fresh = sc[0] != 0.0;
    e->gust_on = sc[1] != 0.0;
    e->auto_restart = sc[2] != 0.0;
    fb_outputs_set_altitude(&e->out, e->opt[OPT_ALT]);
    memcpy(e->gust_par, gp, sizeof gp);
    if (e->gust_on) e->gust = g;
    get_arr(&inputs, e->inval, (size_t)e->n_in);
    get_arr(&inputs, e->du_prev, (size_t)e->nu);
    (void)stv; /* the saved work counters are for information: the stepper keeps counting its own */
    e->msg[0] = '\0';
    return FB_OK;
}

/* ------------------------------------------------------------------ additions (see fb_engine.h) */

const double *fb_engine_xdot(const fb_engine *e) { return e ? e->xdot : NULL; }

void fb_engine_stats(const fb_engine *e, long *counts)
{
    if (!e || !counts) return;
    fb_march_stats st;
    fb_march_get_stats(e->march, &st);
    counts[0] = st.steps;
    counts[1] = st.iterations;
    counts[2] = st.factorizations;
    counts[3] = st.jacobians;
    counts[4] = st.rejected;
}

int fb_engine_run(fb_engine *e, double dt, int n_steps, int save_every, double *y, double *x)
{
    if (!e) return FB_ERR_INPUT;
    if (n_steps < 0 || save_every < 1) return fail(e, FB_ERR_INPUT, "%s", "fb_engine_run: n_steps >= 0, save_every >= 1");
    int saved = 0;
    for (int i = 1; i <= n_steps; i++) {
        int rc = fb_engine_step(e, dt, 0);
        if (rc) return rc;
        if (i % save_every == 0 || i == n_steps) {
            if (y && (rc = fb_engine_outputs(e, y + (size_t)saved * e->n_out))) return rc;
            if (x) memcpy(x + (size_t)saved * e->n, e->x, sizeof(double) * e->n);
            saved++;
        }
    }
    return FB_OK;
}

int fb_engine_step_u(fb_engine *e, const double *u, double dt, int restart)
{
    if (!e) return FB_ERR_INPUT;
    if (!u) return fail(e, FB_ERR_INPUT, "%s", "fb_engine_step_u: no inputs");
    memcpy(e->ustep, u, sizeof(double) * e->nu);
    return substep(e, dt, restart != 0);
}

int fb_engine_set_march_state(fb_engine *e, double t, const double *x, const double *xdot, const double *x_prev,
                              double dt_prev, const double *u, const double *position, const double *quaternion)
{
    if (!e) return FB_ERR_INPUT;
    if (!x || !xdot || !u || !position || !quaternion)
        return fail(e, FB_ERR_INPUT, "%s", "fb_engine_set_march_state: a NULL array");
    int n = e->n;
    if (!isfinite(t) || !isfinite(dt_prev) || dt_prev < 0 || !all_finite(x, n) || !all_finite(xdot, n) ||
        !all_finite(u, e->nu) || !all_finite(position, 3) || !all_finite(quaternion, 4) ||
        (x_prev && !all_finite(x_prev, n)))
        return fail(e, FB_ERR_INPUT, "%s", "fb_engine_set_march_state: non-finite or negative values");
    /* the mirror holds the stepper's header (magic, version, sizes): fill its body */
    double *s = e->save; /* scratch of at least ms_len doubles */
    memcpy(s, e->ms, sizeof(double) * MS_HEAD);
    s[4] = t;
    s[5] = dt_prev;
    s[6] = x_prev != NULL;
    double *p = s + MS_HEAD;
    memcpy(p, x, sizeof(double) * n);
    memcpy(p + n, xdot, sizeof(double) * n);
    memcpy(p + 2 * n, x_prev ? x_prev : x, sizeof(double) * n);
    memcpy(p + 3 * n, u, sizeof(double) * e->nu);
    memcpy(p + 3 * n + e->nu, position, sizeof(double) * 3);
    memcpy(p + 3 * n + e->nu + 3, quaternion, sizeof(double) * 4);
    if (fb_march_set_state(e->march, s, e->ms_len)) return fail(e, FB_ERR_INPUT, "%s", fb_march_message(e->march));
    mirror(e);
    e->fresh = 0;
    return FB_OK;
}

int fb_engine_march_state(const fb_engine *e, double *t_dtprev, double *x, double *xdot, double *x_prev, double *u,
                          double *position, double *quaternion)
{
    if (!e) return 0;
    if (t_dtprev) {
        t_dtprev[0] = e->ms[4];
        t_dtprev[1] = e->ms[5];
    }
    if (x) memcpy(x, e->x, sizeof(double) * e->n);
    if (xdot) memcpy(xdot, e->xdot, sizeof(double) * e->n);
    if (x_prev) memcpy(x_prev, e->x_prev, sizeof(double) * e->n);
    if (u) memcpy(u, e->u, sizeof(double) * e->nu);
    if (position) memcpy(position, e->pos, sizeof(double) * 3);
    if (quaternion) memcpy(quaternion, e->quat, sizeof(double) * 4);
    return e->ms[6] != 0.0;
}

/* ------------------------------------------------------------------ re-trim (trim.c) */

typedef char fb_trim_report_size_check[FB_TRIM_REPORT_LEN == FB_ENGINE_TRIM_REPORT ? 1 : -1];

/* (x, u, q) as the start: the named inputs' start values follow u, the stations the shape;
 * then a reset */
static int set_start(fb_engine *e, const double *x, const double *u, const double *q)
{
    memcpy(e->x0, x, sizeof(double) * e->n);
    memcpy(e->u0, u, sizeof(double) * e->nu);
    memcpy(e->q0, q, sizeof e->q0);
    for (int i = 0; i < e->n_in; i++) {
        int slot = e->in_slot[i];
        int wind = slot >= e->u_wind && slot < e->u_wind + 3;
        e->in_start[i] = wind ? e->in_start_b[i] : e->in_sign[i] * u[slot];
    }
    int rc = fb_stations_set_from_state(&e->stations, &e->out, e->x0);
    if (rc) return fail(e, rc, "%s", "the start state's shape could not be recovered");
    return fb_engine_reset(e);
}

int fb_engine_can_trim(const fb_engine *e) { return e && e->trim; }

int fb_engine_trim(fb_engine *e, double airspeed_m_s, double density_kg_m3, double flight_path_angle_rad,
                   double *report)
{
    return fb_engine_trim_maneuver(e, airspeed_m_s, density_kg_m3, flight_path_angle_rad, 0.0, 1.0, 0.0, 0.0, report);
}

int fb_engine_trim_maneuver(fb_engine *e, double airspeed_m_s, double density_kg_m3, double flight_path_angle_rad,
                            double bank_angle_rad, double load_factor, double sideslip_rad, double turn_at_sideslip,
                            double *report)
{
    if (!e) return FB_ERR_INPUT;
    if (!e->trim)
        return fail(e, FB_ERR_STATE, "%s", "this model data has no trim arrays (a clamped structure, or data written "
                    "without flexbeam.engine.trim_data): it cannot be trimmed at another condition");
    double q[4], rep[FB_TRIM_REPORT_LEN];
    memcpy(q, e->q0b, sizeof q); /* (a clamped wing's attitude stays its own) */
    double man[4] = {bank_angle_rad, load_factor, sideslip_rad, turn_at_sideslip};
    int rc = fb_trim_solve_maneuver(e->trim, e->u0b, airspeed_m_s, density_kg_m3, flight_path_angle_rad, man, e->tx,
                                    e->tu, q, rep, e->msg);
    if (rc) return rc;
    if ((rc = set_start(e, e->tx, e->tu, q))) return rc;
    memcpy(e->trim_rep, rep, sizeof rep);
    if (report) memcpy(report, rep, sizeof rep);
    return FB_OK;
}

int fb_engine_trim_report(const fb_engine *e, double *report)
{
    if (!e || !e->trim || !report) return FB_ERR_INPUT;
    memcpy(report, e->trim_rep, sizeof e->trim_rep);
    return FB_OK;
}

int fb_engine_start_reset(fb_engine *e)
{
    if (!e) return FB_ERR_INPUT;
    if (e->trim) fb_trim_start_report(e->trim, e->trim_rep, NULL);
    return set_start(e, e->x0b, e->u0b, e->q0b);
}
