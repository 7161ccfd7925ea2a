/* The maneuver trim (fb_engine_trim_maneuver, trim.c) under AddressSanitizer and UBSan (run by
 * tests/engine/test_trim_maneuvers_c.py).
 *
 * usage: trim_check MODEL.fbm EXPECTED.fbm
 *   MODEL.fbm     an engine image with its "trim.*" arrays (flexbeam.engine.trim_data)
 *   EXPECTED.fbm  "cases" (k x 8): U, rho, gamma, bank, load factor, sideslip, turn at sideslip,
 *                 expected to succeed (1) or fail (0); "reports" (k x 20): the reports the Python
 *                 binding of the optimised library gave (zero rows for the failures); "tol"
 * Checks, for every case: the trim succeeds or fails as expected (a failure with a message and
 * the engine unchanged), its report equals the expected one (relative tol), ten steps of 0.01 s
 * after it are finite; then back to the build-time start.  Prints "trim_check: 0 failures".
 */
#include "fb_data.h"
#include "fb_dae.h"
#include "fb_engine.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "host_util.h"

int main(int argc, char **argv)
{
    if (argc < 3) {
        printf("usage: trim_check MODEL.fbm EXPECTED.fbm\n");
        return 2;
    }
    size_t len;
    unsigned char *img;
    char msg[FB_MSG_LEN];
    fb_data ex;
    if (read_inputs(argv, &img, &len, &ex)) return 2;
    const fb_entry *ce = fb_data_get(&ex, "cases");
    double tol;
    if (!ce || ce->ndim != 2 || ce->shape[1] != 8 || fb_data_scalar(&ex, "tol", &tol, msg)) {
        printf("bad expected file\n");
        free(img);
        fb_data_free(&ex);
        return 2;
    }
    int k = (int)ce->shape[0];
    const double *cases = fb_data_f64(&ex, "cases", 8 * (int64_t)k, msg);
    const double *reports = fb_data_f64(&ex, "reports", (int64_t)k * FB_TRIM_REPORT_LEN, msg);
    fb_engine *e = NULL;
    const int created = fb_engine_create(img, len, &e, msg);
    CHECK(created == FB_OK && e != NULL && cases && reports, "engine or expected data: %s", msg);
    if (!e || !cases || !reports) {
        free(img);
        fb_data_free(&ex);
        printf("trim_check: %d failures\n", failures);
        return 1;
    }
    CHECK(fb_engine_can_trim(e), "the image has no trim arrays");
    int no = fb_engine_n_outputs(e);
    double *y = malloc(sizeof(double) * (size_t)(no > 0 ? no : 1));
    double before[FB_TRIM_REPORT_LEN], rep[FB_TRIM_REPORT_LEN];
    for (int c = 0; c < k; c++) {
        const double *p = cases + 8 * c, *want = reports + (size_t)c * FB_TRIM_REPORT_LEN;
        CHECK(fb_engine_trim_report(e, before) == FB_OK, "case %d: no report before", c);
        int rc = fb_engine_trim_maneuver(e, p[0], p[1], p[2], p[3], p[4], p[5], p[6], rep);
        if (p[7] == 0.0) {
            CHECK(rc != 0 && strlen(fb_engine_message(e)) > 20, "case %d should fail with a reason", c);
            double after[FB_TRIM_REPORT_LEN];
            CHECK(fb_engine_trim_report(e, after) == FB_OK, "case %d: no report after", c);
            CHECK(memcmp(before, after, sizeof before) == 0, "case %d: a failed trim changed the start", c);
            continue;
        }
        CHECK(rc == 0, "case %d failed: %s", c, fb_engine_message(e));
        if (rc) continue;
        for (int i = 0; i < FB_TRIM_REPORT_LEN; i++) {
            if (i == 7 || i == 8 || i == 9) continue; /* residual, iterations, steps */
            double d = fabs(rep[i] - want[i]), s = fabs(want[i]) > 1e-6 ? fabs(want[i]) : 1e-6;
            CHECK(d <= tol * s, "case %d report[%d] = %.17g, expected %.17g", c, i, rep[i], want[i]);
        }
        for (int s = 0; s < 10; s++) CHECK(fb_engine_step(e, 0.01, 0) == 0, "case %d step %d: %s", c, s,
                                           fb_engine_message(e));
        CHECK(fb_engine_outputs(e, y) == 0, "case %d outputs", c);
        for (int i = 0; i < no; i++) CHECK(isfinite(y[i]), "case %d output %d not finite", c, i);
    }
    CHECK(fb_engine_start_reset(e) == 0, "start reset");
    free(y);
    fb_engine_free(e);
    free(img);
    fb_data_free(&ex);
    printf("trim_check: %d failures\n", failures);
    return failures ? 1 : 0;
}
