/* fb_engine.h: the public contract of the flexbeam engine, written whole.
 *
 * The compiled engine is one aircraft, one time march, its named inputs and outputs, built from
 * a model data image that Python writes (flexbeam.engine).  It is the model behind the Python
 * binding (flexbeam.simulate / Stepper with engine="native", flexbeam.engine.native) and the
 * FMI 2.0 / 3.0 co-simulation wrappers (../fmi).  This header holds everything a caller relies
 * on: the status codes, the option names and their ranges, the limits, the formats of the model
 * data image and of the saved states, the layout of the reports, the FMU wrapper's variable
 * kinds and parameter ids, and every function with its semantics.
 *
 * Conventions
 *   - C99, libc and libm only.  SI units, NED axes for the named signals (flexbeam.signals).
 *   - Memory: every object is created by one call, `int fb_<thing>_create(..., fb_<thing> **out,
 *     char *msg)` (FB_OK and *out set, or an FB_ERR_* code, *out NULL and the reason in msg), and
 *     released by `fb_<thing>_free` (NULL allowed).  All of an engine's memory is allocated by
 *     fb_engine_create: no call after creation allocates (options included).
 *   - Errors: every int function returns FB_OK (0) or an FB_ERR_* code and leaves a message,
 *     readable with fb_engine_message(); never an abort.  Callers must look at every code
 *     (FB_NODISCARD makes GCC and clang warn when one is dropped).
 *   - Conversions: a double becomes an integer only through a range check first (fb_base.h,
 *     fb_d2i); tests/c checks this with clang's AST and -fsanitize=float-cast-overflow.
 *
 * Constants for other languages: every constant below is one line
 *     #define FB_<NAME> <value>   (a comment may follow)
 * where <value> is a decimal integer (optionally with a u/U/l/L suffix), a floating-point
 * literal or a double-quoted string; nothing else in this file has that shape at the start of a
 * line.  Python reads them with the regular expression
 *     ^#define\s+(FB_[A-Z0-9_]+)\s+("[^"]*"|[-+0-9.eE]+)[uUlL]*\s*(?:/\*.*)?$
 * Groups: FB_OK and FB_ERR_* (status codes), FB_OPT_* (option index in the model data's
 * "engine.options" array) with FB_OPT_*_NAME (its name for fb_engine_set_option), FB_METHOD_*,
 * FB_*_MIN / FB_*_MAX (ranges), FB_DATA_* / FB_DTYPE_* (model data image), FB_STATE_* (engine
 * state image), FB_TRIM_* (trim report entries), FB_STAT_* (work counters), FB_VAR_* and
 * FB_PAR_* (the FMU wrapper's variable table), FB_FMU_* (the FMU wrapper's formats).
 */
#ifndef FB_ENGINE_H
#define FB_ENGINE_H

#include <stddef.h>

#include "fb_namespace.h"

#if defined(__GNUC__) || defined(__clang__)
#define FB_NODISCARD __attribute__((warn_unused_result))
#else
#define FB_NODISCARD
#endif

/* ================================================================== status codes */

#define FB_OK 0
#define FB_ERR_INPUT 1      /* bad argument, non-finite or out-of-range input, a step too long */
#define FB_ERR_DATA 2       /* model data unreadable, wrong version, inconsistent sizes */
#define FB_ERR_MEMORY 3     /* allocation failed (at creation only) */
#define FB_ERR_SINGULAR 4   /* the Newton matrix could not be factorised */
#define FB_ERR_NEWTON 5     /* Newton failed after all step halvings */
#define FB_ERR_NONFINITE 6  /* a residual or state became NaN or infinite */
#define FB_ERR_STATE 7      /* call in the wrong state, or an unreadable / forged saved state */

/* Bytes of every message buffer (fb_engine_create's msg, fb_engine_message). */
#define FB_MSG_LEN 512

/* ================================================================== options
 * fb_engine_set_option(e, FB_OPT_*_NAME, value); FB_OPT_* is the option's index in the model
 * data's "engine.options" array (its defaults).  Options are part of the saved state. */

