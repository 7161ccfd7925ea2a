/* The model behind both FMI front ends: instance, variables, stepping, FMU
 * states, directional derivatives, resource URIs and logging (see fmi_common.h). */
#include "fmi_common.h"

#include "../engine/fb_dae.h"
#include "../engine/fb_data.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define STATE_MAGIC "FBFMUST"
#define STATE_VERSION 2u /* 2: the restart rule is the engine's (no input history of the FMU's own) */
/* a step shorter than this fraction of the internal step only advances time (state held) */
#define TINY_STEP 1e-9

/* The first word of every live FMU state: not a valid address on 64-bit platforms (on x86-64
 * and AArch64 its top bits make it non-canonical), so a state is never mistaken for the address
 * of the importer's variable holding one, and the reverse (fb_state_release). */
#define LIVE_STATE UINT64_C(0x8BADF00D5EED57A7)

struct fb_fmu_state {
    uint64_t live;   /* LIVE_STATE while allocated */
    double time, start_time;
    int fmi_state;
    double last_h;
    double par[FB_N_PARAMS];
    double *in_value;
    unsigned char *engine;
    int sealed;                   /* engine holds its checksum (deserialised), else a copy */
    int n_in;
    size_t engine_size;
};

/* ------------------------------------------------------------------ logging */

void fb_log(fb_instance *c, int status, const char *fmt, ...)
{
    if (!c || !c->logger) return;
    if (status < FBS_WARNING && !c->logging_on) return;
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    const char *cat = status >= FBS_ERROR ? "logStatusError" : status >= FBS_WARNING ? "logStatusWarning" : "logAll";
    c->logger(c->env, c->name ? c->name : "", status, cat, msg);
}

static const char *state_name(int s)
{
    switch (s) {
    case FBM_INSTANTIATED: return "instantiated";
    case FBM_INIT: return "initialization mode";
    case FBM_STEP: return "step mode";
    case FBM_STEP_FAILED: return "step failed (after a discarded doStep)";
    case FBM_TERMINATED: return "terminated";
    case FBM_ERROR: return "error";
    case FBM_FATAL: return "fatal";
    default: return "unknown";
    }
}

int fb_allowed(fb_instance *c, const char *fn, int states)
{
    if (!c) return 0;
    if (c->state & states) return 1;
    fb_log(c, FBS_ERROR, "%s may not be called in state '%s'", fn, state_name(c->state));
    return 0;
}

int fb_status(fb_instance *c, int status)
{
    if (c && status >= FBS_ERROR) c->state = status == FBS_FATAL ? FBM_FATAL : FBM_ERROR;
    return status;
}

/* ------------------------------------------------------------------ resource URI */

static int hexval(int ch)
{
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
}

int fb_uri_to_path(const char *uri, char *out, size_t outlen)
{
    if (!uri || !out || outlen == 0) return 1;
    const char *p = uri;
    if (strncmp(p, "file:", 5) == 0) {
        p += 5;
        if (strncmp(p, "//", 2) == 0) {          /* authority: empty or localhost */
            p += 2;
            if (strncmp(p, "localhost/", 10) == 0) p += 9;
            else if (*p != '/') return 1;        /* another host: not a local file */
        }
        if (*p != '/') return 1;
        /* file:///C:/dir -> C:/dir */
        if (((p[1] >= 'A' && p[1] <= 'Z') || (p[1] >= 'a' && p[1] <= 'z')) && (p[2] == ':' || p[2] == '|')) p++;
    } else if (strstr(p, "://")) {
        return 1;                                /* a scheme other than file */
    }
    size_t k = 0;
    for (; *p; p++) {
        int ch = (unsigned char)*p;
        if (ch == '%') {
            int hi = hexval((unsigned char)p[1]), lo = hi < 0 ? -1 : hexval((unsigned char)p[2]);
            if (hi < 0 || lo < 0) return 1;
            ch = 16 * hi + lo;
            p += 2;
        }
        if (k + 1 >= outlen) return 1;
        out[k++] = (char)ch;
    }
    while (k > 1 && (out[k - 1] == '/' || out[k - 1] == '\\')) k--;
    out[k] = '\0';
    return k == 0;
}

/* ------------------------------------------------------------------ instance */

static unsigned char *read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    unsigned char *buf = NULL;
    long n = -1;
    if (fseek(f, 0, SEEK_END) == 0) n = ftell(f);
    if (n > 0 && fseek(f, 0, SEEK_SET) == 0) {
        buf = malloc((size_t)n);
        if (buf && fread(buf, 1, (size_t)n, f) != (size_t)n) {
            free(buf);
            buf = NULL;
        }
    }
    fclose(f);
    *len = buf ? (size_t)n : 0;
    return buf;
}

static char *dup_str(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d) memcpy(d, s, n);
    return d;
}

/* NUL-separated names stored one byte per int32 into a new buffer; the count found */
static char *names_from(const fb_entry *e, int *count)
{
    *count = 0;
    if (!e || e->dtype != FB_I32 || e->size <= 0) return NULL;
    const int32_t *v = e->data;
    char *buf = malloc((size_t)e->size + 1);
    if (!buf) return NULL;
    for (int64_t i = 0; i < e->size; i++) {
        if (v[i] < 0 || v[i] > 255) { free(buf); return NULL; }
        buf[i] = (char)v[i];
        if (v[i] == 0) (*count)++;
    }
    buf[e->size] = '\0';
    return buf;
}

