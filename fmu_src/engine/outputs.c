/* Output signals and shape recovery: see outputs.h.  Each expression mirrors its Python
 * counterpart (flexbeam.simulate._Outputs, flexbeam.shape.recover_shape,
 * flexbeam.rotations.rotvec_exp / rotvec_exp_integral) operation for operation, so the two agree
 * to rounding. */
#include "outputs.h"
#include "fb_dae.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------- 3x3 helpers (row-major) */
static void mm(const double *A, const double *B, double *C) /* C = A B */
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}

static void mmt(const double *A, const double *B, double *C) /* C = A B^T */
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            C[3 * i + j] = A[3 * i] * B[3 * j] + A[3 * i + 1] * B[3 * j + 1] + A[3 * i + 2] * B[3 * j + 2];
}

static void mv(const double *A, const double *v, double *w) /* w = A v */
{
    for (int i = 0; i < 3; i++) w[i] = A[3 * i] * v[0] + A[3 * i + 1] * v[1] + A[3 * i + 2] * v[2];
}

static void mtv(const double *A, const double *v, double *w) /* w = A^T v */
{
    for (int i = 0; i < 3; i++) w[i] = A[i] * v[0] + A[3 + i] * v[1] + A[6 + i] * v[2];
}

static void skew(const double *v, double *K)
{
    K[0] = 0.0;   K[1] = -v[2]; K[2] = v[1];
    K[3] = v[2];  K[4] = 0.0;   K[5] = -v[0];
    K[6] = -v[1]; K[7] = v[0];  K[8] = 0.0;
}

static double clip1(double v) { return v < -1.0 ? -1.0 : (v > 1.0 ? 1.0 : v); }

void fb_outputs_quat_matrix(const double *q, double *C)
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double n = w * w + x * x + y * y + z * z;
    w = w / sqrt(n); x = x / sqrt(n); y = y / sqrt(n); z = z / sqrt(n);
    C[0] = 1 - 2 * (y * y + z * z); C[1] = 2 * (x * y - w * z);     C[2] = 2 * (x * z + w * y);
    C[3] = 2 * (x * y + w * z);     C[4] = 1 - 2 * (x * x + z * z); C[5] = 2 * (y * z - w * x);
    C[6] = 2 * (x * z - w * y);     C[7] = 2 * (y * z + w * x);     C[8] = 1 - 2 * (x * x + y * y);
}

/* expm(skew(k) dl), flexbeam.rotations.rotvec_exp */
static void rotvec_exp(const double *k, double dl, double *R)
{
    double phi[3] = {k[0] * dl, k[1] * dl, k[2] * dl}, kt[9], kt2[9];
    double th = sqrt(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]);
    skew(phi, kt);
    mm(kt, kt, kt2);
    double a, b;
    if (th < 1e-8) {
        a = 1.0 - th * th / 6.0;
        b = 0.5 - th * th / 24.0;
    } else {
        a = sin(th) / th;
        b = (1.0 - cos(th)) / (th * th);
    }
    for (int i = 0; i < 9; i++) R[i] = ((i % 4 == 0) ? 1.0 : 0.0) + a * kt[i] + b * kt2[i];
}

void fb_rotvec_exp(const double *k, double dl, double *R) { rotvec_exp(k, dl, R); }

/* int_0^dl expm(skew(k) s) ds, flexbeam.rotations.rotvec_exp_integral */
static void rotvec_exp_integral(const double *k, double dl, double *M)
{
    double kt[9], kt2[9];
    double kn = sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2]);
    skew(k, kt);
    mm(kt, kt, kt2);
    double th = kn * dl, a, b;
    if (th < 1e-6) {
        a = dl * dl / 2.0 - pow(dl, 4) * (kn * kn) / 24.0;
        b = pow(dl, 3) / 6.0 - pow(dl, 5) * (kn * kn) / 120.0;
    } else {
        a = (1.0 - cos(th)) / (kn * kn);
        b = (th - sin(th)) / pow(kn, 3);
    }
    for (int i = 0; i < 9; i++) M[i] = ((i % 4 == 0) ? dl : 0.0) + a * kt[i] + b * kt2[i];
}

