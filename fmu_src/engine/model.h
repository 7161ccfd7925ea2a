/* The aircraft residual R(xdot, x, u) = E(u) xdot + f(x, u) of flexbeam.System, compiled.
 *
 * A model is created from the model data Python writes (flexbeam.engine.model_data: the
 * "sys.*", "mesh.*" and "pattern.*" arrays, and "aero.*" for aerodynamics).  It copies what it
 * needs, so the fb_data may be freed after creation; all memory is allocated at creation and
 * the evaluation functions allocate nothing.  It evaluates
 *   f(x, u)          the non-rate part (element equations, node balances, root rows, inflow),
 *   dR/dx (x, u)     values in the shared CSC pattern (fb_dae.h),
 *   E(u)             values in that same pattern,
 * equal to flexbeam.System.f, System.jacobian and System.rate_jacobian (the Python System is the
 * oracle: tests/engine/test_model.py).  Layouts of x, R and u: flexbeam/state.py.
 * Evaluation functions return FB_OK or an FB_ERR_* code (fb_dae.h); the reason is then in
 * fb_model_message().  A model is not thread-safe (scratch buffers live in it).
 * C99, libc and libm only.
 */
#ifndef FB_MODEL_H
#define FB_MODEL_H

#include "fb_dae.h"
#include "fb_data.h"

/* Version of the "sys.format" array set this engine reads. */
#define FB_MODEL_FORMAT 1

typedef struct fb_model fb_model;

/* Create a model from data: FB_OK and the model in *out, or the FB_ERR_* code (FB_ERR_DATA,
 * FB_ERR_MEMORY) with *out NULL and the reason in msg (FB_MSG_LEN). */
FB_NODISCARD int fb_model_create(const fb_data *d, fb_model **out, char *msg);
void fb_model_free(fb_model *m);

/* f(x, u) -> out[n]. */
FB_NODISCARD int fb_model_f(fb_model *m, const double *x, const double *u, double *out);
/* dR/dx at (x, u) -> vals[nnz] in the CSC pattern (independent of xdot). */
FB_NODISCARD int fb_model_jac(fb_model *m, const double *x, const double *u, double *vals);
/* E(u) = dR/dxdot -> vals[nnz] in the CSC pattern. */
FB_NODISCARD int fb_model_rate(fb_model *m, const double *u, double *vals);

/* dR/du at (xdot, x, u) -> J[n * nu], column-major (column k: the derivative by u[k]), as
 * flexbeam.System.input_jacobian: the gravity factor, the applied loads, thrust, and with
 * aerodynamics the density, the wind (uniform and per station) and the controls, analytic; the
 * rate terms E(u) xdot (bilinear in the density and the wind) by differences of E(u) at unit
 * moves, which are exact for them.  A clamped root's node rows are zero. */
FB_NODISCARD int fb_model_input_jac(fb_model *m, const double *xdot, const double *x, const double *u, double *J);
/* The support reaction [F, M] (6, node frame of the boundary node, N and N m) at (x, u): minus
 * the node balance of the boundary node's other loads (System.reaction). */
FB_NODISCARD int fb_model_reaction(fb_model *m, const double *x, const double *u, double *reaction);

/* The model as the stepper's DAE (points into the model; valid while it lives). */
fb_dae *fb_model_dae(fb_model *m);

int fb_model_n(const fb_model *m);
int fb_model_nu(const fb_model *m);
int fb_model_nnz(const fb_model *m);
const int *fb_model_colptr(const fb_model *m);
const int *fb_model_rowidx(const fb_model *m);
/* Why the last evaluation failed ("" after success). */
const char *fb_model_message(const fb_model *m);

/* (addition, validity monitoring) The angle of attack of every strip (alpha_strips[n_strips])
 * and rigid surface (alpha_rigid[n_rigid]), rad, at (x, u): AeroCoupling.strip_angles and
 * rigid_angles (flexbeam.aero.validity.AlphaMonitor.angles).  Either pointer may be NULL.
 * Nothing without aerodynamics.  FB_OK or an FB_ERR_* code (fb_model_message). */
int fb_model_n_strips(const fb_model *m);
int fb_model_n_rigid(const fb_model *m);
FB_NODISCARD int fb_model_angles(fb_model *m, const double *x, const double *u, double *alpha_strips, double *alpha_rigid);

#endif
