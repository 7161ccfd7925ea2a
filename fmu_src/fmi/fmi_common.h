/* What the FMI 2.0 and FMI 3.0 co-simulation wrappers share: the instance, the state machine,
 * resource-URI decoding, logging, the variable table and the FMU state image.
 *
 * One model, two thin front ends (fmi2Functions.c, fmi3Functions.c), as the FMI Reference FMUs
 * are laid out.  The model is the compiled engine (../engine/fb_engine.h) configured by the
 * model data file resources/flexbeam_model.fbd, which also holds this wrapper's own "fmu.*"
 * arrays (written by fmu_src/build.py):
 *
 *   fmu.format      int32     FB_FMU_FORMAT
 *   fmu.guid        int32     the GUID / instantiation token, bytes, NUL-terminated
 *   fmu.var_names   int32     variable names, bytes, each NUL-terminated (table order)
 *   fmu.var_kind    int32 nv  FB_VAR_PARAMETER / INPUT / OUTPUT / CONSTANT / TRIM
 *   fmu.var_index   int32 nv  parameter id (FB_PAR_*), engine input or output index, or for
 *                             FB_VAR_TRIM the entry of the engine's trim report (fb_engine_trim)
 *   fmu.var_min     f64 nv    allowed range of a parameter or input (-inf/inf: none)
 *   fmu.var_max     f64 nv
 *   fmu.var_start   f64 nv    start value (a constant's value)
 *
 * Value references: 0 is time (FMI 3.0 only), variable k of the table is k + 1.
 * C99, libc and libm only; every call returns a status and logs the reason of any failure.
 */
#ifndef FB_FMI_COMMON_H
#define FB_FMI_COMMON_H

#include <stddef.h>
#include <stdint.h>

#include "../engine/fb_engine.h"

#define FB_FMU_FORMAT 1
#define FB_FMU_DATA_FILE "flexbeam_model.fbd"

/* status values: those of fmi2Status and fmi3Status (OK .. Fatal) */
enum { FBS_OK = 0, FBS_WARNING = 1, FBS_DISCARD = 2, FBS_ERROR = 3, FBS_FATAL = 4 };

/* states of the FMI 2.0 / 3.0 co-simulation state machines, as bits (a function lists the
 * states it may be called in) */
enum {
    FBM_INSTANTIATED = 1 << 0,
    FBM_INIT = 1 << 1,          /* initialization mode */
    FBM_STEP = 1 << 2,          /* fmi2 stepComplete / fmi3 Step Mode */
    FBM_STEP_FAILED = 1 << 3,   /* fmi2 stepFailed (a doStep returned Discard) */
    FBM_TERMINATED = 1 << 4,
    FBM_ERROR = 1 << 5,
    FBM_FATAL = 1 << 6
};
#define FBM_LIVE (FBM_INSTANTIATED | FBM_INIT | FBM_STEP | FBM_STEP_FAILED | FBM_TERMINATED | FBM_ERROR)

/* FB_VAR_TRIM: a calculated parameter, a value of the trim the run starts from (the trim at the
 * trim_* parameters, computed at initialisation) */
enum { FB_VAR_PARAMETER = 0, FB_VAR_INPUT = 1, FB_VAR_OUTPUT = 2, FB_VAR_CONSTANT = 3, FB_VAR_TRIM = 4 };

/* parameters the wrapper knows */
enum {
    FB_PAR_INTERNAL_STEP = 0,   /* internal_step_s -> engine option */
    FB_PAR_INITIAL_ALTITUDE,    /* initial_altitude_m -> engine option */
    FB_PAR_TRIM_AIRSPEED,       /* trim_airspeed_m_s: trimmed at initialisation (fb_engine_trim) */
    FB_PAR_TRIM_DENSITY,        /* trim_density_kg_m3 */
    FB_PAR_TRIM_GAMMA,          /* trim_flight_path_angle_rad (not a parameter of a glider's FMU) */
    FB_PAR_TRIM_BANK,           /* trim_bank_angle_rad: a turn (fb_engine_trim_maneuver) */
    FB_PAR_TRIM_LOAD_FACTOR,    /* trim_load_factor: at zero bank, a pull-up or push-over */
    FB_PAR_TRIM_SIDESLIP,       /* trim_sideslip_rad: at zero bank, straight sideslip */
    FB_PAR_TRIM_TURN_AT_SIDESLIP, /* trim_turn_at_sideslip: 0 a coordinated turn, 1 a turn at trim_sideslip_rad */
    FB_N_PARAMS
};

typedef void (*fb_log_fn)(void *env, const char *instance, int status, const char *category,
                          const char *message);