static int load_tables(fb_instance *c, const fb_data *d, const char *token, char *msg)
{
    int fmt = 0;
    if (fb_data_int(d, "fmu.format", &fmt, msg)) return 1;
    if (fmt != FB_FMU_FORMAT) {
        snprintf(msg, FB_MSG_LEN, "the model data has FMU format %d, this binary reads %d: rebuild the FMU", fmt,
                 FB_FMU_FORMAT);
        return 1;
    }
    int ng = 0;
    char *guid = names_from(fb_data_get(d, "fmu.guid"), &ng);
    if (!guid || ng != 1) {
        free(guid);
        snprintf(msg, FB_MSG_LEN, "the model data has no valid fmu.guid");
        return 1;
    }
    int same = token && strcmp(token, guid) == 0;
    if (!same) {
        snprintf(msg, FB_MSG_LEN, "the GUID/instantiation token '%s' is not this FMU's ('%s'): the importer read "
                 "another modelDescription.xml", token ? token : "(null)", guid);
        free(guid);
        return 1;
    }
    free(guid);
    int nn = 0;
    c->names_buf = names_from(fb_data_get(d, "fmu.var_names"), &nn);
    const int32_t *kind = fb_data_i32(d, "fmu.var_kind", nn, msg);
    const int32_t *index = kind ? fb_data_i32(d, "fmu.var_index", nn, msg) : NULL;
    const double *lo = index ? fb_data_f64(d, "fmu.var_min", nn, msg) : NULL;
    const double *hi = lo ? fb_data_f64(d, "fmu.var_max", nn, msg) : NULL;
    const double *start = hi ? fb_data_f64(d, "fmu.var_start", nn, msg) : NULL;
    if (!c->names_buf || nn == 0 || !start) {
        if (!c->names_buf) snprintf(msg, FB_MSG_LEN, "the model data has no valid fmu.var_names");
        return 1;
    }
    c->vars = calloc((size_t)nn, sizeof *c->vars);
    if (!c->vars) { snprintf(msg, FB_MSG_LEN, "out of memory"); return 1; }
    c->nvar = nn;
    const char *name = c->names_buf;
    for (int k = 0; k < nn; k++) {
        fb_var *v = &c->vars[k];
        v->name = name;
        name += strlen(name) + 1;
        v->kind = kind[k];
        v->index = index[k];
        v->min = lo[k];
        v->max = hi[k];
        v->start = start[k];
        int bound = v->kind == FB_VAR_PARAMETER ? FB_N_PARAMS : v->kind == FB_VAR_INPUT ? c->n_in
                    : v->kind == FB_VAR_OUTPUT ? c->n_out : v->kind == FB_VAR_TRIM ? FB_ENGINE_TRIM_REPORT : 1;
        if (v->kind == FB_VAR_TRIM && !fb_engine_can_trim(c->eng)) bound = 0;
        if (v->kind < 0 || v->kind > FB_VAR_TRIM || (v->kind != FB_VAR_CONSTANT && (v->index < 0 || v->index >= bound))) {
            snprintf(msg, FB_MSG_LEN, "variable '%s' of the model data has kind %d index %d, outside the engine's tables",
                     v->name, v->kind, v->index);
            return 1;
        }
        if (v->kind == FB_VAR_PARAMETER) c->par[v->index] = v->start;
        if (v->kind == FB_VAR_PARAMETER && v->index == FB_PAR_TRIM_GAMMA) c->has_gamma = 1;
        if (v->kind == FB_VAR_PARAMETER && v->index == FB_PAR_TRIM_DENSITY) c->has_rho = 1;
    }
    return 0;
}

static void set_defaults(fb_instance *c)
{
    /* wings level when the FMU has no maneuver parameters; the build-time trim's maneuver */
    c->par[FB_PAR_TRIM_LOAD_FACTOR] = 1.0;
    c->man[0] = c->man[2] = c->man[3] = 0.0;
    c->man[1] = 1.0;
    for (int k = 0; k < c->nvar; k++)
        if (c->vars[k].kind == FB_VAR_PARAMETER) c->par[c->vars[k].index] = c->vars[k].start;
    for (int i = 0; i < c->n_in; i++) {
        c->in_value[i] = fb_engine_get_input(c->eng, i);
        c->in_set[i] = 0;
    }
    c->time = c->start_time = 0.0;
    c->y_valid = 0;
    c->last_h = c->par[FB_PAR_INTERNAL_STEP];
}

