/* The aircraft's output signals, evaluated from the march state each step, and the recovery of
 * the deformed shape from the intrinsic strains.
 *
 * Mirrors flexbeam.simulate._Outputs (the evaluator) and flexbeam.signals.output_signals (names,
 * scales to NED): the output vector y holds, in the order of the table written by
 * flexbeam.engine.output_data.output_arrays, y[i] = scale[i] * quantity[q[i]] + offset[i], where the
 * quantities are (file frame x forward, y left, z up; body axes B of _Outputs, x forward, y left,
 * z up):
 *   0-2   reference node position, inertial frame, m
 *   3-6   quaternion w, x, y, z (node frame -> inertial)
 *   7-9   roll, pitch, yaw, rad (aerospace z-y-x, NED conventions)
 *   10-15 body velocity u, v, w (m/s) and rates p, q, r (rad/s) of the reference node
 *   16-19 airspeed (m/s), alpha, beta (rad), load factor
 *   then per member: tip deflection (m, body up, relative to the undeformed shape) and the
 *   internal moments M1, M2, M3 (N m, beam frame) at the member's node nearest the reference node,
 *   then per surface (if the data have "out.n_surfaces"): the angle of attack of largest
 *   magnitude of its strips, rad (fb_outputs_angles).
 * Outputs whose table quantity is -1 are constants (the offset).
 *
 * Arrays read ("out.*", see output_data.py): sizes, C_ref, B, g, g_vec, V_idx, W_idx, Vdot_idx,
 * u_wind, elem_vars, elem_nodes, T, k, dl, compliance, node_pos, node_frame, walk_order,
 * walk_forward, tip_node, root_M_idx, table_quantity, table_scale, table_offset,
 * table_offset_kind, initial_altitude_m, names (character codes, each name 0-terminated).  Everything is copied at init; the fb_data may be freed afterwards.
 * Evaluation allocates nothing; its scratch lives in the struct (one evaluation at a time per
 * fb_outputs).  C99, libc and libm only.
 */
#ifndef FB_OUTPUTS_H
#define FB_OUTPUTS_H

#include "fb_data.h"

#include <stddef.h>

#define FB_OUT_N_GLOBAL 20
#define FB_OUT_PER_MEMBER 4

typedef struct fb_outputs {
    int n_x, n_u, n_nodes, n_elements, root, n_members, n_quantities, n_out;
    double C_ref[9], B[9], g, g_vec[3];
    int V_idx[3], W_idx[3], Vdot_idx[3], u_wind[3];
    int *elem_vars;        /* E x 12 */
    int *elem_nodes;       /* E x 2 */
    double *T;             /* E x 2 x 3 x 3 */
    double *k;             /* E x 3 */
    double *dl;            /* E */
    double *compliance;    /* E x 6 x 6 */
    double *node_pos;      /* N x 3, undeformed */
    double *node_frame;    /* N x 3 x 3, undeformed */
    int *walk_order;       /* E */
    int *walk_forward;     /* E */
    int *tip_node;         /* members */
    int *root_M_idx;       /* members x 3 */
    double *tip_undeformed; /* members: body-up undeformed tip offset from the reference node */
    int *table_quantity;   /* n_out */
    double *table_scale, *table_offset;
    int *table_offset_kind;
    double altitude_offset; /* current value of the initial altitude parameter */
    int *name_offset;      /* n_out: start of each name in names */
    char *names;           /* the output names, each 0-terminated */
    /* scratch */
    double *rot, *step;    /* E x 9, E x 3 */
    double *pos, *frame;   /* N x 3, N x 9 */
    double *es, *ee;       /* E x 9 */
    double *quantity;      /* n_quantities */
    void *block;           /* the one allocation */
    /* validity monitoring (flexbeam.aero.validity; optional "out.n_surfaces" and the arrays
     * below, none without): quantities n_quantities - n_surfaces .. are the signed angle of
     * largest magnitude of each surface's strips (lifting surfaces, then rigid surfaces) */
    int n_surfaces, n_strips, n_rigid;
    int *strip_surface;    /* n_strips: the surface of each strip */
    double *alpha_low, *alpha_high; /* n_surfaces: the range its model describes, rad */
    int *alpha_bound;      /* n_surfaces: 0 the attached range alpha_stall_rad, 1 its table's range */
    int *outside;          /* n_surfaces: a strip was outside the range at the last fb_outputs_angles */
    double sideslip_limit; /* rad */
    int *surface_name_offset; /* n_surfaces */
    char *surface_names;   /* each 0-terminated */
    void *vblock;          /* their allocation */
} fb_outputs;