/* ---------------------------------------------------------------- init / free */
typedef struct alloc_plan {
    size_t nd, ni;
    char *base;
    size_t od, oi; /* offsets (elements) while carving */
} alloc_plan;

static double *take_d(alloc_plan *p, size_t n)
{
    double *r = (double *)p->base + p->od;
    p->od += n;
    return r;
}

static int *take_i(alloc_plan *p, size_t n)
{
    int *r = (int *)((double *)p->base + p->nd) + p->oi;
    p->oi += n;
    return r;
}

static int copy_f64(const fb_data *d, const char *name, int64_t n, double *dst, char *msg)
{
    const double *src = fb_data_f64(d, name, n, msg);
    if (!src) return FB_ERR_DATA;
    if (n > 0) memcpy(dst, src, (size_t)n * sizeof(double));
    return FB_OK;
}

static int copy_i32(const fb_data *d, const char *name, int64_t n, int lo, int hi, int *dst, char *msg)
{
    const int32_t *src = fb_data_i32(d, name, n, msg);
    if (!src) return FB_ERR_DATA;
    for (int64_t i = 0; i < n; i++) {
        if (src[i] < lo || src[i] >= hi) {
            snprintf(msg, FB_MSG_LEN, "model array '%s'[%lld] = %d is outside [%d, %d): rebuild the model data "
                     "with flexbeam.engine.output_data", name, (long long)i, (int)src[i], lo, hi);
            return FB_ERR_DATA;
        }
        dst[i] = (int)src[i];
    }
    return FB_OK;
}

static int read_size(const fb_data *d, const char *name, int *v, int lo, char *msg)
{
    if (fb_data_int(d, name, v, msg) != FB_OK) return FB_ERR_DATA;
    if (*v < lo) {
        snprintf(msg, FB_MSG_LEN, "model scalar '%s' = %d must be >= %d", name, *v, lo);
        return FB_ERR_DATA;
    }
    return FB_OK;
}

/* The validity arrays (outputs.h): strip_surface, alpha_low, alpha_high, alpha_bound,
 * sideslip_limit_rad, surface_names, n_rigid; nothing when n_surfaces = 0. */
static int validity_init(fb_outputs *o, const fb_data *d, char *msg)
{
    int ns = o->n_surfaces;
    for (int i = 0; i < ns; i++) o->quantity[o->n_quantities - ns + i] = 0.0;
    if (ns == 0) return FB_OK;
    const fb_entry *ss = fb_data_get(d, "out.strip_surface"), *nm = fb_data_get(d, "out.surface_names");
    if (!ss || !nm || nm->dtype != FB_I32 || read_size(d, "out.n_rigid", &o->n_rigid, 0, msg)) {
        snprintf(msg, FB_MSG_LEN, "model data has out.n_surfaces but not out.strip_surface, out.n_rigid and "
                 "out.surface_names: rebuild the model data with flexbeam.engine.output_data");
        return FB_ERR_DATA;
    }
    if (o->n_rigid > ns) {
        snprintf(msg, FB_MSG_LEN, "model data: out.n_rigid = %d exceeds out.n_surfaces = %d", o->n_rigid, ns);
        return FB_ERR_DATA;
    }
    o->n_strips = (int)ss->size;
    size_t nc = (size_t)nm->size;
    size_t bytes = sizeof(double) * 2 * (size_t)ns + sizeof(int) * (3 * (size_t)ns + (size_t)o->n_strips) + nc + 1;
    char *b = malloc(bytes);
    if (!b) {
        snprintf(msg, FB_MSG_LEN, "out of memory allocating the validity monitoring");
        return FB_ERR_MEMORY;
    }
    o->vblock = b;
    o->alpha_low = (double *)b;
    o->alpha_high = o->alpha_low + ns;
    o->alpha_bound = (int *)(o->alpha_high + ns);
    o->outside = o->alpha_bound + ns;
    o->surface_name_offset = o->outside + ns;
    o->strip_surface = o->surface_name_offset + ns;
    o->surface_names = (char *)(o->strip_surface + o->n_strips);
    memset(o->outside, 0, sizeof(int) * (size_t)ns);
    if (copy_i32(d, "out.strip_surface", o->n_strips, 0, ns - o->n_rigid, o->strip_surface, msg) ||
        copy_f64(d, "out.alpha_low", ns, o->alpha_low, msg) || copy_f64(d, "out.alpha_high", ns, o->alpha_high, msg) ||
        copy_i32(d, "out.alpha_bound", ns, 0, 2, o->alpha_bound, msg) ||
        fb_data_scalar(d, "out.sideslip_limit_rad", &o->sideslip_limit, msg))
        return FB_ERR_DATA;
    const int32_t *c = nm->data;
    int count = 0;
    for (size_t i = 0; i < nc; i++) {
        if (c[i] < 0 || c[i] > 127) break;
        if ((i == 0 || c[i - 1] == 0) && count < ns) o->surface_name_offset[count] = (int)i;
        o->surface_names[i] = (char)c[i];
        if (c[i] == 0) count++;
    }
    o->surface_names[nc] = '\0';
    if (count != ns || nc == 0 || c[nc - 1] != 0) {
        snprintf(msg, FB_MSG_LEN, "model array 'out.surface_names' holds %d names (ASCII, each 0-terminated) for %d "
                 "surfaces: rebuild the model data", count, ns);
        return FB_ERR_DATA;
    }
    return FB_OK;
}

