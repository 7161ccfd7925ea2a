/* Kinematics of the reference node: its inertial attitude (unit quaternion [w, x, y, z],
 * node frame -> inertial) and position, integrated along the march from its velocity V and
 * angular velocity Omega (node frame), with the attitude made consistent with the carried
 * inertial directions.  A port of flexbeam.kernels.kinematics_step (same steps and formulas).
 * C99, libc and libm only.
 */
#ifndef FB_KINEMATICS_H
#define FB_KINEMATICS_H

#include "fb_base.h" /* first: the contract, the namespace */

#define FB_KIN_MAX_DIR 3

typedef struct fb_kinematics {
    int v_col[3];                    /* columns of the reference node's V in x */
    int w_col[3];                    /* columns of its Omega */
    int n_dir;                       /* carried directions: 0, 1 (gravity) or 3 (inertial axes) */
    int d_col[3 * FB_KIN_MAX_DIR];   /* columns of direction k, component i: d_col[3 k + i] */
    double axes[3 * FB_KIN_MAX_DIR]; /* direction k's unit vector in the file (inertial) frame */
    int project;                     /* 1 (free structure): attitude from the directions */
} fb_kinematics;

/* Rotation matrix (row-major C[3 i + j]) of the quaternion q (normalised first). */
void fb_quat_matrix(const double q[4], double C[9]);

/* Unit quaternion of the rotation matrix C (row-major), Shepperd's method. */
void fb_matrix_quat(const double C[9], double q[4]);

/* Check a specification against n unknowns: FB_OK or FB_ERR_INPUT (message in msg, FB_MSG_LEN
 * bytes, may be NULL). */
FB_NODISCARD int fb_kinematics_check(const fb_kinematics *k, int n, char *msg);

/* One step: from (q0, pos0) with the unknowns x0 at the start and x1 at the end of a step dt,
 * the rotation increment dt (w Omega0 + (1 - w) Omega1) (w = 0.5: trapezoid; w = 0: the new
 * rates, for an implicit Euler restart), then, if k->project and k->n_dir > 0, the attitude
 * replaced by the one the directions carry (three axes: the nearest rotation, by the polar
 * factor of axes^T D; one direction: the quaternion's attitude tilted by the smallest rotation
 * that maps the axis onto the carried direction); the position by the same weights on
 * C(q) V.  q and pos may not alias the inputs.  Returns FB_OK, or FB_ERR_NONFINITE when the
 * directions are degenerate (no polar factor). */
FB_NODISCARD int fb_kinematics_step(const fb_kinematics *k, const double q0[4], const double pos0[3], const double *x0,
                       const double *x1, double dt, double w, double q[4], double pos[3]);

#endif
