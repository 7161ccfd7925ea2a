/* The engine's top-level API: one aircraft, one march, its named inputs and outputs.
 *
 * Used by the Python binding (flexbeam.simulate / Stepper with engine="native") and by the FMI
 * 2.0 / 3.0 wrappers.  It composes the model (model.c, aero.c), the stepper (march.c, lu.c,
 * kinematics.c), the outputs (outputs.c) and the gust field (gust.c), all configured by one
 * model data image written by Python (flexbeam.engine).  Every instance owns its memory, all
 * of it allocated by fb_engine_create; no call after creation allocates.  Errors: a nonzero
 * FB_ERR_* code (fb_dae.h) and a message, readable with fb_engine_message(); never an abort.
 *
 * Named inputs and outputs are the FMU's signals (flexbeam.signals): SI units, NED axes.
 * Inputs that are not set keep their start values (the trim stored in the data).
 */
#ifndef FB_ENGINE_H
#define FB_ENGINE_H

#include <stddef.h>

typedef struct fb_engine fb_engine;

/* Create from a model data image (the bytes are copied).  NULL on failure, with the reason in
 * msg (FB_MSG_LEN bytes, may be NULL). */
fb_engine *fb_engine_create(const unsigned char *data, size_t len, char *msg);
void fb_engine_free(fb_engine *e);
const char *fb_engine_message(const fb_engine *e);

/* Named signals (the order of the model data's tables). */
int fb_engine_n_inputs(const fb_engine *e);
int fb_engine_n_outputs(const fb_engine *e);
const char *fb_engine_input_name(const fb_engine *e, int i);
const char *fb_engine_output_name(const fb_engine *e, int i);
/* Index of a signal by name, or -1. */
int fb_engine_input_index(const fb_engine *e, const char *name);
int fb_engine_output_index(const fb_engine *e, const char *name);

/* Options by name (FB_OPT_*_NAME); FB_OPT_* is the option's index in the model data's
 * "engine.options" array (its defaults).  Constants for other languages are written one per line
 * as "#define FB_<NAME> <number or \"string\">" (flexbeam.engine.binding parses them). */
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
/* Not in the data: restart the history where the internal input vector jumps (0 or 1). */
#define FB_OPT_AUTO_RESTART_NAME "auto_restart"
/* Versions of the "engine.*" and "trim.*" array sets of the model data. */
#define FB_DATA_ENGINE_FORMAT 1
#define FB_DATA_TRIM_FORMAT 2
int fb_engine_set_option(fb_engine *e, const char *name, double value);

/* Back to the start state stored in the data (the trim), time 0, start inputs, no gust. */
int fb_engine_reset(fb_engine *e);

/* Named input i to a value (physical units), effective from the next step.  Non-finite values
 * give FB_ERR_INPUT. */
int fb_engine_set_input(fb_engine *e, int i, double value);
double fb_engine_get_input(const fb_engine *e, int i);

/* A travelling 1-cos gust (flexbeam.simulate.DiscreteGust): peak amplitude m/s along the unit
 * inertial direction dir[3], gradient length m, its front at the reference node at start_s. */
int fb_engine_set_gust(fb_engine *e, double amplitude_m_s, double length_m, double start_s, const double *dir);
void fb_engine_clear_gust(fb_engine *e);

/* Advance by dt (> 0) in internal steps of at most internal_step_s; restart = 1 after an input
 * jump (implicit-Euler restart of the history). */
int fb_engine_step(fb_engine *e, double dt, int restart);
double fb_engine_time(const fb_engine *e);

/* All outputs at the current time, in table order, into y[n_outputs]. */
int fb_engine_outputs(fb_engine *e, double *y);

/* The raw march state (for tests and the Python binding): sizes and views. */
int fb_engine_n_unknowns(const fb_engine *e);
const double *fb_engine_x(const fb_engine *e);

/* Serialised state: a versioned, checksummed byte image of everything a step depends on (time,
 * unknowns, rates, history, inputs, gust, position, quaternion).  Restoring it continues
 * bit-identically.  Garbage or truncated bytes give FB_ERR_STATE, never a crash. */
size_t fb_engine_state_size(const fb_engine *e);
int fb_engine_get_state(const fb_engine *e, unsigned char *buf, size_t len);
int fb_engine_set_state(fb_engine *e, const unsigned char *buf, size_t len);
/* The same image without its checksum, for a copy kept in memory (a host's rollback state
 * saved at every communication step: the checksum of the ~40 kB image cost more than the copy):
 * fb_engine_restore_copy restores it (every check but the checksum's), fb_engine_seal_state
 * writes its checksum, making it a serialised state for fb_engine_set_state. */