fb_instance *fb_instantiate(int fmi_version, const char *instance_name, const char *resource_dir, const char *token,
                            void *env, fb_log_fn logger, int logging_on)
{
    fb_instance *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->fmi_version = fmi_version;
    c->env = env;
    c->logger = logger;
    c->logging_on = logging_on;
    c->name = dup_str(instance_name ? instance_name : "");
    c->state = FBM_INSTANTIATED;
    char msg[FB_MSG_LEN] = "";
    char path[4096];
    if (!resource_dir) {
        fb_log(c, FBS_ERROR, "no resource location given: the FMU needs its resources folder");
        fb_free_instance(c);
        return NULL;
    }
    int n = snprintf(path, sizeof path, "%s/%s", resource_dir, FB_FMU_DATA_FILE);
    if (n < 0 || (size_t)n >= sizeof path) {
        fb_log(c, FBS_ERROR, "the resource path is too long");
        fb_free_instance(c);
        return NULL;
    }
    size_t len = 0;
    unsigned char *bytes = read_file(path, &len);
    if (!bytes) {
        fb_log(c, FBS_ERROR, "cannot read the model data '%s' (resource location '%s')", path, resource_dir);
        fb_free_instance(c);
        return NULL;
    }
    fb_data d = {0};
    int rc = fb_data_parse(bytes, len, &d, msg);
    if (!rc) {
        c->eng = fb_engine_create(bytes, len, msg);
        rc = c->eng == NULL;
    }
    free(bytes);
    if (!rc) {
        c->n_in = fb_engine_n_inputs(c->eng);
        c->n_out = fb_engine_n_outputs(c->eng);
        rc = load_tables(c, &d, token, msg);
    }
    fb_data_free(&d);
    /* the engine restarts the history where an input jumps (flexbeam.simulate's rule, engine.c) */
    if (!rc && fb_engine_set_option(c->eng, FB_OPT_AUTO_RESTART_NAME, 1.0)) {
        snprintf(msg, FB_MSG_LEN, "%s", fb_engine_message(c->eng));
        rc = 1;
    }
    if (!rc) {
        c->state_size = fb_engine_state_size(c->eng);
        c->in_value = calloc((size_t)c->n_in + 1, sizeof(double));
        c->in_set = calloc((size_t)c->n_in + 1, sizeof(int));
        c->y = calloc((size_t)c->n_out + 1, sizeof(double));
        c->y_pert = calloc((size_t)c->n_out + (size_t)c->n_in + 1, sizeof(double));
        c->dd_state = malloc(c->state_size + 1);
        if (!c->in_value || !c->in_set || !c->y || !c->y_pert || !c->dd_state) {
            snprintf(msg, FB_MSG_LEN, "out of memory");
            rc = 1;
        }
    }
    if (rc) {
        fb_log(c, FBS_ERROR, "instantiation failed: %s", msg);
        fb_free_instance(c);
        return NULL;
    }
    set_defaults(c);
    return c;
}

void fb_free_instance(fb_instance *c)
{
    if (!c) return;
    fb_engine_free(c->eng);
    free(c->name);
    free(c->names_buf);
    free(c->vars);
    free(c->in_value);
    free(c->in_set);
    free(c->y);
    free(c->y_pert);
    free(c->dd_state);
    free(c->front);
    free(c);
}

/* ------------------------------------------------------------------ life cycle */

int fb_setup(fb_instance *c, double start_time)
{
    if (!isfinite(start_time)) {
        fb_log(c, FBS_ERROR, "the start time %g is not finite", start_time);
        return FBS_ERROR;
    }
    c->start_time = c->time = start_time;
    return FBS_OK;
}

int fb_enter_init(fb_instance *c)
{
    (void)c;
    return FBS_OK;
}

/* the first input outside its limits, or -1 */
static int bad_input(const fb_instance *c, int *var)
{
    for (int k = 0; k < c->nvar; k++) {
        const fb_var *v = &c->vars[k];
        if (v->kind != FB_VAR_INPUT) continue;
        double x = c->in_value[v->index];
        if (!isfinite(x) || x < v->min || x > v->max) {
            *var = k;
            return v->index;
        }
    }
    return -1;
}

static void log_bad_input(fb_instance *c, int status, int k, const char *what)
{
    const fb_var *v = &c->vars[k];
    fb_log(c, status, "input '%s' = %g is outside its limits [%g, %g]%s", v->name, c->in_value[v->index], v->min,
           v->max, what);
}

static int engine_fail(fb_instance *c, const char *what)
{
    fb_log(c, FBS_ERROR, "%s: %s", what, fb_engine_message(c->eng));
    return FBS_ERROR;
}

/* the importer's input values into the engine (effective from the next step) */
static int push_inputs(fb_instance *c)
{
    for (int i = 0; i < c->n_in; i++)
        if (fb_engine_get_input(c->eng, i) != c->in_value[i] && fb_engine_set_input(c->eng, i, c->in_value[i]))
            return engine_fail(c, "setting an input");
    return FBS_OK;
}

/* Trim at the trim_* parameters when they differ from the condition of the trim the engine
 * starts from (the build-time one at first): fb_engine_trim_maneuver from the build-time trim.
 * The inputs the importer has not set to a value other than their declared start take the new
 * trim's values (density, thrust, trim controls). */