/* Read the "out.*" arrays; 0 or FB_ERR_DATA / FB_ERR_MEMORY with a message in msg. */
FB_NODISCARD int fb_outputs_init(fb_outputs *o, const fb_data *d, char *msg);
void fb_outputs_free(fb_outputs *o);

/* Set the initial altitude parameter (offsets the outputs flagged with it, e.g. altitude_m). */
void fb_outputs_set_altitude(fb_outputs *o, double initial_altitude_m);

/* The whole output vector y[n_out] at state x, rate xdot, reference-node position (3, m) and
 * quaternion (4, w x y z), inputs u; gust_wind_at_ref (3, inertial, m/s) is the gust wind at
 * the reference node added to the uniform wind for the airspeed and angles (NULL: none).
 * Returns 0 or FB_ERR_INPUT (NULL argument) / FB_ERR_NONFINITE (a non-finite output). */
FB_NODISCARD int fb_outputs_eval(const fb_outputs *o, const double *x, const double *xdot, const double *position,
                    const double *quaternion, const double *u, const double *gust_wind_at_ref, double *y);

/* The quantity vector of the last fb_outputs_eval (n_quantities entries; see the top). */
const double *fb_outputs_quantities(const fb_outputs *o);

/* Deformed shape of state x (flexbeam.shape.recover_shape): node positions pos[N x 3] and
 * frames frame[N x 9] (C^{iB}, row-major), element start/end frames es, ee [E x 9] (either may
 * be NULL), file frame; the boundary node keeps its undeformed position and frame.
 * Returns 0 or FB_ERR_INPUT. */
FB_NODISCARD int fb_shape_recover(const fb_outputs *o, const double *x, double *pos, double *frame, double *es, double *ee);

/* Rotation matrix (row-major) of the quaternion q = [w, x, y, z], normalised first (the formula
 * of flexbeam.kernels.quat_matrix). */
void fb_outputs_quat_matrix(const double *q, double *C);
/* (addition) expm(skew(k) dl), flexbeam.rotations.rotvec_exp: R 3 x 3 row-major. */
void fb_rotvec_exp(const double *k, double dl, double *R);

/* Name of output i (NULL if out of range), and the index of a name (-1 if absent). */
const char *fb_outputs_name(const fb_outputs *o, int i);
int fb_outputs_index(const fb_outputs *o, const char *name);

/* sizeof(fb_outputs), for bindings that allocate it opaquely. */
size_t fb_outputs_sizeof(void);

/* ---- Validity monitoring (flexbeam.aero.validity.AlphaMonitor; additions) ----
 * The angles of attack alpha_strips[n_strips] and alpha_rigid[n_rigid] (rad, fb_model_angles)
 * into the per-surface quantities (the signed angle of largest magnitude, the first such strip)
 * and the flags outside[]; call before fb_outputs_eval.  Returns the number of surfaces with a
 * strip outside their range.  Nothing (0) without surfaces. */
int fb_outputs_angles(fb_outputs *o, const double *alpha_strips, const double *alpha_rigid);
/* Name of surface i (NULL if out of range). */
const char *fb_outputs_surface_name(const fb_outputs *o, int i);

#endif