int fb_engine_copy_state(const fb_engine *e, unsigned char *buf, size_t len);
int fb_engine_restore_copy(fb_engine *e, const unsigned char *buf, size_t len);
void fb_engine_seal_state(unsigned char *buf, size_t len);

/* ---- Additions (engine-core), after the original API ----
 *
 * Semantics of the functions above, precisely:
 * - Inputs: input i is named fb_engine_input_name(i); the internal input vector u (the layout
 *   of flexbeam.System.input_names()) is the start u with u[slot_i] = sign_i * value_i for every
 *   named input, then, with a gust on, the per-station gust winds.  The table holds the FMU's
 *   inputs (flexbeam.signals.input_signals: <control>_rad, thrust_<engine>_N, density_kg_m3,
 *   wind_north_m_s, wind_east_m_s, wind_down_m_s), then gravity_factor and six per applied load
 *   (load_<name>_Fx_N, _Fy_N, _Fz_N, _Mx_Nm, _My_Nm, _Mz_Nm).  After a reset (or a restored
 *   state saved then), until the first step or fb_engine_outputs call, setting inputs or the gust
 *   also changes the inputs in force at that time (what the outputs then see and what the next
 *   step's input jump is measured from); afterwards they take effect from the next step.
 * - fb_engine_step(dt, restart): ceil(dt / internal_step_s) equal internal steps (dt exactly
 *   reached); each composes u as above (gust winds at the stations' positions at the start of
 *   that internal step) and takes one step of flexbeam.integrate.Stepper.step (march.h: BDF2 or
 *   trapezoid, modified Newton on the banded LU of a E + dR/dx, halving a failing step up to
 *   max_halvings times).  restart = 1 restarts the history (implicit Euler) at the first internal
 *   step; with the option "auto_restart" = 1 the engine also restarts where the internal input
 *   vector jumps (the rule of flexbeam.simulate: |du| > 10 |du_prev| + 1e-12 (1 + |u|)).
 *   Errors: FB_ERR_INPUT (dt <= 0 or not finite), FB_ERR_NEWTON (failed after all halvings:
 *   the state is that of the last internal step that succeeded), FB_ERR_NONFINITE.
 * - Options: "method", "tol", "max_iter" and "max_halvings" are the stepper's; changing one
 *   rebuilds the stepper (an allocation, keeping the march state and caches), so set them
 *   before stepping.  "internal_step_s", "initial_altitude_m" and "auto_restart" (0 or 1,
 *   default 0) are the engine's.
 * - fb_engine_set_gust(A, L, start_s, dir): a DiscreteGust whose front is where the reference
 *   node gets at start_s moving at its current inertial velocity along x (a gust met at
 *   start_s); fb_engine_set_gust_field gives the front directly.  Direction: inertial file frame
 *   (x forward, y left, z up at the start), normalised.
 * - Outputs (fb_engine_output_name): flexbeam.outputs.OutputEvaluator's, NED and SI
 *   (north_m .. load_factor, per member tip_dz_<m>_m, root_M1/2/3_<m>_Nm, then node_quat_w/x/y/z,
 *   then with aerodynamics max_alpha_<surface>_rad: see the validity monitoring below);
 *   altitude_m adds the option initial_altitude_m.
 * - State: fb_engine_state_size bytes; fb_engine_set_state refuses (FB_ERR_STATE, engine
 *   unchanged) a wrong size, magic, version, checksum, or a state of another model (the model
 *   data's hash is in it).  The options and the Newton matrix's evaluation point are part of the
 *   state (the factor is rebuilt there), so a restored engine continues bit-identically.
 */

/* A DiscreteGust (flexbeam.simulate.DiscreteGust): front at inertial x = front_m. */
int fb_engine_set_gust_field(fb_engine *e, double amplitude_m_s, double length_m, double front_m, const double *dir);

/* The rates of the unknowns at the current time (n_unknowns). */
const double *fb_engine_xdot(const fb_engine *e);

/* Work counters since the reset: steps, Newton iterations, factorisations, Jacobians, rejected
 * (halved) steps, into counts[5]. */
void fb_engine_stats(const fb_engine *e, long *counts);

/* n_steps steps of dt (restart 0) with the inputs held; after every save_every-th step and the
 * last, the outputs into y (rows of n_outputs, may be NULL) and the unknowns into x (rows of
 * n_unknowns, may be NULL).  Stops at the first error, returning its code. */
int fb_engine_run(fb_engine *e, double dt, int n_steps, int save_every, double *y, double *x);

/* For a stepper driven from outside (flexbeam.engine.native.NativeStepper): one step of dt with
 * the internal input vector u[nu] given directly (no named inputs, gust or sub-steps); the march
 * state set and read as flexbeam.integrate.MarchState (x_prev NULL: no history).  Setting the
 * state keeps the Newton factor (as Stepper keeps its factor across states). */
