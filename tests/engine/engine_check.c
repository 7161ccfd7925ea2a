/* Exercise fb_engine.h under AddressSanitizer and UBSan (run by tests/engine/test_engine_asan.py).
 *
 * usage: engine_check MODEL.fbm EXPECTED.fbm LOOPS
 *   MODEL.fbm     an engine image (flexbeam.engine.data.write_engine)
 *   EXPECTED.fbm  "y" (steps x n_outputs): outputs after each of the first steps of dt "dt" with the
 *                 gust field "gust" (amplitude, length, front, direction), as the Python binding of
 *                 the optimised library computed them; "tol" (relative)
 * Checks: create/destroy LOOPS times; the short march equals EXPECTED; a saved state restores
 * bit-identically (also into a second engine); garbage, truncated and corrupted states give
 * FB_ERR_STATE and leave the engine usable; non-finite inputs and step sizes give FB_ERR_INPUT
 * with a message and no NaN state; a step that cannot converge is halved max_halvings times
 * and then fails with FB_ERR_NEWTON; a truncated image is refused with a message.
 * Prints "engine_check: 0 failures" on success; exit status 1 otherwise.
 */
#include "fb_data.h"
#include "fb_dae.h"
#include "fb_engine.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "host_util.h"

static int finite_all(const double *a, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(a[i])) return 0;
    return 1;
}