int fb_outputs_init(fb_outputs *o, const fb_data *d, char *msg)
{
    memset(o, 0, sizeof *o);
    if (!d) {
        snprintf(msg, FB_MSG_LEN, "fb_outputs_init: no model data");
        return FB_ERR_INPUT;
    }
    const fb_entry *tq = fb_data_get(d, "out.table_quantity");
    if (read_size(d, "out.n_x", &o->n_x, 1, msg) || read_size(d, "out.n_u", &o->n_u, 0, msg) ||
        read_size(d, "out.n_nodes", &o->n_nodes, 1, msg) || read_size(d, "out.n_elements", &o->n_elements, 0, msg) ||
        read_size(d, "out.root", &o->root, 0, msg) || read_size(d, "out.n_members", &o->n_members, 0, msg) ||
        read_size(d, "out.n_quantities", &o->n_quantities, FB_OUT_N_GLOBAL, msg))
        return FB_ERR_DATA;
    if (!tq) {
        snprintf(msg, FB_MSG_LEN, "model data has no array 'out.table_quantity'");
        return FB_ERR_DATA;
    }
    o->n_out = (int)tq->size;
    if (fb_data_get(d, "out.n_surfaces") && read_size(d, "out.n_surfaces", &o->n_surfaces, 0, msg)) return FB_ERR_DATA;
    if (o->root >= o->n_nodes
        || o->n_quantities != FB_OUT_N_GLOBAL + FB_OUT_PER_MEMBER * o->n_members + o->n_surfaces) {
        snprintf(msg, FB_MSG_LEN, "model data: out.root = %d (nodes %d) or out.n_quantities = %d (members %d, "
                 "surfaces %d) inconsistent", o->root, o->n_nodes, o->n_quantities, o->n_members, o->n_surfaces);
        return FB_ERR_DATA;
    }
    size_t E = (size_t)o->n_elements, N = (size_t)o->n_nodes, Mb = (size_t)o->n_members, No = (size_t)o->n_out;
    alloc_plan p = {0, 0, NULL, 0, 0};
    p.nd = E * 18 + E * 3 + E + E * 36 + N * 3 + N * 9 + Mb + 2 * No /* data */
         + E * 9 + E * 3 + N * 3 + N * 9 + 2 * E * 9 + (size_t)o->n_quantities; /* scratch */
    p.ni = E * 12 + E * 2 + 2 * E + Mb + Mb * 3 + 3 * No; /* + name offsets */
    const fb_entry *names = fb_data_get(d, "out.names");
    if (!names || names->dtype != FB_I32) {
        snprintf(msg, FB_MSG_LEN, "model data has no int32 array 'out.names' (the output names)");
        return FB_ERR_DATA;
    }
    size_t nc = (size_t)names->size;
    p.base = malloc(p.nd * sizeof(double) + p.ni * sizeof(int) + nc + 1);
    if (!p.base) {
        snprintf(msg, FB_MSG_LEN, "out of memory allocating the outputs (%zu doubles)", p.nd);
        return FB_ERR_MEMORY;
    }
    o->block = p.base;
    o->T = take_d(&p, E * 18);
    o->k = take_d(&p, E * 3);
    o->dl = take_d(&p, E);
    o->compliance = take_d(&p, E * 36);
    o->node_pos = take_d(&p, N * 3);
    o->node_frame = take_d(&p, N * 9);
    o->tip_undeformed = take_d(&p, Mb);
    o->table_scale = take_d(&p, No);
    o->table_offset = take_d(&p, No);
    o->rot = take_d(&p, E * 9);
    o->step = take_d(&p, E * 3);
    o->pos = take_d(&p, N * 3);
    o->frame = take_d(&p, N * 9);
    o->es = take_d(&p, E * 9);
    o->ee = take_d(&p, E * 9);
    o->quantity = take_d(&p, (size_t)o->n_quantities);
    o->elem_vars = take_i(&p, E * 12);
    o->elem_nodes = take_i(&p, E * 2);
    o->walk_order = take_i(&p, E);
    o->walk_forward = take_i(&p, E);
    o->tip_node = take_i(&p, Mb);
    o->root_M_idx = take_i(&p, Mb * 3);
    o->table_quantity = take_i(&p, No);
    o->table_offset_kind = take_i(&p, No);
    o->name_offset = take_i(&p, No);
    o->names = (char *)((int *)((double *)p.base + p.nd) + p.ni);
    /* names: character codes, each name terminated by a 0 */
    {
        const int32_t *c = names->data;
        size_t k = 0;
        int count = 0, bad = 0;
        for (size_t i = 0; i < nc; i++) {
            if (c[i] < 0 || c[i] > 127) {
                bad = 1;
                break;
            }
            if (k == i && count < o->n_out) o->name_offset[count] = (int)i;
            o->names[i] = (char)c[i];
            if (c[i] == 0) {
                count++;
                k = i + 1;
            }
        }
        o->names[nc] = '\0';
        if (bad || count != o->n_out || (nc > 0 && c[nc - 1] != 0)) {
            snprintf(msg, FB_MSG_LEN, "model array 'out.names' holds %d names (ASCII, each 0-terminated) for %d "
                     "outputs: rebuild the model data", count, o->n_out);
            fb_outputs_free(o);
            return FB_ERR_DATA;
        }
    }

    int nx = o->n_x, nn = o->n_nodes, ne = o->n_elements;
    int rc = FB_OK;
    double gs;
    if (copy_f64(d, "out.C_ref", 9, o->C_ref, msg) || copy_f64(d, "out.B", 9, o->B, msg) ||
        fb_data_scalar(d, "out.g", &gs, msg) || copy_f64(d, "out.g_vec", 3, o->g_vec, msg) ||
        fb_data_scalar(d, "out.initial_altitude_m", &o->altitude_offset, msg) ||
        copy_i32(d, "out.V_idx", 3, 0, nx, o->V_idx, msg) || copy_i32(d, "out.W_idx", 3, 0, nx, o->W_idx, msg) ||
        copy_i32(d, "out.Vdot_idx", 3, 0, nx, o->Vdot_idx, msg) ||
        copy_i32(d, "out.u_wind", 3, 0, o->n_u, o->u_wind, msg) ||
        copy_i32(d, "out.elem_vars", (int64_t)E * 12, 0, nx, o->elem_vars, msg) ||
        copy_i32(d, "out.elem_nodes", (int64_t)E * 2, 0, nn, o->elem_nodes, msg) ||
        copy_f64(d, "out.T", (int64_t)E * 18, o->T, msg) || copy_f64(d, "out.k", (int64_t)E * 3, o->k, msg) ||
        copy_f64(d, "out.dl", (int64_t)E, o->dl, msg) ||
        copy_f64(d, "out.compliance", (int64_t)E * 36, o->compliance, msg) ||
        copy_f64(d, "out.node_pos", (int64_t)N * 3, o->node_pos, msg) ||
        copy_f64(d, "out.node_frame", (int64_t)N * 9, o->node_frame, msg) ||
        copy_i32(d, "out.walk_order", (int64_t)E, 0, ne, o->walk_order, msg) ||
        copy_i32(d, "out.walk_forward", (int64_t)E, 0, 2, o->walk_forward, msg) ||
        copy_i32(d, "out.tip_node", (int64_t)Mb, 0, nn, o->tip_node, msg) ||
        copy_i32(d, "out.root_M_idx", (int64_t)Mb * 3, 0, nx, o->root_M_idx, msg) ||
        copy_i32(d, "out.table_quantity", (int64_t)No, -1, o->n_quantities, o->table_quantity, msg) ||
        copy_f64(d, "out.table_scale", (int64_t)No, o->table_scale, msg) ||
        copy_f64(d, "out.table_offset", (int64_t)No, o->table_offset, msg) ||
        copy_i32(d, "out.table_offset_kind", (int64_t)No, 0, 2, o->table_offset_kind, msg))
        rc = FB_ERR_DATA;
    if (rc == FB_OK) {
        /* the walk must reach every node from the boundary node: each element once */
        unsigned char *seen = calloc(E ? E : 1, 1);
        if (!seen) {
            rc = FB_ERR_MEMORY;
            snprintf(msg, FB_MSG_LEN, "out of memory checking the shape-recovery traversal");
        } else {
            for (size_t i = 0; i < E && rc == FB_OK; i++) {
                if (seen[o->walk_order[i]]++) {
                    rc = FB_ERR_DATA;
                    snprintf(msg, FB_MSG_LEN, "model array 'out.walk_order' visits element %d twice", o->walk_order[i]);
                }
            }
            free(seen);
        }
    }
    if (rc != FB_OK) {
        fb_outputs_free(o);
        return rc;
    }
    if ((rc = validity_init(o, d, msg))) {
        fb_outputs_free(o);
        return rc;
    }
    o->g = gs;
    /* undeformed tip offsets, body up: (B^T (r_tip - r_root))[2] */
    const double *r0 = o->node_pos + 3 * o->root;
    for (int m = 0; m < o->n_members; m++) {
        const double *rt = o->node_pos + 3 * o->tip_node[m];
        o->tip_undeformed[m] = o->B[2] * (rt[0] - r0[0]) + o->B[5] * (rt[1] - r0[1]) + o->B[8] * (rt[2] - r0[2]);
    }
    return FB_OK;
}

