/* The implicit time stepper of the aircraft DAE R(xdot, x, u) = E(u) xdot + f(x, u) = 0.
 *
 * A port of flexbeam.integrate.Stepper (same scheme, same decisions, same counters):
 *   - BDF2 with variable steps (ratio w = dt / dt_prev; w > 1 + sqrt(2), a restart or a missing
 *     history fall back to implicit Euler), or the trapezoidal rule;
 *   - each step solves G(x) = E(u) (a x + c) + f(x, u) = 0 by modified Newton on
 *     A = a E + dR/dx, the factor (lu.h) reused while its key a is unchanged and the contraction
 *     rate stays <= 0.3 (two factors are kept, the last two keys used: an implicit Euler restart
 *     and the BDF2 steps after it find theirs again), converged when max |dx_i| / x_scale_i < tol, abandoned after max_iter
 *     iterations, on a non-finite residual, or when that norm is non-finite or > 1e6;
 *   - a failed step drops the factor and is redone as two half steps, recursively, up to
 *     max_halvings times, then FB_ERR_NEWTON with a message (time, step, scaled Newton step);
 *   - E(u) is re-evaluated only when one of the inputs it depends on (rate_keys) changes;
 *   - the reference node's attitude and position follow (kinematics.h).
 * The stepper owns one march state (t, x, xdot, x_prev, dt_prev, u, position, quaternion),
 * which can be read and written as a flat array of doubles; fb_march_save/restore also carry
 * what the caches were computed from, so a step after a restore repeats the undisturbed run
 * bit for bit.  All memory is allocated by fb_march_create.  C99, libc and libm only.
 */
#ifndef FB_MARCH_H
#define FB_MARCH_H

#include <stddef.h>

#include "fb_dae.h"
#include "kinematics.h"

/* methods: FB_METHOD_BDF2, FB_METHOD_TRAPEZOID (../include/fb_engine.h) */
/* First two doubles of a march state (fb_march_get_state): its magic and version. */
#define FB_MARCH_MAGIC 17986.0 /* "FB" */
#define FB_MARCH_VERSION 1.0

typedef struct fb_march_options {
    int method;              /* FB_METHOD_BDF2 or FB_METHOD_TRAPEZOID */
    double tol;              /* Newton tolerance on max |dx_i| / x_scale_i */
    int max_iter;            /* Newton iterations per attempt (>= 1) */
    int max_halvings;        /* recursive step halvings before FB_ERR_NEWTON (0..60) */
    int reuse;               /* 1: modified Newton (keep the factor); 0: refactorise every iteration */
    const double *x_scale;   /* n typical magnitudes of the unknowns, > 0 (copied) */
    int n_rate_keys;         /* number of inputs E(u) depends on */
    const int *rate_keys;    /* their indices in u (copied; e.g. density and the three wind inputs) */
    fb_kinematics kin;       /* the reference node (kinematics.h) */
} fb_march_options;

typedef struct fb_march_stats {
    long steps;              /* accepted steps (sub-steps included) */
    long iterations;         /* Newton iterations */
    long factorizations;     /* successful factorisations */
    long jacobians;          /* Jacobian evaluations */
    long rejected;           /* failed attempts (each followed by halving or an error) */
} fb_march_stats;

typedef struct fb_march fb_march;

/* Create a stepper for dae (the fb_dae struct and its pattern are copied; its ctx and
 * callbacks must outlive the stepper).  Returns FB_OK, FB_ERR_INPUT, FB_ERR_SINGULAR
 * (structurally singular pattern) or FB_ERR_MEMORY, with the reason in msg (FB_MSG_LEN bytes,
 * may be NULL). */
FB_NODISCARD int fb_march_create(const fb_dae *dae, const fb_march_options *opt, fb_march **out, char *msg);

/* Free everything (NULL is allowed). */
void fb_march_free(fb_march *m);

/* Change the method, tolerance and limits (the options' checks of fb_march_create); no
 * allocation, the caches kept (the next step chooses its factor by its coefficient). */
FB_NODISCARD int fb_march_configure(fb_march *m, int method, double tol, int max_iter, int max_halvings);

/* Start a march at rest in the scheme's history: time t, unknowns x, rates xdot (NULL:
 * zeros), inputs u, position (NULL: origin), quaternion (NULL: identity).  The caches are kept.
 * Returns FB_OK or FB_ERR_INPUT (non-finite value). */
FB_NODISCARD int fb_march_init(fb_march *m, double t, const double *x, const double *xdot, const double *u,
                  const double position[3], const double quaternion[4]);

/* Advance the march state by dt with inputs u (their values at the end of the step);
 * restart = 1 drops the BDF2 history (implicit Euler step, no predictor).  On any error the
 * state is left as it was.  Returns FB_OK, FB_ERR_INPUT (non-finite u, dt not > 0),
 * FB_ERR_STATE (no state yet), FB_ERR_NEWTON (after all halvings), FB_ERR_NONFINITE
 * (degenerate directions in the kinematics) or a callback's code; see fb_march_message. */
FB_NODISCARD int fb_march_step(fb_march *m, const double *u, double dt, int restart);

/* The march state as doubles: [magic, version, n, nu, t, dt_prev, has_prev, x (n), xdot (n),
 * x_prev (n), u (nu), position (3), quaternion (4)]. */
size_t fb_march_state_len(const fb_march *m);
FB_NODISCARD int fb_march_get_state(const fb_march *m, double *buf, size_t len);
/* Write the march state (the caches are kept, as when a MarchState is passed to
 * Stepper.step).  FB_ERR_STATE: wrong length, magic, sizes, non-finite values, |t| beyond
 * FB_TIME_MAX, a negative dt_prev, |position| beyond FB_POSITION_MAX or a quaternion off unit
 * length by more than FB_QUATERNION_TOL; nothing changed then. */
FB_NODISCARD int fb_march_set_state(fb_march *m, const double *buf, size_t len);

/* The march state followed by what the caches were computed from ([has_E, u_E (nu), then for
 * each of the two Newton factors, the one in use first: has_factor, a, x_jac (n), u_jac (nu),
 * u_E of the factor (nu)]): restoring rebuilds any cache that differs (evaluations counted in
 * the stats), so the next steps repeat the saved run. */
size_t fb_march_save_len(const fb_march *m);
FB_NODISCARD int fb_march_save(const fb_march *m, double *buf, size_t len);
FB_NODISCARD int fb_march_restore(fb_march *m, const double *buf, size_t len);
/* Mark the caches of a fb_march_save image absent (no E, no factor): restoring it then starts
 * with fresh caches, as a new stepper. */
void fb_march_forget_caches(const fb_march *m, double *buf);
/* Why buf (len doubles: a march state, or a fb_march_save image) would be refused by
 * fb_march_set_state / fb_march_restore, or NULL; nothing changed. */
const char *fb_march_check(const fb_march *m, const double *buf, size_t len);

/* Message of the last error ("" after success). */
const char *fb_march_message(const fb_march *m);

/* Details of the last FB_ERR_NEWTON: start time of the failed sub-step (s), its size (s) and
 * the scaled Newton step of its last attempt. */
void fb_march_failure(const fb_march *m, double *t, double *dt, double *residual);

void fb_march_get_stats(const fb_march *m, fb_march_stats *stats);
void fb_march_reset_stats(fb_march *m);

/* Bandwidths of the ordered Newton matrix and bytes held by the solver (for reports). */
void fb_march_solver_info(const fb_march *m, int *kl, int *ku, size_t *bytes);

#endif