#define FB_OPT_INTERNAL_STEP 0
#define FB_OPT_INTERNAL_STEP_NAME "internal_step_s"       /* largest internal step, s */
#define FB_OPT_METHOD 1
#define FB_OPT_METHOD_NAME "method"                       /* FB_METHOD_BDF2 or FB_METHOD_TRAPEZOID */
#define FB_OPT_TOL 2
#define FB_OPT_TOL_NAME "tol"                             /* Newton tolerance on max |dx_i| / x_scale_i */
#define FB_OPT_MAX_ITER 3
#define FB_OPT_MAX_ITER_NAME "max_iter"                   /* Newton iterations per attempt */
#define FB_OPT_MAX_HALVINGS 4
#define FB_OPT_MAX_HALVINGS_NAME "max_halvings"           /* step halvings before FB_ERR_NEWTON */
#define FB_OPT_INITIAL_ALTITUDE 5
#define FB_OPT_INITIAL_ALTITUDE_NAME "initial_altitude_m" /* offsets the altitude_m output, m */
#define FB_N_OPTIONS 6                                    /* entries of "engine.options" */
/* Not in the data: restart the history where the internal input vector jumps (0 or 1, default
 * 0; the rule of flexbeam.simulate, see fb_engine_step). */
#define FB_OPT_AUTO_RESTART_NAME "auto_restart"

#define FB_METHOD_BDF2 0
#define FB_METHOD_TRAPEZOID 1

/* Ranges (inclusive) of the options; a value outside, or not finite, is FB_ERR_INPUT. */
#define FB_INTERNAL_STEP_MIN 1e-9   /* s */
#define FB_INTERNAL_STEP_MAX 1.0    /* s */
#define FB_TOL_MAX 1.0              /* tol in (0, FB_TOL_MAX] */
#define FB_MAX_ITER_MIN 1
#define FB_MAX_ITER_MAX 1000
#define FB_MAX_HALVINGS_MIN 0
#define FB_MAX_HALVINGS_MAX 40

/* ================================================================== limits */

/* Internal steps one call may take (fb_engine_step; the FMU's doStep): a longer step is refused
 * with FB_ERR_INPUT (the FMU: Discard, nothing computed) before anything is computed.  At the
 * flying wing's ~0.07 ms per internal step, 100 000 of them take ~7 s. */
#define FB_MAX_INTERNAL_STEPS 100000
/* |time| (s) and |position| (m) a state may hold, and the tolerance on |q| - 1 of its
 * quaternion: a restored or set state outside them is refused (FB_ERR_STATE / FB_ERR_INPUT). */
#define FB_TIME_MAX 1e10
#define FB_POSITION_MAX 1e10
#define FB_QUATERNION_TOL 1e-6
/* Trim at initialisation (fb_engine_trim): the smallest airspeed (m/s) and density (kg/m^3)
 * accepted (and declared as the FMU parameters' min); the largest |flight-path angle| is pi/2
 * (exclusive). */
#define FB_TRIM_AIRSPEED_MIN 0.1
#define FB_TRIM_DENSITY_MIN 1e-6

/* ================================================================== model data image
 * Written by flexbeam.engine.datafile, read by fb_data_parse (all little-endian):
 *   8 bytes  magic FB_DATA_MAGIC plus a NUL
 *   uint32   format version FB_DATA_VERSION
 *   uint32   number of arrays
 *   per array: uint16 name length L (1 .. FB_DATA_NAME_LEN - 1), L bytes of name (no NUL),
 *     uint8 dtype (FB_DTYPE_F64, FB_DTYPE_I32), uint8 ndim (0 .. FB_DATA_MAX_NDIM),
 *     int64 shape[ndim] (each >= 0, their product without overflow), zero padding to a multiple
 *     of 8 bytes from the image start, then the data (C order)
 *   uint64   FNV-1a 64 (offset basis FB_FNV_OFFSET, prime FB_FNV_PRIME) of every byte before it
 * Scalars are arrays of ndim 0.  Names are dotted paths ("mesh.T", "aero.strip_b").  The arrays
 * an engine reads are listed in flexbeam.engine.data ("engine.format" = FB_DATA_ENGINE_FORMAT,
 * "trim.format" = FB_DATA_TRIM_FORMAT). */