void fb_outputs_free(fb_outputs *o)
{
    if (!o) return;
    free(o->block);
    free(o->vblock);
    memset(o, 0, sizeof *o);
}

void fb_outputs_set_altitude(fb_outputs *o, double initial_altitude_m) { o->altitude_offset = initial_altitude_m; }

const double *fb_outputs_quantities(const fb_outputs *o) { return o->quantity; }

size_t fb_outputs_sizeof(void) { return sizeof(fb_outputs); }

const char *fb_outputs_name(const fb_outputs *o, int i)
{
    return (i >= 0 && i < o->n_out) ? o->names + o->name_offset[i] : NULL;
}

int fb_outputs_index(const fb_outputs *o, const char *name)
{
    if (!name) return -1;
    for (int i = 0; i < o->n_out; i++)
        if (strcmp(o->names + o->name_offset[i], name) == 0) return i;
    return -1;
}

/* ---------------------------------------------------------------- shape recovery */
int fb_shape_recover(const fb_outputs *o, const double *x, double *pos, double *frame, double *es, double *ee)
{
    if (!o || !x || !pos || !frame) return FB_ERR_INPUT;
    double *cs = es ? es : o->es, *ce = ee ? ee : o->ee;
    /* strains (compliance times the element averages of F, M) and the exact element maps */
    for (int e = 0; e < o->n_elements; e++) {
        const int *iv = o->elem_vars + 12 * e;
        double X[6], s[6];
        for (int i = 0; i < 3; i++) {
            X[i] = 0.5 * (x[iv[i]] + x[iv[6 + i]]);
            X[3 + i] = 0.5 * (x[iv[3 + i]] + x[iv[9 + i]]);
        }
        const double *S = o->compliance + 36 * e;
        for (int i = 0; i < 6; i++) {
            double acc = 0.0;
            for (int j = 0; j < 6; j++) acc += S[6 * i + j] * X[j];
            s[i] = acc;
        }
        double K[3] = {o->k[3 * e] + s[3], o->k[3 * e + 1] + s[4], o->k[3 * e + 2] + s[5]};
        double I[9], g1[3] = {1.0 + s[0], 0.0 + s[1], 0.0 + s[2]};
        rotvec_exp(K, o->dl[e], o->rot + 9 * e);
        rotvec_exp_integral(K, o->dl[e], I);
        mv(I, g1, o->step + 3 * e);
    }
    for (int n = 0; n < o->n_nodes; n++) {
        for (int i = 0; i < 3; i++) pos[3 * n + i] = NAN;
        for (int i = 0; i < 9; i++) frame[9 * n + i] = NAN;
    }
    memcpy(pos + 3 * o->root, o->node_pos + 3 * o->root, 3 * sizeof(double));
    memcpy(frame + 9 * o->root, o->node_frame + 9 * o->root, 9 * sizeof(double));
    for (int idx = 0; idx < o->n_elements; idx++) {
        int e = o->walk_order[idx];
        int a = o->elem_nodes[2 * e], b = o->elem_nodes[2 * e + 1];
        const double *T0 = o->T + 18 * e, *T1 = T0 + 9, *R = o->rot + 9 * e, *st = o->step + 3 * e;
        double *Cs = cs + 9 * e, *Ce = ce + 9 * e, d[3];
        if (o->walk_forward[idx]) {
            mmt(frame + 9 * a, T0, Cs);
            mm(Cs, R, Ce);
            mv(Cs, st, d);
            for (int i = 0; i < 3; i++) pos[3 * b + i] = pos[3 * a + i] + d[i];
            mm(Ce, T1, frame + 9 * b);
        } else {
            mmt(frame + 9 * b, T1, Ce);
            mmt(Ce, R, Cs);
            mv(Cs, st, d);
            for (int i = 0; i < 3; i++) pos[3 * a + i] = pos[3 * b + i] - d[i];
            mm(Cs, T0, frame + 9 * a);
        }
    }
    return FB_OK;
}

