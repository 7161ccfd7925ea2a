/* Trim of a free aircraft at a flight condition, compiled: flexbeam.analysis.trim.trim's problem
 * (flexbeam/analysis/trim.py, _TrimProblem) solved by Newton's method from a converged
 * wings-level trim, in wings-level flight or a maneuver (flexbeam/analysis/maneuver.py: a turn,
 * the instant of a pull-up or push-over, straight sideslip).
 *
 * Unknowns z = [x (n), lambda (6), border]: the border is the angle of attack, the thrust (or
 * the flight-path angle gamma in a glide: no engines) and the pitch axis, and in a lateral
 * maneuver three more: the sideslip (a coordinated turn), the turn rate (a turn at a given
 * sideslip), the wind-axis bank (straight sideslip; with the sideslip when only one lateral
 * axis exists: a turn held by its rate), the roll and yaw axes.  Residual: f(x, u) with the six
 * multipliers added on the reference node's equations, its direction equations replaced by
 * D_ref - target, then V_ref and Omega_ref minus their targets (node frame: the velocity of
 * (alpha, beta), the turn's or the pull-up's rates, the attitude R_nb = Ry(gamma) Rx(mu)
 * Rz(-beta) Ry(alpha)) and the longitudinal multipliers (forward, vertical force, pitching
 * moment) = 0, the lateral ones too in a lateral maneuver.  The Newton matrix is bordered: the
 * sparse part M0 (x and lambda against f, V and Omega rows: the aircraft held at its reference
 * node) is factorised by the banded LU of lu.c, the border's columns (finite differences of f
 * for the inputs, of the closed-form targets for the angles) and rows are eliminated through a
 * Schur complement of at most 6 x 6 (block elimination of a bordered matrix,
 * docs/references.md [G00]), so each step is Newton's step on the full Jacobian, as
 * flexbeam.analysis.newton.newton takes it (same scaling, tolerance, divergence and iteration
 * limits).
 *
 * From the start trim (the model data's "trim.*" arrays, flexbeam.engine.trim_data) the solve
 * first restarts at the new condition with the velocities scaled by U_new / U_start (as
 * flexbeam.trim.trim does from `initial`); if that fails it marches the condition from the
 * start's to the new one (continuation: the step halved on failure, doubled on success, as
 * flexbeam.newton.continuation, down to the smallest step of the data).  A converged trim
 * whose control is beyond its limits or whose |angle of attack| exceeds the data's limit (25
 * deg) is refused, as flexbeam.trim.trim refuses it.
 *
 * All memory is allocated by fb_trim_create; fb_trim_solve allocates nothing.
 * C99, libc and libm only.
 */
#ifndef FB_TRIM_H
#define FB_TRIM_H

#include "fb_data.h"
#include "model.h"

/* Version of the "trim.*" array set this engine reads. */
#include "fb_engine.h"
#define FB_TRIM_FORMAT FB_DATA_TRIM_FORMAT

/* Report of a trim (fb_trim_solve, fb_trim_start_report), doubles:
 *   0 angle of attack rad, 1 pitch angle rad (Euler), 2 total thrust N, 3 pitch axis rad (the
 *   trim control's deflection for a single control), 4 flight-path angle rad, 5 airspeed m/s,
 *   6 density kg/m^3, 7 scaled residual norm, 8 Newton iterations, 9 accepted continuation
 *   steps (1: the restart converged directly), 10 wind-axis bank angle rad, 11 Euler roll
 *   angle rad, 12 sideslip rad, 13 load factor, 14 turn rate rad/s, 15-17 body rates p, q, r
 *   rad/s (FRD), 18 roll axis, 19 yaw axis (rad, or N m of differential thrust). */
#define FB_TRIM_REPORT_LEN 20

typedef struct fb_trim fb_trim;

/* Read the "trim.*" arrays for the model (whose f and dR/dx the solve uses; it must outlive
 * the trim).  Data without "trim.*" arrays give FB_OK and *out = NULL (a model that cannot be
 * re-trimmed: clamped, or written without them); inconsistent arrays give FB_ERR_DATA. */
int fb_trim_create(const fb_data *d, fb_model *model, fb_trim **out, char *msg);
void fb_trim_free(fb_trim *t);