#define FB_DATA_MAGIC "FBMODEL"
#define FB_DATA_VERSION 2          /* 2: the FNV-1a offset basis corrected (1 had a digit dropped) */
#define FB_DTYPE_F64 0
#define FB_DTYPE_I32 1
#define FB_DATA_NAME_LEN 64
#define FB_DATA_MAX_NDIM 4
#define FB_DATA_ENGINE_FORMAT 1
#define FB_DATA_TRIM_FORMAT 2
#define FB_FNV_OFFSET 14695981039346656037u
#define FB_FNV_PRIME 1099511628211u

/* ================================================================== engine state image
 * fb_engine_get_state (little-endian):
 *   8 bytes magic FB_STATE_MAGIC plus a NUL, uint32 version FB_STATE_VERSION, uint32 n (unknowns),
 *   uint32 nu (inputs), uint32 n_in (named inputs), uint64 FNV-1a of the model data image,
 *   doubles: fresh, gust on, auto_restart, options[FB_N_OPTIONS], gust (amplitude, length,
 *   front, direction[3]), named inputs (n_in), last input change (nu), work counters (5,
 *   informative), the stepper's image (march.h: t, dt_prev, has_prev, x, xdot, x_prev, u,
 *   position, quaternion, then what its caches were computed from),
 *   uint64 FNV-1a of every byte before it.
 * Every field is range-checked on restore (finite values, options in their ranges, flags 0 or
 * 1, |t| <= FB_TIME_MAX, dt_prev >= 0, |position| <= FB_POSITION_MAX, unit quaternion). */

#define FB_STATE_MAGIC "FBSTATE"
#define FB_STATE_VERSION 4         /* 4: FNV basis corrected, fields range-checked */

/* ================================================================== reports */

/* fb_engine_trim / fb_engine_trim_report: report[FB_TRIM_REPORT_LEN] doubles */
#define FB_TRIM_REPORT_LEN 20
#define FB_TRIM_ALPHA 0            /* angle of attack, rad */
#define FB_TRIM_PITCH 1            /* pitch angle, rad */
#define FB_TRIM_THRUST 2           /* total thrust, N */
#define FB_TRIM_CONTROL 3          /* trim control deflection, rad */
#define FB_TRIM_GAMMA 4            /* flight-path angle, rad (climb positive) */
#define FB_TRIM_AIRSPEED 5         /* m/s */
#define FB_TRIM_DENSITY 6          /* kg/m^3 */
#define FB_TRIM_RESIDUAL 7         /* scaled residual norm */
#define FB_TRIM_ITERATIONS 8       /* Newton iterations */
#define FB_TRIM_STEPS 9            /* accepted continuation steps (1: the restart converged) */
#define FB_TRIM_BANK 10            /* wind-axis bank angle, rad (given, or solved in straight sideslip) */
#define FB_TRIM_ROLL 11            /* Euler roll angle, rad */
#define FB_TRIM_SIDESLIP 12        /* rad, wind from the right positive (given or solved) */
#define FB_TRIM_LOAD_FACTOR 13     /* specific force normal to the flight path in the plane of symmetry over g */
#define FB_TRIM_TURN_RATE 14       /* heading rate of the flight path, rad/s */
#define FB_TRIM_P 15               /* body rates (FRD), rad/s */
#define FB_TRIM_Q 16
#define FB_TRIM_R 17
#define FB_TRIM_ROLL_AXIS 18       /* the roll trim axis's value, rad */
#define FB_TRIM_YAW_AXIS 19        /* the yaw trim axis's value, rad (N m for differential thrust) */

/* fb_engine_stats: counts[FB_STAT_LEN] since the reset */
#define FB_STAT_LEN 5
#define FB_STAT_STEPS 0            /* accepted internal steps */
#define FB_STAT_ITERATIONS 1       /* Newton iterations */
#define FB_STAT_FACTORIZATIONS 2
#define FB_STAT_JACOBIANS 3
#define FB_STAT_REJECTED 4         /* failed attempts (each followed by a halving or an error) */