static int ensure_trim(fb_instance *c)
{
    double rep[FB_ENGINE_TRIM_REPORT];
    if (!fb_engine_can_trim(c->eng) || fb_engine_trim_report(c->eng, rep)) return FBS_OK;
    double U = c->par[FB_PAR_TRIM_AIRSPEED], rho = c->par[FB_PAR_TRIM_DENSITY];
    double gamma = c->has_gamma ? c->par[FB_PAR_TRIM_GAMMA] : rep[4];
    double man[4] = {c->par[FB_PAR_TRIM_BANK], c->par[FB_PAR_TRIM_LOAD_FACTOR], c->par[FB_PAR_TRIM_SIDESLIP],
                     c->par[FB_PAR_TRIM_TURN_AT_SIDESLIP]};
    if (!c->has_rho) rho = rep[6]; /* a wind-tunnel FMU: its start's density */
    if (U == rep[5] && rho == rep[6] && gamma == rep[4] && !memcmp(man, c->man, sizeof man)) return FBS_OK;
    if (fb_engine_trim_maneuver(c->eng, U, rho, gamma, man[0], man[1], man[2], man[3], rep)) {
        if (c->has_rho)
            fb_log(c, FBS_ERROR, "the trim at trim_airspeed_m_s = %g, trim_density_kg_m3 = %g, "
                   "trim_flight_path_angle_rad = %g, trim_bank_angle_rad = %g, trim_load_factor = %g, "
                   "trim_sideslip_rad = %g, trim_turn_at_sideslip = %g failed: %s", U, rho, gamma, man[0], man[1],
                   man[2], man[3], fb_engine_message(c->eng));
        else
            fb_log(c, FBS_ERROR, "the static equilibrium at tunnel_airspeed_m_s = %g failed: %s", U,
                   fb_engine_message(c->eng));
        return FBS_ERROR;
    }
    memcpy(c->man, man, sizeof man);
    for (int i = 0; i < c->n_in; i++)
        if (!c->in_set[i]) c->in_value[i] = fb_engine_get_input(c->eng, i);
    c->y_valid = 0;
    if (!c->has_rho)
        fb_log(c, FBS_OK, "static equilibrium re-solved at %g m/s (%g Newton iterations)", U, rep[8]);
    else
        fb_log(c, FBS_OK, "trimmed at %g m/s, %g kg/m^3, flight-path angle %g rad: angle of attack %g rad, thrust %g N, "
           "trim control %g rad (%g Newton iterations)", U, rho, rep[4], rep[0], rep[2], rep[3], rep[8]);
    return FBS_OK;
}

int fb_exit_init(fb_instance *c)
{
    if (fb_engine_set_option(c->eng, "internal_step_s", c->par[FB_PAR_INTERNAL_STEP]))
        return engine_fail(c, "parameter internal_step_s");
    if (fb_engine_set_option(c->eng, "initial_altitude_m", c->par[FB_PAR_INITIAL_ALTITUDE]))
        return engine_fail(c, "parameter initial_altitude_m");
    if (ensure_trim(c)) return FBS_ERROR;
    int k;
    if (bad_input(c, &k) >= 0) {
        log_bad_input(c, FBS_ERROR, k, ": the initial inputs must be within them");
        return FBS_ERROR;
    }
    int rc = push_inputs(c);
    if (rc) return rc;
    c->time = c->start_time;
    c->last_h = c->par[FB_PAR_INTERNAL_STEP];
    c->y_valid = 0;
    return FBS_OK;
}

int fb_reset(fb_instance *c)
{
    if (fb_engine_start_reset(c->eng)) return engine_fail(c, "reset");
    if (fb_engine_set_option(c->eng, FB_OPT_AUTO_RESTART_NAME, 1.0)) return engine_fail(c, "reset");
    set_defaults(c);
    if (fb_engine_set_option(c->eng, "internal_step_s", c->par[FB_PAR_INTERNAL_STEP]) ||
        fb_engine_set_option(c->eng, "initial_altitude_m", c->par[FB_PAR_INITIAL_ALTITUDE]))
        return engine_fail(c, "reset");
    c->state = FBM_INSTANTIATED;
    return FBS_OK;
}

/* Validity monitoring (fb_engine.h): the outputs at the end of every step (cached for getReal)
 * update the engine's record; each event (a surface leaving the range of its aerodynamic data,
 * the sideslip passing its limit) is logged once as a warning (category logStatusWarning).  A
 * failure to compute the outputs here is left to the next getReal to report. */
static void log_validity(fb_instance *c)
{
    if (!fb_engine_n_surfaces(c->eng)) return;
    if (!c->y_valid && fb_engine_outputs(c->eng, c->y)) return;
    c->y_valid = 1;
    char msg[FB_MSG_LEN];
    while (fb_engine_validity_message(c->eng, msg, sizeof msg)) fb_log(c, FBS_WARNING, "t = %g s: %s", c->time, msg);
}