typedef struct fb_var {
    const char *name;
    int kind, index;
    double min, max, start;
} fb_var;

typedef struct fb_instance {
    int fmi_version;             /* 2 or 3 */
    char *name;
    void *env;
    fb_log_fn logger;
    int logging_on;
    int state;                   /* one FBM_* bit */
    fb_engine *eng;
    char *names_buf;             /* the variable names */
    int nvar;
    fb_var *vars;
    int n_in, n_out;             /* the engine's */
    double *in_value;            /* per engine input: the value set by the importer */
    int *in_set;                 /* per engine input: set by the importer (to another value than its
                                  * declared start) since instantiation/reset */
    int has_gamma;               /* trim_flight_path_angle_rad is a parameter (not a glider's) */
    int has_rho;                 /* trim_density_kg_m3 is a parameter (not a wind-tunnel FMU's) */
    double man[4];               /* the maneuver of the trim the engine starts from: bank, load factor,
                                  * sideslip, turn at sideslip (wings level, 0 1 0 0, at build time) */
    double *y, *y_pert;          /* outputs at the current time; scratch */
    int y_valid;
    double par[FB_N_PARAMS];
    double time, start_time;
    size_t state_size;
    double last_h;               /* the last communication step (internal_step_s before any) */
    unsigned char *dd_state;     /* scratch of the directional derivative */
    void *front;                 /* the front end's data (freed with the instance) */
} fb_instance;

/* Create an instance from the resources folder (a plain path, decoded); NULL on failure (the
 * reason logged through logger).  token: the GUID / instantiation token to check. */
fb_instance *fb_instantiate(int fmi_version, const char *instance_name, const char *resource_dir, const char *token,
                            void *env, fb_log_fn logger, int logging_on);
void fb_free_instance(fb_instance *c);

/* Log: errors and warnings always, the rest only with logging on. */
void fb_log(fb_instance *c, int status, const char *fmt, ...)
#if defined(__MINGW32__)
    __attribute__((format(gnu_printf, 3, 4))) /* MinGW's C99 printf (%zu); "printf" means msvcrt's */
#elif defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* 1 if the call `fn` may be made in the instance's state; else logs and returns 0 (a NULL
 * instance also gives 0). */
int fb_allowed(fb_instance *c, const char *fn, int states);
/* status >= Error puts the instance in the error state; returns status */
int fb_status(fb_instance *c, int status);

/* Resource URI (file:/, file:///, file://localhost/, percent-encoded) to a path into out
 * (size outlen); 0 on success. */
int fb_uri_to_path(const char *uri, char *out, size_t outlen);

/* Life cycle (each checks nothing about the state: the front ends do) */
int fb_setup(fb_instance *c, double start_time);
int fb_enter_init(fb_instance *c);
int fb_exit_init(fb_instance *c);
int fb_reset(fb_instance *c);
/* one communication step from `current` of `h`: OK, Discard (inputs refused: nothing done;
 * or the engine failed: the FMU stays at its last converged internal step, c->time) or Error */
int fb_do_step(fb_instance *c, double current, double h);

/* Reals by value reference (time at 0); OK or Error with a message */
int fb_get_real(fb_instance *c, const uint32_t *vr, size_t n, double *value);
int fb_set_real(fb_instance *c, const uint32_t *vr, size_t n, const double *value);

/* FMU state: an opaque copy; images are versioned, sized and checksummed */
typedef struct fb_fmu_state fb_fmu_state;
int fb_state_get(fb_instance *c, fb_fmu_state **s);   /* *s NULL: new, else overwrite */
int fb_state_set(fb_instance *c, const fb_fmu_state *s);
void fb_state_free(fb_fmu_state *s);
/* free *ps and set it NULL (the front ends' freeFMUState); ps may also be, wrongly, the state
 * itself: freed with a logged warning (status OK), never a crash; *ps not a live state: error */
int fb_state_release(fb_instance *c, void **ps, const char *fn);
size_t fb_state_image_size(const fb_instance *c);
int fb_state_serialize(fb_instance *c, const fb_fmu_state *s, unsigned char *buf, size_t len);
int fb_state_deserialize(fb_instance *c, const unsigned char *buf, size_t len, fb_fmu_state **s);

/* Directional derivative of outputs `unknown` by inputs `known` held over the next
 * communication step (as long as the last one): central differences of that step, from and
 * back to the current state. */
int fb_directional(fb_instance *c, const uint32_t *unknown, size_t nu, const uint32_t *known, size_t nk,
                   const double *seed, double *sensitivity);

#endif
