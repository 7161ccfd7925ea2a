/* pencil.c under AddressSanitizer and UBSan (tests/engine/test_pencil.py): the searches of a
 * pencil read from a file (its pattern, values, scales and the shifts and targets), printed as
 * "root <re> <im>" for the test to compare with the optimised library's, then every error path;
 * "errors ok" when each returns its code.  Exit 1 on the first unexpected result. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pencil.h"

#define CHECK(cond, what)                                   \
    do {                                                    \
        if (!(cond)) {                                      \
            fprintf(stderr, "pencil_check: %s\n", what);    \
            return 1;                                       \
        }                                                   \
    } while (0)

static int read_ints(FILE *f, int *a, int n)
{
    int i;
    for (i = 0; i < n; i++) {
        if (fscanf(f, "%d", a + i) != 1) return 1;
    }
    return 0;
}

static int read_doubles(FILE *f, double *a, int n)
{
    int i;
    for (i = 0; i < n; i++) {
        if (fscanf(f, "%lf", a + i) != 1) return 1;
    }
    return 0;
}

static int error_paths(void)
{
    int cp[3] = {0, 1, 2}, bad_cp[3] = {0, 2, 2}, ri[2] = {0, 1}, bad_ri[2] = {1, 0}, perm[2] = {0, 1}, bad_perm[2] = {1, 1}, count = 0;
    double jd[2] = {1.0, 0.0}, md[2] = {0.0, 0.0}, x[4] = {1.0, 0.0, 1.0, 0.0}, v0[4] = {1.0, 0.0, 1.0, 0.0};
    double lam[8], vec[32], res[8], nan_jd[2];
    char msg[FB_MSG_LEN];
    fb_pencil *p = NULL;
    int k;
    CHECK(fb_pencil_create(0, cp, ri, perm, 10, 1, &p, msg) == FB_ERR_INPUT && !p, "n = 0 accepted");
    CHECK(fb_pencil_create(2, bad_cp, bad_ri, perm, 10, 1, &p, msg) == FB_ERR_INPUT, "rows out of order accepted");
    CHECK(fb_pencil_create(2, cp, ri, bad_perm, 10, 1, &p, msg) == FB_ERR_INPUT, "a bad permutation accepted");
    CHECK(fb_pencil_create(2, cp, ri, perm, 3, 1, &p, msg) == FB_ERR_INPUT, "too small a capacity accepted");
    CHECK(fb_pencil_create(2, cp, ri, perm, 10, 0, &p, msg) == FB_ERR_INPUT, "no slot accepted");
    CHECK(fb_pencil_create(2, cp, ri, perm, 10, 2, NULL, msg) == FB_ERR_INPUT, "a NULL handle accepted");
    CHECK(fb_pencil_create(2, cp, ri, perm, 10, 2, &p, NULL) == FB_OK, "a diagonal pattern refused");
    CHECK(fb_pencil_solve(p, x) == FB_ERR_STATE, "a solve without a factor");
    CHECK(fb_pencil_det_sign(p) == 0 && fb_pencil_fill(p) == 0, "a sign without a factor");
    CHECK(fb_pencil_factor(p, jd, md, 0.0, 0.0) == FB_ERR_SINGULAR, "a zero column factorised");
    CHECK(fb_pencil_solve(p, x) == FB_ERR_STATE, "a solve after a failed factor");
    nan_jd[0] = 1.0;
    nan_jd[1] = nan("");
    CHECK(fb_pencil_factor(p, nan_jd, md, 0.0, 0.0) == FB_ERR_NONFINITE, "a NaN value factorised");
    jd[1] = -2.0;
    CHECK(fb_pencil_factor(p, jd, md, 0.0, HUGE_VAL) == FB_ERR_NONFINITE, "an infinite shift factorised");
    CHECK(fb_pencil_factor(p, jd, md, 0.0, 0.0) == FB_OK, "a regular diagonal refused");
    CHECK(fb_pencil_det_sign(p) == -1, "det sign of diag(1, -2)");
    CHECK(fb_pencil_solve(p, x) == FB_OK && x[0] == 1.0 && x[2] == -0.5, "diag(1, -2) solved");
    CHECK(fb_pencil_search(p, jd, md, jd, jd, 1.0, 1.0, 0.0, 0.0, v0, 1, 3, 0, 0.0, 0.0, lam, vec, res, &count) ==
              FB_ERR_INPUT, "a Krylov dimension of n accepted");
    CHECK(fb_pencil_residual(p, jd, md, jd, jd, 1.0, 1.0, lam, vec, -1, res) == FB_ERR_INPUT, "k < 0 accepted");
    fb_pencil_free(p);
    fb_pencil_free(NULL);
    for (k = 0; k < 50; k++) { /* creation and destruction leak nothing */
        CHECK(fb_pencil_create(2, cp, ri, perm, 10, 12, &p, msg) == FB_OK, "create in a loop");
        fb_pencil_free(p);
    }
    return 0;
}