int fb_do_step(fb_instance *c, double current, double h)
{
    double hint = c->par[FB_PAR_INTERNAL_STEP];
    if (!isfinite(current) || !isfinite(h) || h < 0) {
        fb_log(c, FBS_ERROR, "doStep(currentCommunicationPoint = %g, communicationStepSize = %g): both must be finite "
               "and the step >= 0", current, h);
        return FBS_ERROR;
    }
    double tol = 1e-6 * hint + 1e-12 * fabs(c->time);
    if (fabs(current - c->time) > tol) {
        fb_log(c, FBS_ERROR, "doStep from t = %.17g s, but the FMU is at t = %.17g s (communication points must "
               "follow each other; roll back with a saved FMU state instead)", current, c->time);
        return FBS_ERROR;
    }
    int k;
    if (bad_input(c, &k) >= 0) {
        log_bad_input(c, FBS_DISCARD, k, "; the step was not taken, the FMU stays at this time");
        return FBS_DISCARD;
    }
    if (h < TINY_STEP * hint) {  /* e.g. a master's round-off step at the end of a run */
        c->time = current + h;
        return FBS_OK;
    }
    int rc = push_inputs(c);
    if (rc) return rc;
    double t_engine = fb_engine_time(c->eng);
    c->last_h = h;
    c->y_valid = 0;
    /* the engine's step: equal internal steps of at most internal_step_s, the history restarted
     * where an input jumps (the rules of flexbeam.simulate, engine.c) */
    rc = fb_engine_step(c->eng, h, 0);
    if (rc) {
        /* the engine stays at its last internal step that converged: the step is computed up
         * to there (fmi2LastSuccessfulTime / fmi3 lastSuccessfulTime) */
        double done = fb_engine_time(c->eng) - t_engine;
        c->time = current + (done > 0 ? done : 0.0);
        fb_log(c, FBS_DISCARD, "doStep from t = %g s over %g s failed at t = %g s (%s); the FMU stays there "
               "(last successful time): restore a saved FMU state to retry", current, h, c->time,
               fb_engine_message(c->eng));
        return FBS_DISCARD;
    }
    c->time = current + h;
    log_validity(c);
    return FBS_OK;
}

/* ------------------------------------------------------------------ values */

static int outputs(fb_instance *c)
{
    if (c->y_valid) return FBS_OK;
    if (c->state == FBM_INIT || c->state == FBM_INSTANTIATED) {
        int k;
        if (ensure_trim(c)) return FBS_ERROR;
        if (bad_input(c, &k) < 0 && push_inputs(c)) return FBS_ERROR;
    }
    if (fb_engine_outputs(c->eng, c->y)) return engine_fail(c, "computing the outputs");
    c->y_valid = 1;
    return FBS_OK;
}

static const fb_var *var_of(fb_instance *c, uint32_t vr, const char *fn)
{
    if (vr >= 1 && vr <= (uint32_t)c->nvar) return &c->vars[vr - 1];
    fb_log(c, FBS_ERROR, "%s: no variable has value reference %u", fn, (unsigned)vr);
    return NULL;
}

int fb_get_real(fb_instance *c, const uint32_t *vr, size_t n, double *value)
{
    if (n > 0 && (!vr || !value)) {
        fb_log(c, FBS_ERROR, "getReal: NULL arrays");
        return FBS_ERROR;
    }
    for (size_t j = 0; j < n; j++) {
        if (vr[j] == 0 && c->fmi_version == 3) {
            value[j] = c->time;
            continue;
        }
        const fb_var *v = var_of(c, vr[j], "getReal");
        if (!v) return FBS_ERROR;
        switch (v->kind) {
        case FB_VAR_PARAMETER: value[j] = c->par[v->index]; break;
        case FB_VAR_INPUT: value[j] = c->in_value[v->index]; break;
        case FB_VAR_CONSTANT: value[j] = v->start; break;
        case FB_VAR_TRIM: {
            double rep[FB_ENGINE_TRIM_REPORT];
            if ((c->state & (FBM_INSTANTIATED | FBM_INIT)) && ensure_trim(c)) return FBS_ERROR;
            if (fb_engine_trim_report(c->eng, rep)) return engine_fail(c, "getReal");
            value[j] = rep[v->index];
            break;
        }
        default:
            if (outputs(c)) return FBS_ERROR;
            value[j] = c->y[v->index];
        }
    }
    return FBS_OK;
}

static int set_parameter(fb_instance *c, const fb_var *v, double x)
{
    if (!(c->state & (FBM_INSTANTIATED | FBM_INIT))) {
        fb_log(c, FBS_ERROR, "parameter '%s' is fixed: it can be set only before exitInitializationMode", v->name);
        return FBS_ERROR;
    }
    if (!isfinite(x) || x < v->min || x > v->max) {
        fb_log(c, FBS_ERROR, "parameter '%s' = %g is outside [%g, %g]", v->name, x, v->min, v->max);
        return FBS_ERROR;
    }
    if (v->index >= FB_PAR_TRIM_AIRSPEED && !fb_engine_can_trim(c->eng) && fabs(x - v->start) > 1e-12 * fabs(v->start)) {
        fb_log(c, FBS_ERROR, "parameter '%s' = %g: this FMU starts from the operating point computed at build time "
               "(the static aeroelastic equilibrium of a clamped wing, %s = %g); re-solving it at another tunnel "
               "flow at initialisation is not implemented in the compiled FMU: change the [flight] table of "
               "the aircraft file and rebuild it (flexbeam fmu build)", v->name, x, v->name, v->start);
        return FBS_ERROR;
    }
    if ((v->index == FB_PAR_TRIM_AIRSPEED || v->index == FB_PAR_TRIM_DENSITY) && !(x > 0)) {
        fb_log(c, FBS_ERROR, "parameter '%s' = %g must be > 0", v->name, x);
        return FBS_ERROR;
    }
    if (v->index == FB_PAR_INTERNAL_STEP && !(x > 0)) {
        fb_log(c, FBS_ERROR, "parameter internal_step_s = %g must be > 0", x);
        return FBS_ERROR;
    }
    c->par[v->index] = x;
    return FBS_OK;
}