/* ================================================================== the FMU wrapper (../fmi)
 * Its "fmu.*" arrays in the model data image (written by the FMU builder):
 *   fmu.format      int32     FB_FMU_FORMAT
 *   fmu.guid        int32     the GUID / instantiation token, bytes, NUL-terminated
 *   fmu.var_names   int32     variable names, bytes, each NUL-terminated (table order)
 *   fmu.var_kind    int32 nv  FB_VAR_*
 *   fmu.var_index   int32 nv  FB_PAR_* of a parameter, the engine input or output index, or
 *                             for FB_VAR_TRIM the FB_TRIM_* entry of the trim report
 *   fmu.var_min     f64 nv    allowed range of a parameter or input (-inf/inf: none)
 *   fmu.var_max     f64 nv
 *   fmu.var_start   f64 nv    start value (a constant's value)
 * Value references: 0 is time (FMI 3.0 only), variable k of the table is k + 1. */

#define FB_FMU_FORMAT 1
#define FB_FMU_DATA_FILE "flexbeam_model.fbd"   /* in the FMU's resources folder */
#define FB_VAR_PARAMETER 0                       /* fixed parameter */
#define FB_VAR_INPUT 1
#define FB_VAR_OUTPUT 2
#define FB_VAR_CONSTANT 3
#define FB_VAR_TRIM 4                            /* calculated parameter: a value of the trim at initialisation */
#define FB_PAR_INTERNAL_STEP 0                   /* internal_step_s -> option internal_step_s */
#define FB_PAR_INITIAL_ALTITUDE 1                /* initial_altitude_m -> option initial_altitude_m */
#define FB_PAR_TRIM_AIRSPEED 2                   /* trim_airspeed_m_s (a wind-tunnel FMU: tunnel_airspeed_m_s) */
#define FB_PAR_TRIM_DENSITY 3                    /* trim_density_kg_m3 */
#define FB_PAR_TRIM_GAMMA 4                      /* trim_flight_path_angle_rad (not a glider's parameter) */
#define FB_PAR_TRIM_BANK 5                       /* trim_bank_angle_rad: a turn (fb_engine_trim_maneuver) */
#define FB_PAR_TRIM_LOAD_FACTOR 6                /* trim_load_factor: at zero bank, a pull-up or push-over */
#define FB_PAR_TRIM_SIDESLIP 7                   /* trim_sideslip_rad: at zero bank, straight sideslip */
#define FB_PAR_TRIM_TURN_AT_SIDESLIP 8           /* trim_turn_at_sideslip: 0 coordinated, 1 at trim_sideslip_rad */
#define FB_N_PARAMS 9
/* The FMU state image (serializeFMUstate; fmi_common.c, little-endian):
 *   8 bytes magic FB_FMU_STATE_MAGIC plus a NUL, uint32 version FB_FMU_STATE_VERSION, uint32 n_in,
 *   uint64 engine state bytes, uint64 total bytes, doubles: time, start time, mode (one FBM_*
 *   bit of fmi_common.h), parameters[FB_N_PARAMS], input values (n_in); the engine state image
 *   (which carries the input history of the engine's restart rule); uint64 FNV-1a of every
 *   byte before it.  Deserialising checks every field: the mode one of instantiated /
 *   initialisation / step / terminated / error, times finite within FB_TIME_MAX, the
 *   parameters in their declared ranges, the engine state by fb_engine_check_state (the input
 *   values may be anything setReal accepted: they are checked by the step that uses them). */
#define FB_FMU_STATE_MAGIC "FBFMUST"
#define FB_FMU_STATE_VERSION 3 /* 3: the restart rule's input history is the engine's */

/* ================================================================== the engine */

typedef struct fb_engine fb_engine;

/* Create from a model data image (the bytes are copied).  FB_OK with *out set, or an error code
 * with *out NULL and the reason in msg (FB_MSG_LEN bytes, may be NULL). */
FB_NODISCARD int fb_engine_create(const unsigned char *data, size_t len, fb_engine **out, char *msg);
void fb_engine_free(fb_engine *e);
/* The message of the last error ("" after a success; "no engine" for NULL). */
const char *fb_engine_message(const fb_engine *e);