int main(int argc, char **argv)
{
    FILE *f;
    int n, nnz, ns, i, rc = 1, count;
    int *cp = NULL, *ri = NULL, *perm = NULL;
    double *jd = NULL, *md = NULL, *xs = NULL, *rs = NULL, *v0 = NULL, *lam = NULL, *vec = NULL, *res = NULL;
    double nj, nm;
    char msg[FB_MSG_LEN];
    fb_pencil *p = NULL, *small = NULL;
    if (argc != 2 || !(f = fopen(argv[1], "r"))) return 2;
    if (fscanf(f, "%d %d %d", &n, &nnz, &ns) != 3 || n < 4 || nnz < n) goto done;
    cp = malloc((size_t)(n + 1) * sizeof(int));
    ri = malloc((size_t)nnz * sizeof(int));
    perm = malloc((size_t)n * sizeof(int));
    jd = malloc((size_t)nnz * sizeof(double));
    md = malloc((size_t)nnz * sizeof(double));
    xs = malloc((size_t)n * sizeof(double));
    rs = malloc((size_t)n * sizeof(double));
    v0 = malloc(2 * (size_t)n * sizeof(double));
    lam = malloc(2 * FB_PENCIL_MAX_DIM * sizeof(double));
    vec = malloc(2 * FB_PENCIL_MAX_DIM * (size_t)n * sizeof(double));
    res = malloc(FB_PENCIL_MAX_DIM * sizeof(double));
    if (!cp || !ri || !perm || !jd || !md || !xs || !rs || !v0 || !lam || !vec || !res) goto done;
    if (read_ints(f, cp, n + 1) || read_ints(f, ri, nnz) || read_ints(f, perm, n) || read_doubles(f, jd, nnz) ||
        read_doubles(f, md, nnz) || read_doubles(f, xs, n) || read_doubles(f, rs, n) ||
        fscanf(f, "%lf %lf", &nj, &nm) != 2)
        goto done;
    if (fb_pencil_create(n, cp, ri, perm, nnz + n, 1, &small, msg) != FB_OK) goto done;
    if (fb_pencil_factor(small, jd, md, 3.0, 4.0) != FB_ERR_MEMORY) {
        fprintf(stderr, "pencil_check: the least capacity held the fill\n");
        goto done;
    }
    if (fb_pencil_create(n, cp, ri, perm, 3 * nnz + 2 * n, 4, &p, msg) != FB_OK) {
        fprintf(stderr, "pencil_check: %s\n", msg);
        goto done;
    }
    for (i = 0; i < 2 * n; i++) v0[i] = i % 2 ? 0.0 : 1.0;
    for (i = 0; i < ns; i++) {
        double sr, si, tr, ti;
        if (fscanf(f, "%lf %lf %lf %lf", &sr, &si, &tr, &ti) != 4) goto done;
        if (fb_pencil_search(p, jd, md, xs, rs, nj, nm, sr, si, v0, si == 0.0, 10, 1, tr, ti, lam, vec, res, &count) !=
                FB_OK ||
            count < 1) {
            fprintf(stderr, "pencil_check: search %d failed\n", i);
            goto done;
        }
        printf("root %.17g %.17g %.3g\n", lam[0], lam[1], res[0]);
        /* the same without the early stop: the full Krylov space, every pair */
        if (fb_pencil_search(p, jd, md, xs, rs, nj, nm, sr, si, v0, 0, 10, 0, 0.0, 0.0, lam, vec, res, &count) !=
                FB_OK ||
            count < 1)
            goto done;
        if (fb_pencil_residual(p, jd, md, xs, rs, nj, nm, lam, vec, 1, res) != FB_OK) goto done;
    }
    if (fb_pencil_factor(p, jd, md, 0.0, 0.0) != FB_OK || fb_pencil_det_sign(p) == 0) goto done;
    if (error_paths()) goto done;
    printf("errors ok\n");
    rc = 0;
done:
    if (rc) fprintf(stderr, "pencil_check: failed\n");
    fb_pencil_free(p);
    fb_pencil_free(small);
    free(cp);
    free(ri);
    free(perm);
    free(jd);
    free(md);
    free(xs);
    free(rs);
    free(v0);
    free(lam);
    free(vec);
    free(res);
    fclose(f);
    return rc;
}
