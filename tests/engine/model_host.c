/* Test program for fmu_src/engine/model.c, compiled with sanitizers by tests/engine/test_model.py.
 *
 *   model_host MODEL_FILE CASE_FILE OUT_FILE LOOPS
 *
 * MODEL_FILE: model data (flexbeam.engine.model_data.write_model); CASE_FILE: a data file with
 * "test.x" and "test.u".  Creates, evaluates (f, dR/dx, E(u) through the fb_dae) and destroys
 * the model LOOPS times, checks every repetition gives the same bytes, and writes f, the
 * Jacobian values and the E values (float64) to OUT_FILE.  It also feeds the reader and the
 * model damaged data (truncated image, wrong version, missing array) and expects error codes
 * and messages.  Exit status 0 on success.
 */
#include "fb_data.h"
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define HOST_UTIL_NO_CHECK
#include "host_util.h"

static int damaged(const unsigned char *img, size_t len)
{
    char msg[FB_MSG_LEN];
    fb_data d;
    /* truncated image: the reader refuses it */
    int rc = fb_data_parse(img, len / 2, &d, msg);
    if (rc != FB_ERR_DATA || !msg[0]) {
        fprintf(stderr, "truncated image accepted (rc %d)\n", rc);
        return 1;
    }
    /* wrong file version */
    unsigned char *copy = malloc(len);
    if (!copy) return 1;
    memcpy(copy, img, len);
    copy[8] = 99;
    rc = fb_data_parse(copy, len, &d, msg);
    free(copy);
    if (rc != FB_ERR_DATA || !strstr(msg, "version")) {
        fprintf(stderr, "wrong version accepted (rc %d: %s)\n", rc, msg);
        return 1;
    }
    /* an in-memory table without the pattern: the model refuses it */
    if (fb_data_parse(img, len, &d, msg) != FB_OK) return 1;
    fb_entry *e = (fb_entry *)fb_data_get(&d, "pattern.slot");
    if (!e) return 1;
    strcpy(e->name, "pattern.renamed");
    fb_model *m = NULL;
    rc = fb_model_open(&d, &m, msg);
    if (rc != FB_ERR_DATA || m || !strstr(msg, "pattern.slot")) {
        fprintf(stderr, "model without pattern.slot accepted (rc %d: %s)\n", rc, msg);
        fb_model_free(m);
        fb_data_free(&d);
        return 1;
    }
    strcpy(e->name, "pattern.slot");
    /* wrong model format */
    e = (fb_entry *)fb_data_get(&d, "sys.format");
    int32_t bad = 7;
    const void *keep = e->data;
    e->data = &bad;
    rc = fb_model_open(&d, &m, msg);
    e->data = keep;
    fb_data_free(&d);
    if (rc != FB_ERR_DATA || m || !strstr(msg, "sys.format")) {
        fprintf(stderr, "wrong sys.format accepted (rc %d: %s)\n", rc, msg);
        fb_model_free(m);
        return 1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (argc != 5) {
        fprintf(stderr, "usage: %s MODEL_FILE CASE_FILE OUT_FILE LOOPS\n", argv[0]);
        return 2;
    }
    char msg[FB_MSG_LEN];
    fb_data cs;
    if (fb_data_read(argv[2], &cs, msg) != FB_OK) {
        fprintf(stderr, "%s\n", msg);
        return 1;
    }
    const fb_entry *ex = fb_data_get(&cs, "test.x"), *eu = fb_data_get(&cs, "test.u");
    if (!ex || !eu) {
        fprintf(stderr, "case file lacks test.x / test.u\n");
        return 1;
    }
    int loops = atoi(argv[4]);
    double *first = NULL, *buf = NULL;
    size_t total = 0;
    int status = 0;
    for (int it = 0; it < loops && !status; it++) {
        fb_data d;
        if (fb_data_read(argv[1], &d, msg) != FB_OK) {
            fprintf(stderr, "%s\n", msg);
            status = 1;
            break;
        }
        fb_model *m = fb_model_create(&d, msg);
        fb_data_free(&d); /* the model keeps its own copies */
        if (!m) {
            fprintf(stderr, "create: %s\n", msg);
            status = 1;
            break;
        }
        fb_dae *dae = fb_model_dae(m);
        if (dae->n != ex->size || dae->nu != eu->size) {
            fprintf(stderr, "sizes: n %d vs %lld, nu %d vs %lld\n", dae->n, (long long)ex->size, dae->nu,
                    (long long)eu->size);
            fb_model_free(m);
            status = 1;
            break;
        }
        size_t need = (size_t)dae->n + 2 * (size_t)dae->nnz;
        if (!buf) {
            total = need;
            buf = malloc(total * sizeof *buf);
            first = malloc(total * sizeof *first);
            if (!buf || !first) status = 1;
        }
        if (!status) {
            const double *x = ex->data, *u = eu->data;
            int rc = dae->f(dae->ctx, x, u, buf);
            if (!rc) rc = dae->jac(dae->ctx, x, u, buf + dae->n);
            if (!rc) rc = dae->rate(dae->ctx, u, buf + dae->n + dae->nnz);
            if (!rc) rc = dae->f(dae->ctx, x, u, buf); /* scratch reuse gives the same result */
            if (rc) {
                fprintf(stderr, "evaluation failed (%d): %s\n", rc, fb_model_message(m));
                status = 1;
            } else if (it == 0) {
                memcpy(first, buf, total * sizeof *buf);
            } else if (memcmp(first, buf, total * sizeof *buf) != 0) {
                fprintf(stderr, "repetition %d differs\n", it);
                status = 1;
            }
            /* a non-finite input is refused */
            double *u2 = malloc((size_t)dae->nu * sizeof *u2);
            if (u2) {
                memcpy(u2, u, (size_t)dae->nu * sizeof *u2);
                u2[0] = NAN;
                if (dae->f(dae->ctx, x, u2, buf) != FB_ERR_INPUT || !fb_model_message(m)[0]) {
                    fprintf(stderr, "NaN input accepted\n");
                    status = 1;
                }
                free(u2);
            }
        }
        fb_model_free(m);
    }
    if (!status) {
        size_t len = 0;
        unsigned char *img = slurp(argv[1], &len);
        status = img ? damaged(img, len) : 1;
        free(img);
    }
    if (!status) {
        FILE *f = fopen(argv[3], "wb");
        if (!f || fwrite(first, sizeof *first, total, f) != total) status = 1;
        if (f) fclose(f);
    }
    free(first);
    free(buf);
    fb_data_free(&cs);
    return status;
}