/* ------------------------------------------------------------------ named signals
 * Inputs: the FMU's (flexbeam.signals.input_signals: <control>_rad, thrust_<engine>_N,
 * density_kg_m3, wind_north_m_s, wind_east_m_s, wind_down_m_s), then gravity_factor and six per
 * applied load (load_<name>_Fx_N, _Fy_N, _Fz_N, _Mx_Nm, _My_Nm, _Mz_Nm).  The internal input
 * vector u (flexbeam.System.input_names()) is the start u with u[slot_i] = sign_i * value_i
 * for every named input, then, with a gust on, the per-station gust winds.
 * Outputs: flexbeam.outputs.OutputEvaluator's, NED and SI (north_m .. load_factor, per member
 * tip_dz_<m>_m, root_M1/2/3_<m>_Nm, then node_quat_w/x/y/z, then with aerodynamics
 * max_alpha_<surface>_rad); altitude_m adds the option initial_altitude_m. */
int fb_engine_n_inputs(const fb_engine *e);
int fb_engine_n_outputs(const fb_engine *e);
const char *fb_engine_input_name(const fb_engine *e, int i);    /* NULL out of range */
const char *fb_engine_output_name(const fb_engine *e, int i);
int fb_engine_input_index(const fb_engine *e, const char *name);  /* -1 if absent */
int fb_engine_output_index(const fb_engine *e, const char *name);

/* An option by name (FB_OPT_*_NAME, FB_OPT_AUTO_RESTART_NAME), within its range (above).  No
 * allocation: the stepper takes the new method, tolerance and limits at its next step. */
FB_NODISCARD int fb_engine_set_option(fb_engine *e, const char *name, double value);

/* Back to the start state stored in the data (the trim), time 0, start inputs, no gust; the
 * validity record cleared. */
FB_NODISCARD int fb_engine_reset(fb_engine *e);

/* Named input i to a value (physical units), effective from the next step; FB_ERR_INPUT for an
 * index out of range or a non-finite value (the input keeps its value).  After a reset (or a
 * restored state saved then), until the first step or fb_engine_outputs call, setting inputs or
 * the gust also changes the inputs in force at that time (what the outputs then see and what
 * the next step's input jump is measured from). */
FB_NODISCARD int fb_engine_set_input(fb_engine *e, int i, double value);
double fb_engine_get_input(const fb_engine *e, int i);            /* NAN out of range */

/* A travelling 1-cos gust (flexbeam.simulate.DiscreteGust): peak amplitude m/s along the unit
 * inertial direction dir[3] (file frame: x forward, y left, z up at the start; normalised),
 * gradient length m, its front where the reference node gets at start_s moving at its current
 * inertial velocity along x.  fb_engine_set_gust_field gives the front (inertial x, m) directly. */
FB_NODISCARD int fb_engine_set_gust(fb_engine *e, double amplitude_m_s, double length_m, double start_s,
                                    const double *dir);
FB_NODISCARD int fb_engine_set_gust_field(fb_engine *e, double amplitude_m_s, double length_m, double front_m,
                                          const double *dir);
FB_NODISCARD int fb_engine_clear_gust(fb_engine *e);

/* ------------------------------------------------------------------ stepping
 * fb_engine_step(dt, restart): dt finite, > 0 and at most FB_MAX_INTERNAL_STEPS internal steps
 * long, else FB_ERR_INPUT before anything is computed.  It takes m = ceil(dt / internal_step_s)
 * equal internal steps (dt exactly reached); each composes u as above (gust winds at the
 * stations' positions at the start of that internal step) and takes one step of
 * flexbeam.integrate.Stepper.step (BDF2 or trapezoid, modified Newton on the banded LU of
 * a E + dR/dx, halving a failing step up to max_halvings times).  restart = 1 restarts the
 * history (implicit Euler) at the first internal step; with the option auto_restart = 1 the
 * engine also restarts where the internal input vector jumps (flexbeam.simulate's rule:
 * |du| > 10 |du_prev| + 1e-12 (1 + |u|)).  Errors: FB_ERR_INPUT, FB_ERR_NEWTON (failed after all
 * halvings: the state is that of the last internal step that succeeded), FB_ERR_NONFINITE. */
