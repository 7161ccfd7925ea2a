/* What the FMI 2.0 and FMI 3.0 co-simulation wrappers share: the instance, the state machine,
 * resource locations, logging, the variable table and the FMU states.
 *
 * One model, two thin front ends (fmi2Functions.c, fmi3Functions.c), as the FMI Reference FMUs
 * are laid out.  The model is the compiled engine (../include/fb_engine.h) configured by the
 * model data file resources/flexbeam_model.fbd, which also holds this wrapper's own "fmu.*"
 * arrays (written by the FMU builder; their layout, the variable kinds FB_VAR_*, the parameter
 * ids FB_PAR_* and the FMU state image are in ../include/fb_engine.h, "the FMU wrapper").
 *
 * Value references: 0 is time (FMI 3.0 only), variable k of the table is k + 1.
 * C99, libc and libm only; every call returns a status and logs the reason of any failure.
 */
#ifndef FB_FMI_COMMON_H
#define FB_FMI_COMMON_H

#include <stddef.h>
#include <stdint.h>

#include "../engine/fb_base.h" /* first: the contract, the namespace, portability */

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

typedef void (*fb_log_fn)(void *env, const char *instance, int status, const char *category,
                          const char *message);

typedef struct fb_var {
    const char *name;
    int kind, index;
    double min, max, start;
} fb_var;

typedef struct fb_fmu_state fb_fmu_state;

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
    double *y;                   /* outputs at the current time */
    int y_valid;
    double par[FB_N_PARAMS];
    double time, start_time;
    size_t state_size;
    fb_fmu_state *states;        /* the live FMU states of this instance (a list): the registry
                                  * every state pointer an importer passes is looked up in, by
                                  * address only (never read before it is found) */
    void *front;                 /* the front end's data (freed with the instance) */
} fb_instance;

/* Create an instance from the resources folder (a path); NULL on failure (the reason logged
 * through logger).  token: the GUID / instantiation token to check. */
fb_instance *fb_instantiate(int fmi_version, const char *instance_name, const char *resource_dir, const char *token,
                            void *env, fb_log_fn logger, int logging_on);
/* Free the instance and every FMU state it still holds. */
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

/* The resources folder as a path into out (size outlen); 0 on success, 1 if refused.
 * FMI 2.0 (fmi_version 2): a file URI (file:/path, file:///path, file://localhost/path),
 * percent-decoded (a %00, which would cut the path, is refused; another host or scheme too).
 * FMI 3.0: a native path, taken as it is (no decoding: "a%20b" and "50%off" are folder names);
 * only an argument starting with "file:" (some importers pass FMI 2.0's URI) is read as a URI. */
FB_NODISCARD int fb_resource_path(int fmi_version, const char *location, char *out, size_t outlen);

/* Life cycle (each checks nothing about the state: the front ends do) */
FB_NODISCARD int fb_setup(fb_instance *c, double start_time);
FB_NODISCARD int fb_enter_init(fb_instance *c);
FB_NODISCARD int fb_exit_init(fb_instance *c);
FB_NODISCARD int fb_reset(fb_instance *c);
/* One communication step from `current` of `h`: OK; Discard (inputs refused, or a step of more
 * than FB_MAX_INTERNAL_STEPS internal steps: nothing done; or the engine failed: the FMU stays
 * at its last converged internal step, c->time); or Error (non-finite or negative arguments, a
 * communication point that is not the FMU's time). */
FB_NODISCARD int fb_do_step(fb_instance *c, double current, double h);

/* Reals by value reference (time at 0); OK or Error with a message */
FB_NODISCARD int fb_get_real(fb_instance *c, const uint32_t *vr, size_t n, double *value);
FB_NODISCARD int fb_set_real(fb_instance *c, const uint32_t *vr, size_t n, const double *value);

/* FMU states: opaque copies owned by the instance (freed with it at the latest); the image
 * format is in ../include/fb_engine.h.  A state pointer passed in is used only if it is one of
 * this instance's live states (else Error, never a read of it). */
FB_NODISCARD int fb_state_get(fb_instance *c, fb_fmu_state **s);   /* *s NULL: new, else overwrite */
FB_NODISCARD int fb_state_set(fb_instance *c, const fb_fmu_state *s);
/* free *ps and set it NULL (the front ends' freeFMUState); ps may also be, wrongly, the state
 * itself: freed with a logged warning (status OK), never a crash; *ps not a live state: Error */
FB_NODISCARD int fb_state_release(fb_instance *c, void **ps, const char *fn);
size_t fb_state_image_size(const fb_instance *c);
FB_NODISCARD int fb_state_serialize(fb_instance *c, const fb_fmu_state *s, unsigned char *buf, size_t len);
FB_NODISCARD int fb_state_deserialize(fb_instance *c, const unsigned char *buf, size_t len, fb_fmu_state **s);

#endif