/* Trim at airspeed U (m/s), density rho (kg/m^3) and flight-path angle gamma (rad, climb
 * positive; ignored in a glide) from the start trim.  u_base[nu]: the start trim's input vector
 * (density, thrust and trim control are replaced).  On success (FB_OK): x[n], u[nu], the
 * reference node's attitude q[4] (unit quaternion [w, x, y, z], node frame -> inertial, the
 * pitch rotation of the trim times the node's undeformed frame, as TrimResult.attitude) and
 * report[FB_TRIM_REPORT_LEN].  Errors: FB_ERR_INPUT (a condition out of range), FB_ERR_NEWTON
 * (no convergence, a control beyond its limits, too large an angle of attack), with the reason
 * in msg (FB_MSG_LEN); the outputs are then unchanged. */
int fb_trim_solve(fb_trim *t, const double *u_base, double U, double rho, double gamma, double *x, double *u,
                  double q[4], double *report, char *msg);

/* fb_trim_solve in a maneuver: maneuver[4] = bank angle rad (wind axes, right wing down
 * positive), load factor, sideslip rad (wind from the right positive), turn at sideslip (0: a
 * coordinated turn, its sideslip solved; 1: a turn at the given sideslip, its rate solved).
 * Bank != 0: a turn; load factor != 1 at zero bank: the instant of a pull-up or push-over;
 * sideslip != 0 at zero bank: straight sideslip (its bank solved); all (0, 1, 0, 0): wings
 * level (maneuver may be NULL).  The march goes from the start's wings-level trim to the target
 * condition and maneuver together.  Errors as fb_trim_solve's, FB_ERR_INPUT also for a maneuver
 * the aircraft's trim axes cannot trim (the reason in msg); tunnel mode ignores maneuver. */
int fb_trim_solve_maneuver(fb_trim *t, const double *u_base, double U, double rho, double gamma,
                           const double *maneuver, double *x, double *u, double q[4], double *report, char *msg);

/* Trim at airspeed U, density rho, flight-path angle gamma and maneuver[4] (as
 * fb_trim_solve_maneuver's; NULL: wings level) from the unknowns z0 (fb_trim_n_unknowns: x, the
 * six multipliers, then the border of the maneuver, flexbeam.analysis.trim._TrimProblem.border),
 * the solves of flexbeam.analysis.trim.trim: march_kind = 0: one Newton solve (a restart from a
 * previous trim); 1: the continuation of flexbeam.analysis.newton.continuation in the weight
 * fraction u[0] from 0 to 1 (full step first, halved on failure, doubled on success, down to the
 * data's smallest step), each step a Newton solve from the last converged point; 2: the same
 * continuation in the maneuver (bank, load factor's excess over 1, sideslip) from wings level
 * at the condition (z0: a wings-level trim, its lateral unknowns zero); tol and max_iter: the
 * Newton rules of flexbeam.analysis.newton.newton for this solve.  u_base: the input vector the
 * trim's density, thrust and controls (and the weight fraction) are set in.  On success (FB_OK)
 * z holds the solution and info[4] = (Newton iterations over all solves, scaled residual norm of
 * the last, accepted steps, fraction reached).  Errors: FB_ERR_INPUT (also a maneuver the trim
 * axes cannot trim), FB_ERR_NEWTON with the reason in msg (z: the last converged point); the
 * limits of the controls, the angle of attack and the sideslip are the caller's to check.
 * Mode 0 only. */
int fb_trim_solve_from(fb_trim *t, const double *u_base, double U, double rho, double gamma, const double *maneuver,
                       const double *z0, int march_kind, double tol, int max_iter, double *z, double *info, char *msg);

/* The number of trim unknowns of the last maneuver solved or set up (n + 6 + its border), -1 for NULL. */
int fb_trim_n_unknowns(const fb_trim *t);

/* The start trim's report (iterations 0) and its attitude q[4] (either may be NULL; q is not
 * set in tunnel mode). */
void fb_trim_start_report(const fb_trim *t, double *report, double q[4]);

/* Tunnel mode ("trim.mode" = 1, flexbeam.engine.trim_data.static_arrays): a clamped wing's static
 * aeroelastic equilibrium f(x, u) = 0 at another tunnel speed U (the start's tunnel flow scaled
 * by U / U_start) and density, by flexbeam.static.solve_static's Newton (tolerance 1e-10, 25
 * iterations) on dR/dx from the start's equilibrium, with the same continuation in the condition
 * on failure; gamma is ignored, q is not set, the report's trim entries (0..4) are 0.
 * fb_trim_mode returns 0 (trim), 1 (tunnel) or -1 (NULL). */
int fb_trim_mode(const fb_trim *t);

#endif
