/* Test program for fmu_src/engine/outputs.c and gust.c, built with sanitizers by
 * tests/engine/test_outputs_c.py:
 *   outputs_check MODEL CASE LOOPS [BROKEN]
 * MODEL holds the "out.*" and "gust.*" arrays, CASE the states of a Python march and Python's
 * outputs and station winds there ("case.*").  Every loop initialises, sets the stations from
 * the start state, evaluates every state, compares and frees.  BROKEN is a model missing an
 * array: init must fail with FB_ERR_DATA and a message, leaking nothing.  Prints the time of one
 * output evaluation and exits nonzero on any mismatch. */
#include "fb_dae.h"
#include "fb_data.h"
#include "gust.h"
#include "outputs.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static const double *need(const fb_data *d, const char *name, int64_t n)
{
    char msg[FB_MSG_LEN];
    const double *p = fb_data_f64(d, name, n, msg);
    if (!p) {
        fprintf(stderr, "%s\n", msg);
        exit(2);
    }
    return p;
}

int main(int argc, char **argv)
{
    if (argc < 4) {
        fprintf(stderr, "usage: %s MODEL CASE LOOPS [BROKEN]\n", argv[0]);
        return 2;
    }
    char msg[FB_MSG_LEN];
    fb_data model, cs;
    if (fb_data_read(argv[1], &model, msg) || fb_data_read(argv[2], &cs, msg)) {
        fprintf(stderr, "%s\n", msg);
        return 2;
    }
    int loops = atoi(argv[3]);
    double kd;
    if (fb_data_scalar(&cs, "case.n", &kd, msg)) return 2;
    int K = (int)kd, fails = 0;
    fb_outputs o;
    fb_stations s;
    if (fb_outputs_init(&o, &model, msg)) {
        fprintf(stderr, "init: %s\n", msg);
        return 1;
    }
    int nx = o.n_x, nu = o.n_u, ny = o.n_out;
    fb_outputs_free(&o);
    const double *X = need(&cs, "case.x", (int64_t)K * nx), *XD = need(&cs, "case.xdot", (int64_t)K * nx);
    const double *P = need(&cs, "case.position", 3 * (int64_t)K), *Qt = need(&cs, "case.quaternion", 4 * (int64_t)K);
    const double *U = need(&cs, "case.u", (int64_t)K * nu), *GW = need(&cs, "case.gust_at_ref", 3 * (int64_t)K);
    const double *Y = need(&cs, "case.y", (int64_t)K * ny), *tol = need(&cs, "case.tol", ny);
    const double *x0 = need(&cs, "case.x0", nx), *gp = need(&cs, "case.gust", 6);
    const double *wtol = need(&cs, "case.wind_tol", 1);
    double alt;
    if (fb_data_scalar(&cs, "case.altitude", &alt, msg)) return 2;
    fb_gust g;
    if (fb_gust_discrete(&g, gp[0], gp[1], gp[2], gp + 3, msg)) {
        fprintf(stderr, "gust: %s\n", msg);
        return 1;
    }
    double *y = malloc((size_t)ny * sizeof *y), *u = malloc((size_t)nu * sizeof *u);
    for (int loop = 0; loop < loops; loop++) {
        if (fb_outputs_init(&o, &model, msg) || fb_stations_init(&s, &model, &o, msg)) {
            fprintf(stderr, "init: %s\n", msg);
            return 1;
        }
        fb_outputs_set_altitude(&o, alt);
        for (int i = 0; i < ny; i++) {
            const char *nm = fb_outputs_name(&o, i);
            if (!nm || fb_outputs_index(&o, nm) != i) {
                fprintf(stderr, "output %d: name '%s' does not index back\n", i, nm ? nm : "(null)");
                fails++;
            }
        }
        if (fb_outputs_name(&o, ny) || fb_outputs_index(&o, "no such output") != -1) fails++;
        const double *W = need(&cs, "case.wind", (int64_t)K * 3 * s.n);
        if (fb_stations_wind(&s, &g, P, Qt, u) != FB_ERR_STATE) {
            fprintf(stderr, "station winds before the stations are set must fail\n");
            fails++;
        }
        if (fb_stations_set_from_state(&s, &o, x0)) fails++;
        for (int k = 0; k < K; k++) {
            int rc = fb_outputs_eval(&o, X + (size_t)k * nx, XD + (size_t)k * nx, P + 3 * k, Qt + 4 * k,
                                     U + (size_t)k * nu, GW + 3 * k, y);
            if (rc) {
                fprintf(stderr, "eval %d returned %d\n", k, rc);
                fails++;
            }
            for (int i = 0; i < ny; i++) {
                double ref = Y[(size_t)k * ny + i];
                if (!(fabs(y[i] - ref) <= tol[i])) {
                    if (fails < 20) fprintf(stderr, "state %d output %d: %.17g vs %.17g\n", k, i, y[i], ref);
                    fails++;
                }
            }
            for (int i = 0; i < nu; i++) u[i] = U[(size_t)k * nu + i];
            if (fb_stations_wind(&s, &g, P + 3 * k, Qt + 4 * k, u)) fails++;
            for (int i = 0; i < 3 * s.n; i++) {
                double ref = W[(size_t)k * 3 * s.n + i];
                if (!(fabs(u[s.u_offset + i] - ref) <= wtol[0])) {
                    if (fails < 20)
                        fprintf(stderr, "state %d station wind %d: %.17g vs %.17g\n", k, i, u[s.u_offset + i], ref);
                    fails++;
                }
            }
        }
        if (loop == loops - 1) { /* time one evaluation */
            int reps = 20000;
            clock_t t0 = clock();
            double sink = 0.0;
            for (int r = 0; r < reps; r++) {
                int k = r % K;
                if (fb_outputs_eval(&o, X + (size_t)k * nx, XD + (size_t)k * nx, P + 3 * k, Qt + 4 * k,
                                    U + (size_t)k * nu, NULL, y))
                    fails++;
                sink += y[0];
            }
            double us = 1e6 * (double)(clock() - t0) / CLOCKS_PER_SEC / reps;
            printf("eval_us %.3f (checksum %g)\n", us, sink);
        }
        fb_stations_free(&s);
        fb_outputs_free(&o);
    }
    if (argc > 4) {
        fb_data broken;
        if (fb_data_read(argv[4], &broken, msg)) {
            fprintf(stderr, "%s\n", msg);
            return 2;
        }
        msg[0] = '\0';
        int rc = fb_outputs_init(&o, &broken, msg);
        if (rc != FB_ERR_DATA || msg[0] == '\0') {
            fprintf(stderr, "init of a broken model returned %d, message '%s'\n", rc, msg);
            fails++;
        } else {
            printf("broken model: %s\n", msg);
        }
        fb_data_free(&broken);
    }
    free(y);
    free(u);
    fb_data_free(&cs);
    fb_data_free(&model);
    printf("%d mismatches\n", fails);
    return fails ? 1 : 0;
}