int fb_set_real(fb_instance *c, const uint32_t *vr, size_t n, const double *value)
{
    if (n > 0 && (!vr || !value)) {
        fb_log(c, FBS_ERROR, "setReal: NULL arrays");
        return FBS_ERROR;
    }
    for (size_t j = 0; j < n; j++) {
        if (vr[j] == 0 && c->fmi_version == 3) {
            fb_log(c, FBS_ERROR, "setFloat64: time (value reference 0) is independent and cannot be set");
            return FBS_ERROR;
        }
        const fb_var *v = var_of(c, vr[j], "setReal");
        if (!v) return FBS_ERROR;
        if (v->kind == FB_VAR_PARAMETER) {
            int rc = set_parameter(c, v, value[j]);
            if (rc) return rc;
        } else if (v->kind == FB_VAR_INPUT) {
            c->in_value[v->index] = value[j];  /* checked against its limits by the step using it */
            /* a trim at initialisation keeps a value the importer chose; its declared start
             * (what some hosts set every input to) is the build-time trim's and follows the trim */
            c->in_set[v->index] = value[j] != v->start;
            c->y_valid = 0;
        } else {
            fb_log(c, FBS_ERROR, "variable '%s' is an output: it cannot be set", v->name);
            return FBS_ERROR;
        }
    }
    return FBS_OK;
}

/* ------------------------------------------------------------------ FMU state */

static int is_state(const void *p)
{
    uint64_t w;
    if (!p) return 0;
    memcpy(&w, p, sizeof w);
    return w == LIVE_STATE;
}

void fb_state_free(fb_fmu_state *s)
{
    if (!s) return;
    s->live = 0;
    free(s->in_value);
    free(s->engine);
    free(s);
}

int fb_state_release(fb_instance *c, void **ps, const char *fn)
{
    if (!ps) return FBS_OK;
    /* (only where a pointer is 8 bytes: elsewhere reading 8 bytes at ps would overrun it) */
    if (sizeof(void *) >= sizeof(uint64_t) && is_state(ps)) {
        /* the state itself where the address of the variable holding it belongs (fmusim
         * 0.0.39 does this): freeing *ps would free the state's first word.  Free the state,
         * say so, and return OK: what the importer asked for is done (fmusim stops at any
         * status but OK), only its variable cannot be set to NULL */
        fb_log(c, FBS_WARNING, "%s: given the FMU state itself instead of the address of the variable holding "
               "it; the state is freed, but that variable cannot be set to NULL", fn);
        fb_state_free((fb_fmu_state *)ps);
        return FBS_OK;
    }
    if (*ps && !is_state(*ps)) {
        fb_log(c, FBS_ERROR, "%s: *FMUState is not a live FMU state (freed already?); nothing freed", fn);
        return FBS_ERROR;
    }
    fb_state_free((fb_fmu_state *)*ps);
    *ps = NULL;
    return FBS_OK;
}

static fb_fmu_state *state_new(const fb_instance *c)
{
    fb_fmu_state *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    s->live = LIVE_STATE;
    s->n_in = c->n_in;
    s->engine_size = c->state_size;
    s->in_value = calloc((size_t)c->n_in + 1, sizeof(double));
    s->engine = malloc(c->state_size + 1);
    if (!s->in_value || !s->engine) {
        fb_state_free(s);
        return NULL;
    }
    return s;
}

int fb_state_get(fb_instance *c, fb_fmu_state **ps)
{
    if (!ps) {
        fb_log(c, FBS_ERROR, "getFMUState: NULL state pointer");
        return FBS_ERROR;
    }
    fb_fmu_state *s = *ps;
    if (s && (!is_state(s) || s->n_in != c->n_in || s->engine_size != c->state_size)) {
        fb_log(c, FBS_ERROR, "getFMUState: the state given is not a live state of this FMU (freed, or another FMU's)");
        return FBS_ERROR;
    }
    if (!s && !(s = state_new(c))) {
        fb_log(c, FBS_ERROR, "getFMUState: out of memory");
        return FBS_ERROR;
    }
    /* an in-memory copy without the checksum (a master saves one every step to roll back) */
    s->sealed = 0;
    if (fb_engine_copy_state(c->eng, s->engine, c->state_size)) {
        if (!*ps) fb_state_free(s);
        return engine_fail(c, "getFMUState");
    }
    s->time = c->time;
    s->start_time = c->start_time;
    s->fmi_state = c->state == FBM_STEP_FAILED ? FBM_STEP : c->state;
    s->last_h = c->last_h;
    memcpy(s->par, c->par, sizeof s->par);
    memcpy(s->in_value, c->in_value, sizeof(double) * (size_t)c->n_in);
    *ps = s;
    return FBS_OK;
}