int main(int argc, char **argv)
{
    if (argc < 4) {
        printf("usage: engine_check MODEL.fbm EXPECTED.fbm LOOPS\n");
        return 2;
    }
    size_t len;
    unsigned char *img;
    char msg[FB_MSG_LEN];
    fb_data ex;
    if (read_inputs(argv, &img, &len, &ex)) return 2;
    int loops = atoi(argv[3]);
    const fb_entry *ye = fb_data_get(&ex, "y");
    double dt, tol;
    const double *gust = fb_data_f64(&ex, "gust", 6, msg);
    if (!ye || ye->ndim != 2 || fb_data_scalar(&ex, "dt", &dt, msg) || fb_data_scalar(&ex, "tol", &tol, msg) || !gust) {
        printf("bad expected file: %s\n", msg);
        return 2;
    }
    int steps = (int)ye->shape[0], nout = (int)ye->shape[1];
    const double *yref = ye->data;

    /* create / destroy */
    for (int k = 0; k < loops; k++) {
        fb_engine *e = fb_engine_create(img, len, msg);
        CHECK(e != NULL, "create failed: %s", msg);
        if (e) {
            CHECK(fb_engine_step(e, dt, 0) == FB_OK, "a step after create: %s", fb_engine_message(e));
            fb_engine_free(e);
        }
    }
    fb_engine *e = fb_engine_create(img, len, msg);
    if (!e) {
        printf("create failed: %s\n", msg);
        return 1;
    }
    CHECK(fb_engine_n_outputs(e) == nout, "%d outputs, expected %d", fb_engine_n_outputs(e), nout);
    int n = fb_engine_n_unknowns(e);
    double *y = malloc(sizeof(double) * (size_t)nout), *y2 = malloc(sizeof(double) * (size_t)nout);

    /* the short march */
    CHECK(fb_engine_set_gust_field(e, gust[0], gust[1], gust[2], gust + 3) == FB_OK, "gust: %s", fb_engine_message(e));
    double worst = 0.0;
    for (int s = 0; s < steps; s++) {
        int rc = fb_engine_step(e, dt, 0);
        CHECK(rc == FB_OK, "step %d: %s", s, fb_engine_message(e));
        fb_engine_outputs(e, y);
        for (int i = 0; i < nout; i++) {
            double ref = yref[s * nout + i], d = fabs(y[i] - ref) / fmax(fabs(ref), 1.0);
            if (d > worst) worst = d;
        }
    }
    CHECK(worst <= tol, "march differs from the library's by %g (relative)", worst);
    printf("march: %d steps, worst relative difference %.3g\n", steps, worst);

    /* state: save, continue, restore, continue again: bit-identical */
    size_t sz = fb_engine_state_size(e);
    unsigned char *st = malloc(sz), *bad = malloc(sz);
    CHECK(fb_engine_get_state(e, st, sz) == FB_OK, "get_state");
    for (int s = 0; s < 5; s++) fb_engine_step(e, dt, 0);
    fb_engine_outputs(e, y);
    CHECK(fb_engine_set_state(e, st, sz) == FB_OK, "set_state: %s", fb_engine_message(e));
    for (int s = 0; s < 5; s++) fb_engine_step(e, dt, 0);
    fb_engine_outputs(e, y2);
    CHECK(memcmp(y, y2, sizeof(double) * (size_t)nout) == 0, "restored run is not bit-identical");
    fb_engine *e2 = fb_engine_create(img, len, msg);
    CHECK(e2 && fb_engine_set_state(e2, st, sz) == FB_OK, "set_state into a new engine");
    if (e2) {
        for (int s = 0; s < 5; s++) fb_engine_step(e2, dt, 0);
        fb_engine_outputs(e2, y2);
        CHECK(memcmp(y, y2, sizeof(double) * (size_t)nout) == 0, "restored run (new engine) is not bit-identical");
        fb_engine_free(e2);
    }
    /* bad states */
    CHECK(fb_engine_set_state(e, st, sz - 1) == FB_ERR_STATE, "truncated state accepted");
    CHECK(fb_engine_set_state(e, st, 10) == FB_ERR_STATE, "short state accepted");
    CHECK(fb_engine_set_state(e, NULL, 0) == FB_ERR_STATE, "NULL state accepted");
    for (size_t i = 0; i < sz; i++) bad[i] = (unsigned char)(i * 131u + 7u);
    CHECK(fb_engine_set_state(e, bad, sz) == FB_ERR_STATE, "garbage state accepted");
    memcpy(bad, st, sz);
    bad[sz / 2] ^= 0x10;
    CHECK(fb_engine_set_state(e, bad, sz) == FB_ERR_STATE, "corrupted state accepted");
    CHECK(strlen(fb_engine_message(e)) > 0, "no message for a bad state");
    CHECK(fb_engine_step(e, dt, 0) == FB_OK, "step after bad states: %s", fb_engine_message(e));

    /* non-finite inputs */
    double t_before = fb_engine_time(e);
    CHECK(fb_engine_set_input(e, 0, NAN) == FB_ERR_INPUT, "NaN input accepted");
    CHECK(strstr(fb_engine_message(e), "not finite") != NULL, "message: %s", fb_engine_message(e));
    CHECK(fb_engine_set_input(e, 0, INFINITY) == FB_ERR_INPUT, "infinite input accepted");
    CHECK(fb_engine_set_input(e, -1, 0.0) == FB_ERR_INPUT, "input -1 accepted");
    CHECK(fb_engine_step(e, NAN, 0) == FB_ERR_INPUT, "NaN step accepted");
    CHECK(fb_engine_step(e, -1.0, 0) == FB_ERR_INPUT, "negative step accepted");
    CHECK(fb_engine_set_option(e, "tol", NAN) == FB_ERR_INPUT, "NaN option accepted");
    CHECK(fb_engine_set_option(e, "nope", 1.0) == FB_ERR_INPUT, "unknown option accepted");
    CHECK(fb_engine_time(e) == t_before, "time moved");
    CHECK(fb_engine_step(e, dt, 0) == FB_OK, "step after refused inputs: %s", fb_engine_message(e));
    CHECK(finite_all(fb_engine_x(e), n), "non-finite state after refused inputs");
    CHECK(fb_engine_outputs(e, y) == FB_OK && finite_all(y, nout), "non-finite outputs");

    /* a step that cannot converge: halved max_halvings times, then FB_ERR_NEWTON */
    long before[5], after[5];
    fb_engine_stats(e, before);
    fb_engine_set_option(e, "tol", 1e-300);
    fb_engine_set_option(e, "max_iter", 1);
    fb_engine_set_option(e, "max_halvings", 2);
    t_before = fb_engine_time(e);
    int rc = fb_engine_step(e, dt, 0);
    fb_engine_stats(e, after);
    CHECK(rc == FB_ERR_NEWTON, "failing step returned %d", rc);
    CHECK(strstr(fb_engine_message(e), "after 2 halvings") != NULL, "message: %s", fb_engine_message(e));
    CHECK(after[4] - before[4] == 3, "%ld rejected attempts, expected 3", after[4] - before[4]);
    CHECK(fb_engine_time(e) == t_before, "time moved on a failed step");
    CHECK(finite_all(fb_engine_x(e), n), "non-finite state after a failed step");
    printf("failing step: %s\n", fb_engine_message(e));
    fb_engine_set_option(e, "tol", 1e-6);
    fb_engine_set_option(e, "max_iter", 10);
    fb_engine_set_option(e, "max_halvings", 6);
    CHECK(fb_engine_step(e, dt, 1) == FB_OK, "step after the failure: %s", fb_engine_message(e));

    /* a truncated image */
    fb_engine *t = fb_engine_create(img, len / 2, msg);
    CHECK(t == NULL && strlen(msg) > 0, "truncated image accepted");
    fb_engine_free(t);
    CHECK(fb_engine_create(NULL, 0, NULL) == NULL, "NULL image accepted");

    fb_engine_free(e);
    free(y);
    free(y2);
    free(st);
    free(bad);
    free(img);
    fb_data_free(&ex);
    printf("engine_check: %d failures\n", failures);
    return failures ? 1 : 0;
}