int fb_engine_step_u(fb_engine *e, const double *u, double dt, int restart);
int fb_engine_set_march_state(fb_engine *e, double t, const double *x, const double *xdot, const double *x_prev,
                              double dt_prev, const double *u, const double *position, const double *quaternion);
/* t_dtprev[2] = (t, dt_prev), then x, xdot, x_prev (n), u (nu), position (3), quaternion (4),
 * any may be NULL; returns 1 if there is a history (x_prev valid), else 0. */
int fb_engine_march_state(const fb_engine *e, double *t_dtprev, double *x, double *xdot, double *x_prev, double *u,
                          double *position, double *quaternion);

/* ---- Validity monitoring (flexbeam.aero.validity; additions) ----
 * With aerodynamics the model data name the lifting surfaces (then the rigid surfaces) and
 * their ranges of angle of attack: an airfoil table's range, or without a table the attached
 * range |alpha| <= alpha_stall_rad; and the sideslip limit (SIDESLIP_LIMIT_RAD).  Every
 * fb_engine_outputs call evaluates the strips' angles of attack at the current state (its
 * outputs max_alpha_<surface>_rad, the signed angle of largest magnitude) and updates the run's
 * record, which fb_engine_reset clears (it is not part of the saved state).
 * fb_engine_validity: report[2 n_surfaces + 2] = per surface (max |alpha| rad, first time a
 * strip was outside its range or NAN), then (max |beta| rad, first time beyond the limit or NAN).
 * fb_engine_validity_message: 1 and a sentence in buf for an event not yet reported (the first
 * surface to leave its range; the sideslip passing its limit), each once per run; else 0. */
int fb_engine_n_surfaces(const fb_engine *e);
const char *fb_engine_surface_name(const fb_engine *e, int i);
int fb_engine_validity(const fb_engine *e, double *report);
int fb_engine_validity_message(fb_engine *e, char *buf, size_t len);
/* paused = 1: outputs evaluated from now on leave the record alone (steps taken to be undone,
 * e.g. the FMU's directional derivatives); 0: they update it again. */
void fb_engine_validity_pause(fb_engine *e, int paused);
/* ---- Re-trim at another flight condition (trim.c, trim.h) ----
 * Model data with the "trim.*" arrays (flexbeam.engine.trim_data: a free aircraft and its
 * build-time trim) can be trimmed again at another airspeed (m/s), density (kg/m^3) and
 * flight-path angle (rad, climb positive; ignored in a glide: no engines, the angle is solved
 * for), from the build-time trim, as flexbeam.trim.trim(..., initial=) does.  On success the
 * trim is the new start: unknowns, attitude, input vector (density, thrust per engine, trim
 * control) and the named inputs' start values; then the engine is reset (time 0, no history,
 * start inputs, no gust).  report (FB_TRIM_REPORT_LEN = 20 doubles, may be NULL): angle of
 * attack rad, pitch rad, total thrust N, trim control rad, flight-path angle rad, airspeed,
 * density, scaled residual, Newton iterations, continuation steps, then the maneuver's (trim.h).  Errors: FB_ERR_STATE (no
 * trim data), FB_ERR_INPUT (a condition out of range), FB_ERR_NEWTON (no convergence, the
 * control beyond its limits or |alpha| > 25 deg), the engine unchanged, the reason in the
 * message.  Model data of a clamped wing in a wind tunnel ("trim.*" of
 * flexbeam.engine.trim_data.static_arrays) re-solve the static aeroelastic equilibrium instead:
 * airspeed_m_s is the tunnel speed (the start's tunnel flow scaled to it), the angle ignored,
 * the attitude kept, the report's trim entries 0.  fb_engine_start_reset goes back to the
 * build-time start (and resets). */
#define FB_ENGINE_TRIM_REPORT 20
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
int fb_engine_can_trim(const fb_engine *e);
int fb_engine_trim(fb_engine *e, double airspeed_m_s, double density_kg_m3, double flight_path_angle_rad,
                   double *report);
/* fb_engine_trim in a maneuver (trim.h, fb_trim_solve_maneuver): bank angle rad, load factor,
 * sideslip rad, turn_at_sideslip 0 or 1.  The report's entries 10-19: bank, Euler roll,
 * sideslip, load factor, turn rate, p, q, r, roll and yaw axes. */
int fb_engine_trim_maneuver(fb_engine *e, double airspeed_m_s, double density_kg_m3, double flight_path_angle_rad,
                            double bank_angle_rad, double load_factor, double sideslip_rad, double turn_at_sideslip,
                            double *report);
/* The report of the trim the start is (the build-time one until fb_engine_trim succeeds). */
int fb_engine_trim_report(const fb_engine *e, double *report);
int fb_engine_start_reset(fb_engine *e);

#endif