int fb_state_set(fb_instance *c, const fb_fmu_state *s)
{
    if (!is_state(s) || s->n_in != c->n_in || s->engine_size != c->state_size) {
        fb_log(c, FBS_ERROR, "setFMUState: no state, a freed one, or a state of another FMU");
        return FBS_ERROR;
    }
    if ((s->sealed ? fb_engine_set_state(c->eng, s->engine, c->state_size)
                   : fb_engine_restore_copy(c->eng, s->engine, c->state_size)))
        return engine_fail(c, "setFMUState");
    c->time = s->time;
    c->start_time = s->start_time;
    c->last_h = s->last_h;
    memcpy(c->par, s->par, sizeof c->par);
    memcpy(c->in_value, s->in_value, sizeof(double) * (size_t)c->n_in);
    c->y_valid = 0;
    /* the parameters that configure the engine, as exitInitializationMode applies them */
    if (fb_engine_set_option(c->eng, "internal_step_s", c->par[FB_PAR_INTERNAL_STEP]) ||
        fb_engine_set_option(c->eng, "initial_altitude_m", c->par[FB_PAR_INITIAL_ALTITUDE]))
        return engine_fail(c, "setFMUState");
    /* the mode is part of the state: a state saved in step mode makes a fresh instance (or one
     * after reset, a discarded step or an error) continue from it, as fmusim's
     * --initial-fmu-state-file does (instantiate, deserialise, set, doStep) */
    if (s->fmi_state & (FBM_INSTANTIATED | FBM_INIT | FBM_STEP | FBM_TERMINATED)) c->state = s->fmi_state;
    else if (c->state == FBM_STEP_FAILED) c->state = FBM_STEP;  /* (a state got in error mode) */
    return FBS_OK;
}

/* image: magic[8], u32 version, u32 n_in, u64 engine size, u64 total size, doubles (time,
 * start time, fmi state, last h, parameters, in_value), engine state (its input history with
 * it), u64 FNV-1a of all before */
#define HEADER_BYTES 32u
#define N_SCALARS (4 + FB_N_PARAMS)

size_t fb_state_image_size(const fb_instance *c)
{
    return HEADER_BYTES + 8u * (N_SCALARS + (size_t)c->n_in) + c->state_size + 8u;
}

static void put64(unsigned char *p, uint64_t v) { for (int i = 0; i < 8; i++) p[i] = (unsigned char)(v >> (8 * i)); }
static uint64_t get64(const unsigned char *p) { uint64_t v = 0; for (int i = 0; i < 8; i++) v |= (uint64_t)p[i] << (8 * i); return v; }
static void put32(unsigned char *p, uint32_t v) { for (int i = 0; i < 4; i++) p[i] = (unsigned char)(v >> (8 * i)); }
static uint32_t get32(const unsigned char *p) { uint32_t v = 0; for (int i = 0; i < 4; i++) v |= (uint32_t)p[i] << (8 * i); return v; }
static void putd(unsigned char **p, double x) { uint64_t b; memcpy(&b, &x, 8); put64(*p, b); *p += 8; }
static double getd(const unsigned char **p) { uint64_t b = get64(*p); double x; memcpy(&x, &b, 8); *p += 8; return x; }

int fb_state_serialize(fb_instance *c, const fb_fmu_state *s, unsigned char *buf, size_t len)
{
    size_t need = fb_state_image_size(c);
    if (!is_state(s) || !buf || len < need || s->n_in != c->n_in || s->engine_size != c->state_size) {
        fb_log(c, FBS_ERROR, "serializeFMUState: no state, a state of another FMU, or a buffer under %zu bytes", need);
        return FBS_ERROR;
    }
    memcpy(buf, STATE_MAGIC, 8);
    put32(buf + 8, STATE_VERSION);
    put32(buf + 12, (uint32_t)c->n_in);
    put64(buf + 16, (uint64_t)c->state_size);
    put64(buf + 24, (uint64_t)need);
    unsigned char *p = buf + HEADER_BYTES;
    double scal[N_SCALARS] = {s->time, s->start_time, (double)s->fmi_state, s->last_h};
    for (int k = 0; k < FB_N_PARAMS; k++) scal[4 + k] = s->par[k];
    for (int k = 0; k < N_SCALARS; k++) putd(&p, scal[k]);
    for (int i = 0; i < s->n_in; i++) putd(&p, s->in_value[i]);
    memcpy(p, s->engine, s->engine_size);
    if (!s->sealed) fb_engine_seal_state(p, s->engine_size);
    p += s->engine_size;
    put64(p, fb_fnv1a(buf, (size_t)(p - buf)));
    return FBS_OK;
}