/* ---------------------------------------------------------------- outputs */
static double sign(double v) { return v > 0 ? 1.0 : (v < 0 ? -1.0 : v); }

int fb_outputs_eval(const fb_outputs *o, const double *x, const double *xdot, const double *position,
                    const double *quaternion, const double *u, const double *gust_wind_at_ref, double *y)
{
    if (!o || !x || !xdot || !position || !quaternion || !u || !y) return FB_ERR_INPUT;
    double *Q = o->quantity;
    double V[3], W[3], t[3], Vb[3], Wb[3];
    for (int i = 0; i < 3; i++) {
        V[i] = x[o->V_idx[i]];
        W[i] = x[o->W_idx[i]];
    }
    mv(o->C_ref, V, t);
    mtv(o->B, t, Vb);
    mv(o->C_ref, W, t);
    mtv(o->B, t, Wb);
    double Rq[9], M1[9], Cib[9]; /* body -> inertial: quat_to_matrix(q) C_ref^T B */
    fb_outputs_quat_matrix(quaternion, Rq);
    mmt(Rq, o->C_ref, M1);
    mm(M1, o->B, Cib);
    /* Euler angles of S Cib S, S = diag(1, -1, -1) (z up -> z down) */
    double pitch = -asin(clip1(-Cib[6]));
    double roll = atan2(Cib[7], Cib[8]);
    double yaw = atan2(-Cib[3], Cib[0]);
    double wind[3], vrel[3];
    for (int i = 0; i < 3; i++)
        wind[i] = u[o->u_wind[i]] + (gust_wind_at_ref ? gust_wind_at_ref[i] : 0.0);
    mtv(Cib, wind, t);
    for (int i = 0; i < 3; i++) vrel[i] = Vb[i] - t[i];
    double airspeed = sqrt(vrel[0] * vrel[0] + vrel[1] * vrel[1] + vrel[2] * vrel[2]);
    double alpha = atan2(-vrel[2], vrel[0]);
    double beta = airspeed > 0 ? asin(clip1(vrel[1] / airspeed)) : 0.0;
    double a0[3], acc[3], gb[3], spec[3];
    a0[0] = xdot[o->Vdot_idx[0]] + (W[1] * V[2] - W[2] * V[1]);
    a0[1] = xdot[o->Vdot_idx[1]] + (W[2] * V[0] - W[0] * V[2]);
    a0[2] = xdot[o->Vdot_idx[2]] + (W[0] * V[1] - W[1] * V[0]);
    mv(o->C_ref, a0, t);
    mtv(o->B, t, acc);
    mtv(Cib, o->g_vec, gb);
    for (int i = 0; i < 3; i++) spec[i] = acc[i] - gb[i];
    double load = o->g > 0 ? sign(spec[2]) * sqrt(spec[0] * spec[0] + spec[1] * spec[1] + spec[2] * spec[2]) / o->g
                           : 0.0;
    Q[0] = position[0]; Q[1] = position[1]; Q[2] = position[2];
    for (int i = 0; i < 4; i++) Q[3 + i] = quaternion[i];
    Q[7] = roll; Q[8] = pitch; Q[9] = yaw;
    for (int i = 0; i < 3; i++) {
        Q[10 + i] = Vb[i];
        Q[13 + i] = Wb[i];
    }
    Q[16] = airspeed; Q[17] = alpha; Q[18] = beta; Q[19] = load;
    if (o->n_members > 0) {
        int rc = fb_shape_recover(o, x, o->pos, o->frame, NULL, NULL);
        if (rc) return rc;
        const double *r0 = o->pos + 3 * o->root;
        for (int m = 0; m < o->n_members; m++) {
            const double *rt = o->pos + 3 * o->tip_node[m];
            double rel = o->B[2] * (rt[0] - r0[0]) + o->B[5] * (rt[1] - r0[1]) + o->B[8] * (rt[2] - r0[2]);
            double *q = Q + FB_OUT_N_GLOBAL + FB_OUT_PER_MEMBER * m;
            q[0] = rel - o->tip_undeformed[m];
            for (int j = 0; j < 3; j++) q[1 + j] = x[o->root_M_idx[3 * m + j]];
        }
    }
    int bad = 0;
    for (int i = 0; i < o->n_out; i++) {
        int k = o->table_quantity[i];
        double v = k >= 0 ? o->table_scale[i] * Q[k] + o->table_offset[i] : o->table_offset[i];
        if (o->table_offset_kind[i] == 1) v += o->altitude_offset;
        y[i] = v;
        bad |= !isfinite(v);
    }
    return bad ? FB_ERR_NONFINITE : FB_OK;
}

