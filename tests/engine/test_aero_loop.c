/* Sanitizer test of the aero module (run by tests/engine/test_aero_asan.py):
 *   test_aero_loop MODEL_FILE OUT_FILE LOOPS
 * MODEL_FILE holds the aero.* arrays plus test.z (E, nz), test.u (nu), test.lam (ns, N),
 * test.V, test.W (n_nodes, 3), test.D (n_nodes, nd, 3).  Each loop inits the module from the
 * data, evaluates every function with and without Jacobians and frees it; the last loop's
 * outputs are written to OUT_FILE as raw doubles in this order: ext, dz, dlam, drho, dwind,
 * dctrl, element_rate, inflow_rate_rows, r, inflow dz, dlam, dwind, node loads, dY, dD, drho,
 * dwind, dctrl.  With Kuessner gust-lag states (aero.n_gust > 0, their values test.g (ns, ng))
 * the _g functions are called and these follow: element dgust, inflow dstation, inflow dgust,
 * gust_f r, dz, dg, dwind, dstation.  A wind on a model with fewer than three axes must give
 * FB_ERR_INPUT (checked when test.wind_error is 1).  Exit status 0 on success. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "aero.h"

static int fail(const char *what, const char *msg)
{
    fprintf(stderr, "%s: %s\n", what, msg);
    return 1;
}

static double *alloc(size_t n)
{
    return calloc(n ? n : 1, sizeof(double));
}

int main(int argc, char **argv)
{
    if (argc != 4) return fail("usage", "test_aero_loop MODEL_FILE OUT_FILE LOOPS");
    char msg[FB_MSG_LEN];
    fb_data d;
    if (fb_data_read(argv[1], &d, msg)) return fail("fb_data_read", msg);
    int loops = atoi(argv[3]), E, nd, N, nc, wind_error = 0;
    if (fb_data_int(&d, "aero.n_elements", &E, msg) || fb_data_int(&d, "aero.n_dir", &nd, msg)
        || fb_data_int(&d, "aero.n_inflow", &N, msg) || fb_data_int(&d, "aero.n_controls", &nc, msg))
        return fail("sizes", msg);
    const fb_entry *wf = fb_data_get(&d, "test.wind_error");
    if (wf && fb_data_int(&d, "test.wind_error", &wind_error, msg)) return fail("data", msg);
    const int nz = 12 + 3 * nd, ncol = 6 + 3 * nd;
    const fb_entry *eV = fb_data_get(&d, "test.V");
    if (!eV) return fail("data", "no test.V");
    const double *z = fb_data_f64(&d, "test.z", (int64_t)E * nz, msg);
    const double *V = fb_data_f64(&d, "test.V", -1, msg);
    const double *W = fb_data_f64(&d, "test.W", eV->size, msg);
    const double *D = fb_data_f64(&d, "test.D", eV->size / 3 * nd * 3, msg);
    const double *lam = fb_data_f64(&d, "test.lam", -1, msg);
    const fb_entry *eu = fb_data_get(&d, "test.u");
    if (!z || !V || !W || !D || !lam || !eu) return fail("test arrays", msg);
    const fb_entry *eg = fb_data_get(&d, "test.g");
    const double *g = eg ? fb_data_f64(&d, "test.g", -1, msg) : NULL;
    double *u = alloc((size_t)eu->size);
    memcpy(u, eu->data, (size_t)eu->size * sizeof(double));
    FILE *out = NULL;
    int rc = 0;
    for (int loop = 0; loop < loops && !rc; loop++) {
        fb_aero a;
        if ((rc = fb_aero_init(&a, &d, E, nz, msg))) {
            fb_aero_free(&a);
            fail("fb_aero_init", msg);
            break;
        }
        const size_t ns = (size_t)a.strips.n, nr = (size_t)a.rigid.n, ng = (size_t)a.n_gust;
        if (ng && (!g || (size_t)eg->size != ns * ng)) {
            fb_aero_free(&a);
            rc = fail("test arrays", "test.g (n_strips, n_gust) is missing or of the wrong size");
            break;
        }
        double *edg = alloc(ns * 6 * ng), *ids = alloc(ns * N * 3), *idg = alloc(ns * N * ng);
        double *gr = alloc(ns * ng), *gdz = alloc(ns * ng * nz), *gdg = alloc(ns * ng * ng), *gdw = alloc(ns * ng * 3),
               *gds = alloc(ns * ng * 3);
        double *ext = alloc((size_t)E * 6), *ext2 = alloc((size_t)E * 6);
        fb_aero_loads_jac lj = {alloc((size_t)E * 6 * nz), alloc(ns * 6 * N), alloc((size_t)E * 6),
                                alloc((size_t)E * 18), alloc((size_t)E * 6 * nc), alloc(ns * 18),
                                alloc((size_t)a.n_fus * 18)};
        double *rate = alloc(ns * 6 * ncol), *rrows = alloc(ns * N * ncol);
        double *r = alloc(ns * N), *idz = alloc(ns * N * nz), *idl = alloc(ns * N * N), *idw = alloc(ns * N * 3);
        double *nl = alloc(nr * 6), *nl2 = alloc(nr * 6);
        fb_aero_node_jac nj = {alloc(nr * 36), alloc(nr * 6 * nd * 3), alloc(nr * 6), alloc(nr * 18),
                               alloc(nr * 6 * nc)};
        if ((rc = fb_aero_element_loads_g(&a, z, u, lam, g, ext2, NULL, NULL, msg))) fail("element_loads", msg);
        else if ((rc = fb_aero_element_loads_g(&a, z, u, lam, g, ext, &lj, ng ? edg : NULL, msg)))
            fail("element_loads jac", msg);
        else if ((rc = fb_aero_inflow_f_g(&a, z, u, lam, g, r, NULL, NULL, NULL, NULL, NULL, msg))) fail("inflow_f", msg);
        else if ((rc = fb_aero_inflow_f_g(&a, z, u, lam, g, r, idz, idl, idw, ng ? ids : NULL, ng ? idg : NULL, msg)))
            fail("inflow_f jac", msg);
        else if (ng && (rc = fb_aero_gust_f(&a, z, u, g, gr, NULL, NULL, NULL, NULL, msg))) fail("gust_f", msg);
        else if (ng && (rc = fb_aero_gust_f(&a, z, u, g, gr, gdz, gdg, gdw, gds, msg))) fail("gust_f jac", msg);

        else if ((rc = fb_aero_node_loads(&a, V, W, D, u, nl2, NULL, msg))) fail("node_loads", msg);
        else if ((rc = fb_aero_node_loads(&a, V, W, D, u, nl, &nj, msg))) fail("node_loads jac", msg);
        fb_aero_element_rate(&a, u, rate);
        fb_aero_inflow_rate_rows(&a, u, rrows);
        if (!rc && (memcmp(ext, ext2, (size_t)E * 6 * sizeof(double)) || memcmp(nl, nl2, nr * 6 * sizeof(double))))
            rc = fail("consistency", "loads differ with and without Jacobian");
        if (!rc && ng && fb_aero_element_loads(&a, z, u, lam, ext2, NULL, msg) != FB_ERR_INPUT)
            rc = fail("element_loads", "the plain function took a model with gust-lag states");
        if (!rc && wind_error) {
            /* the same call with a wind on a model without three axes must be refused */
            double saved = u[a.u_wind];
            u[a.u_wind] = 1.0;
            int e1 = fb_aero_element_loads(&a, z, u, lam, ext2, &lj, msg);
            int e2 = N ? fb_aero_inflow_f(&a, z, u, lam, r, idz, idl, idw, msg) : FB_ERR_INPUT;
            int e3 = nr ? fb_aero_node_loads(&a, V, W, D, u, nl2, &nj, msg) : FB_ERR_INPUT;
            u[a.u_wind] = saved;
            if (e1 != FB_ERR_INPUT || e2 != FB_ERR_INPUT || e3 != FB_ERR_INPUT || !strstr(msg, "three inertial axes"))
                rc = fail("wind error", "a wind without three axes was not refused with FB_ERR_INPUT");
            /* outputs of the refused calls are not used; recompute for the written file */
            if (!rc) {
                fb_aero_element_loads(&a, z, u, lam, ext, &lj, msg);
                fb_aero_inflow_f(&a, z, u, lam, r, idz, idl, idw, msg);
                fb_aero_node_loads(&a, V, W, D, u, nl, &nj, msg);
            }
        }
        if (!rc && loop == loops - 1) {
            out = fopen(argv[2], "wb");
            if (!out) rc = fail("output", argv[2]);
            else {
#define W_(p, n) fwrite(p, sizeof(double), (size_t)(n), out)
                W_(ext, E * 6); W_(lj.dz, (size_t)E * 6 * nz); W_(lj.dlam, ns * 6 * N); W_(lj.drho, E * 6);
                W_(lj.dwind, E * 18); W_(lj.dctrl, (size_t)E * 6 * nc); W_(rate, ns * 6 * ncol);
                W_(rrows, ns * N * ncol); W_(r, ns * N); W_(idz, ns * N * nz); W_(idl, ns * N * N);
                W_(idw, ns * N * 3); W_(nl, nr * 6); W_(nj.dY, nr * 36); W_(nj.dD, nr * 6 * nd * 3);
                W_(nj.drho, nr * 6); W_(nj.dwind, nr * 18); W_(nj.dctrl, nr * 6 * nc);
                if (ng) {
                    W_(edg, ns * 6 * ng); W_(ids, ns * N * 3); W_(idg, ns * N * ng); W_(gr, ns * ng);
                    W_(gdz, ns * ng * nz); W_(gdg, ns * ng * ng); W_(gdw, ns * ng * 3); W_(gds, ns * ng * 3);
                }
#undef W_
                fclose(out);
            }
        }
        double *all[] = {ext, ext2, lj.dz, lj.dlam, lj.drho, lj.dwind, lj.dctrl, lj.strip_dwind, lj.fus_dwind,
                         rate, rrows, r, idz, idl, idw, nl, nl2, nj.dY, nj.dD, nj.drho, nj.dwind, nj.dctrl,
                         edg, ids, idg, gr, gdz, gdg, gdw, gds};
        for (size_t k = 0; k < sizeof all / sizeof all[0]; k++) free(all[k]);
        fb_aero_free(&a);
    }
    free(u);
    fb_data_free(&d);
    if (!rc) printf("ok\n");
    return rc;
}