FB_NODISCARD int fb_engine_step(fb_engine *e, double dt, int restart);
double fb_engine_time(const fb_engine *e);

/* All outputs at the current time, in table order, into y[n_outputs]; updates the validity
 * record (below).  FB_ERR_NONFINITE if an output is not finite. */
FB_NODISCARD int fb_engine_outputs(fb_engine *e, double *y);

/* n_steps steps of dt (restart 0) with the inputs held; after every save_every-th step and the
 * last, the outputs into y (rows of n_outputs, may be NULL) and the unknowns into x (rows of
 * n_unknowns, may be NULL).  Stops at the first error, returning its code. */
FB_NODISCARD int fb_engine_run(fb_engine *e, double dt, int n_steps, int save_every, double *y, double *x);

/* Work counters since the reset into counts[FB_STAT_LEN]. */
void fb_engine_stats(const fb_engine *e, long *counts);

/* ------------------------------------------------------------------ the raw march state */
int fb_engine_n_unknowns(const fb_engine *e);
const double *fb_engine_x(const fb_engine *e);      /* unknowns (n_unknowns), a view */
const double *fb_engine_xdot(const fb_engine *e);   /* their rates at the current time */

/* For a stepper driven from outside (flexbeam.engine.native.NativeStepper): one step of dt with
 * the internal input vector u[nu] given directly (no named inputs, gust or sub-steps); the
 * march state set and read as flexbeam.integrate.MarchState (x_prev NULL: no history).  Setting
 * the state keeps the Newton factor (as Stepper keeps its factor across states); values out of
 * the ranges above (non-finite, dt_prev < 0, |t| > FB_TIME_MAX, |position| > FB_POSITION_MAX, a
 * quaternion off unit length by more than FB_QUATERNION_TOL) are FB_ERR_INPUT. */
FB_NODISCARD int fb_engine_step_u(fb_engine *e, const double *u, double dt, int restart);
FB_NODISCARD int fb_engine_set_march_state(fb_engine *e, double t, const double *x, const double *xdot,
                                           const double *x_prev, double dt_prev, const double *u,
                                           const double *position, const double *quaternion);
/* t_dtprev[2] = (t, dt_prev), then x, xdot, x_prev (n), u (nu), position (3), quaternion (4),
 * any may be NULL; returns 1 if there is a history (x_prev valid), else 0. */
int fb_engine_march_state(const fb_engine *e, double *t_dtprev, double *x, double *xdot, double *x_prev, double *u,
                          double *position, double *quaternion);

/* ------------------------------------------------------------------ saved states
 * fb_engine_state_size bytes (format above).  fb_engine_set_state refuses (FB_ERR_STATE, the
 * engine unchanged) a wrong size, magic, version, checksum, a state of another model (the model
 * data's hash is in it) or a field out of range.  The options and the Newton matrix's
 * evaluation point are part of the state (the factor is rebuilt there), so a restored engine
 * continues bit for bit.  fb_engine_copy_state writes the image without its checksum, for a
 * copy kept in memory (a host's rollback state saved every communication step: the checksum of
 * a ~40 kB image costs more than the copy); fb_engine_restore_copy restores it (every check but
 * the checksum's); fb_engine_seal_state writes its checksum, making it a state for
 * fb_engine_set_state. */
size_t fb_engine_state_size(const fb_engine *e);
FB_NODISCARD int fb_engine_get_state(const fb_engine *e, unsigned char *buf, size_t len);
FB_NODISCARD int fb_engine_set_state(fb_engine *e, const unsigned char *buf, size_t len);
FB_NODISCARD int fb_engine_copy_state(const fb_engine *e, unsigned char *buf, size_t len);
FB_NODISCARD int fb_engine_restore_copy(fb_engine *e, const unsigned char *buf, size_t len);
void fb_engine_seal_state(unsigned char *buf, size_t len);
/* Every check of fb_engine_set_state, nothing restored: FB_OK or FB_ERR_STATE with the reason in
 * the message (the FMU checks a deserialised state before it holds it). */