/* ---------------------------------------------------------------- validity (AlphaMonitor.__call__) */
int fb_outputs_angles(fb_outputs *o, const double *alpha_strips, const double *alpha_rigid)
{
    const int ns = o->n_surfaces, nlift = ns - o->n_rigid;
    double *Q = o->quantity + o->n_quantities - ns;
    int n_out = 0;
    for (int s = 0; s < ns; s++) {
        Q[s] = 0.0;
        o->outside[s] = 0;
    }
    /* the first strip of largest |alpha| per surface (np.argmax of |a| over its strips) */
    for (int i = 0; i < o->n_strips; i++) {
        int s = o->strip_surface[i];
        double a = alpha_strips[i];
        if (fabs(a) > fabs(Q[s])) Q[s] = a;
        if (a < o->alpha_low[s] || a > o->alpha_high[s]) o->outside[s] = 1;
    }
    for (int r = 0; r < o->n_rigid; r++) {
        int s = nlift + r;
        double a = alpha_rigid[r];
        Q[s] = a;
        if (a < o->alpha_low[s] || a > o->alpha_high[s]) o->outside[s] = 1;
    }
    for (int s = 0; s < ns; s++) n_out += o->outside[s];
    return n_out;
}

const char *fb_outputs_surface_name(const fb_outputs *o, int i)
{
    return (i >= 0 && i < o->n_surfaces) ? o->surface_names + o->surface_name_offset[i] : NULL;
}