int fb_state_deserialize(fb_instance *c, const unsigned char *buf, size_t len, fb_fmu_state **ps)
{
    size_t need = fb_state_image_size(c);
    const char *why = NULL;
    if (!buf || !ps) why = "NULL arguments";
    else if (len < HEADER_BYTES || memcmp(buf, STATE_MAGIC, 8) != 0) why = "not a flexbeam FMU state";
    else if (get32(buf + 8) != STATE_VERSION) why = "a state format version this binary does not read";
    else if (get32(buf + 12) != (uint32_t)c->n_in || get64(buf + 16) != (uint64_t)c->state_size)
        why = "a state of another FMU (other sizes)";
    else if (len != need || get64(buf + 24) != (uint64_t)need) why = "truncated or padded bytes (wrong size)";
    else if (get64(buf + need - 8) != fb_fnv1a(buf, need - 8)) why = "corrupted bytes (checksum mismatch)";
    if (why) {
        fb_log(c, FBS_ERROR, "deserializeFMUState: %s (%zu bytes given, %zu expected)", why, len, need);
        return FBS_ERROR;
    }
    const unsigned char *p = buf + HEADER_BYTES;
    double scal[N_SCALARS];
    for (int k = 0; k < N_SCALARS; k++) scal[k] = getd(&p);
    int st = (int)scal[2];
    if (!isfinite(scal[0]) || !isfinite(scal[1]) || !(scal[3] > 0) || (st != FBM_INSTANTIATED && st != FBM_INIT && st != FBM_STEP &&
                                                     st != FBM_TERMINATED)) {
        fb_log(c, FBS_ERROR, "deserializeFMUState: the state's time or mode is invalid");
        return FBS_ERROR;
    }
    fb_fmu_state *s = *ps;
    if (s && (!is_state(s) || s->n_in != c->n_in || s->engine_size != c->state_size)) s = NULL;
    int fresh = s == NULL;
    if (fresh && !(s = state_new(c))) {
        fb_log(c, FBS_ERROR, "deserializeFMUState: out of memory");
        return FBS_ERROR;
    }
    s->time = scal[0];
    s->start_time = scal[1];
    s->fmi_state = st;
    s->last_h = scal[3];
    for (int k = 0; k < FB_N_PARAMS; k++) s->par[k] = scal[4 + k];
    for (int i = 0; i < c->n_in; i++) s->in_value[i] = getd(&p);
    memcpy(s->engine, p, c->state_size);
    s->sealed = 1;
    *ps = s;
    return FBS_OK;
}

/* ------------------------------------------------------------------ directional derivative */

int fb_directional(fb_instance *c, const uint32_t *unknown, size_t nu, const uint32_t *known, size_t nk,
                   const double *seed, double *sens)
{
    if ((nu && (!unknown || !sens)) || (nk && (!known || !seed))) {
        fb_log(c, FBS_ERROR, "getDirectionalDerivative: NULL arrays");
        return FBS_ERROR;
    }
    double smax = 0.0, umax = 1.0;
    for (size_t j = 0; j < nk; j++) {
        const fb_var *v = var_of(c, known[j], "getDirectionalDerivative");
        if (!v) return FBS_ERROR;
        if (v->kind != FB_VAR_INPUT) {
            fb_log(c, FBS_ERROR, "getDirectionalDerivative: '%s' is not an input (derivatives are with respect to "
                   "inputs)", v->name);
            return FBS_ERROR;
        }
        if (!isfinite(seed[j])) {
            fb_log(c, FBS_ERROR, "getDirectionalDerivative: the seed is not finite");
            return FBS_ERROR;
        }
        smax = fmax(smax, fabs(seed[j]));
        umax = fmax(umax, fabs(c->in_value[v->index]));
    }
    for (size_t j = 0; j < nu; j++) {
        const fb_var *v = var_of(c, unknown[j], "getDirectionalDerivative");
        if (!v) return FBS_ERROR;
        if (v->kind != FB_VAR_OUTPUT && v->kind != FB_VAR_CONSTANT && v->kind != FB_VAR_TRIM) {
            fb_log(c, FBS_ERROR, "getDirectionalDerivative: '%s' is not an output", v->name);
            return FBS_ERROR;
        }
        sens[j] = 0.0;
    }
    if (smax == 0.0 || nu == 0) return FBS_OK;
    /* The sensitivity of the outputs after the next communication step (as long as the last
     * one, or internal_step_s before any) to the inputs held over it: a central difference of
     * that step from the current state, which is restored afterwards. */
    int k;
    if (bad_input(c, &k) >= 0) {
        log_bad_input(c, FBS_ERROR, k, ": no derivative at inputs the step refuses");
        return FBS_ERROR;
    }
    double eps = 1e-5 * umax / smax;  /* above the Newton tolerance's noise */
    if (fb_engine_get_state(c->eng, c->dd_state, c->state_size)) return engine_fail(c, "getDirectionalDerivative");
    double *saved = c->y_pert + c->n_out;  /* the importer's inputs, kept aside */
    memcpy(saved, c->in_value, sizeof(double) * (size_t)c->n_in);
    int rc = FBS_OK;
    fb_engine_validity_pause(c->eng, 1);  /* the perturbed steps are undone: not part of the run */
    for (int sgn = -1; sgn <= 1 && rc == FBS_OK; sgn += 2) {
        memcpy(c->in_value, saved, sizeof(double) * (size_t)c->n_in);
        for (size_t j = 0; j < nk; j++) c->in_value[c->vars[known[j] - 1].index] += sgn * eps * seed[j];
        /* (the engine restarts where these inputs jump, as the step with them would) */
        if (push_inputs(c) || fb_engine_step(c->eng, c->last_h, 0) || fb_engine_outputs(c->eng, c->y_pert)) {
            rc = engine_fail(c, "getDirectionalDerivative: the perturbed step failed");
        } else {
            for (size_t j = 0; j < nu; j++) {
                const fb_var *v = &c->vars[unknown[j] - 1];
                if (v->kind == FB_VAR_OUTPUT) sens[j] += sgn * c->y_pert[v->index] / (2.0 * eps);
            }
        }
        if (fb_engine_set_state(c->eng, c->dd_state, c->state_size)) rc = engine_fail(c, "getDirectionalDerivative");
    }
    fb_engine_validity_pause(c->eng, 0);
    memcpy(c->in_value, saved, sizeof(double) * (size_t)c->n_in);
    c->y_valid = 0;
    return rc;
}