FB_NODISCARD int fb_engine_check_state(fb_engine *e, const unsigned char *buf, size_t len);

/* ------------------------------------------------------------------ validity monitoring
 * With aerodynamics the model data name the lifting surfaces (then the rigid surfaces) and
 * their ranges of angle of attack: an airfoil table's range, or without a table the attached
 * range |alpha| <= alpha_stall_rad; and the sideslip limit.  Every fb_engine_outputs call
 * evaluates the strips' angles of attack at the current state (the outputs
 * max_alpha_<surface>_rad, the signed angle of largest magnitude) and updates the run's record,
 * which fb_engine_reset clears (it is not part of the saved state).
 * fb_engine_validity: report[2 n_surfaces + 2] = per surface (max |alpha| rad, first time a
 * strip was outside its range or NAN), then (max |beta| rad, first time beyond the limit or NAN).
 * fb_engine_validity_message: 1 and a sentence in buf for an event not yet reported (the first
 * surface to leave its range; the sideslip passing its limit), each once per run; else 0.
 * fb_engine_validity_pause(e, 1): outputs evaluated from now on leave the record alone (steps
 * to be undone); 0: they update it again. */
int fb_engine_n_surfaces(const fb_engine *e);
const char *fb_engine_surface_name(const fb_engine *e, int i);
FB_NODISCARD int fb_engine_validity(const fb_engine *e, double *report);
int fb_engine_validity_message(fb_engine *e, char *buf, size_t len);
void fb_engine_validity_pause(fb_engine *e, int paused);

/* ------------------------------------------------------------------ trim at another condition
 * Model data with the "trim.*" arrays (flexbeam.engine.trim_data: a free aircraft and its
 * build-time trim) can be trimmed again at another airspeed (m/s, >= FB_TRIM_AIRSPEED_MIN),
 * density (kg/m^3, >= FB_TRIM_DENSITY_MIN) and flight-path angle (rad, climb positive, |gamma| <
 * pi/2; ignored in a glide: no engines, the angle is solved for), from the build-time trim, as
 * flexbeam.trim.trim(..., initial=) does.  On success the trim is the new start: unknowns,
 * attitude, input vector (density, thrust per engine, trim control) and the named inputs' start
 * values; then the engine is reset.  report (FB_TRIM_REPORT_LEN doubles, may be NULL).  Errors:
 * FB_ERR_STATE (no trim data), FB_ERR_INPUT (a condition out of range), FB_ERR_NEWTON (no
 * convergence, the control beyond its limits or |alpha| > 25 deg), the engine unchanged, the
 * reason in the message.  Model data of a clamped wing in a wind tunnel ("trim.*" of
 * flexbeam.engine.trim_data.static_arrays) re-solve the static aeroelastic equilibrium instead:
 * airspeed_m_s is the tunnel speed (the start's tunnel flow scaled to it), the angle ignored,
 * the attitude kept, the report's trim entries 0.  fb_engine_trim_report: the report of the
 * trim the start is (the build-time one until fb_engine_trim succeeds).  fb_engine_start_reset
 * goes back to the build-time start (and resets). */
int fb_engine_can_trim(const fb_engine *e);
FB_NODISCARD int fb_engine_trim(fb_engine *e, double airspeed_m_s, double density_kg_m3, double flight_path_angle_rad,
                                double *report);
/* fb_engine_trim in a maneuver (trim.h, fb_trim_solve_maneuver): bank angle rad, load factor,
 * sideslip rad, turn_at_sideslip 0 or 1.  The report's entries 10-19: bank, Euler roll,
 * sideslip, load factor, turn rate, p, q, r, roll and yaw axes. */
FB_NODISCARD int fb_engine_trim_maneuver(fb_engine *e, double airspeed_m_s, double density_kg_m3,
                                         double flight_path_angle_rad, double bank_angle_rad, double load_factor,
                                         double sideslip_rad, double turn_at_sideslip, double *report);
FB_NODISCARD int fb_engine_trim_report(const fb_engine *e, double *report);
FB_NODISCARD int fb_engine_start_reset(fb_engine *e);

#endif
