/* Shifted sparse LU of a pencil, shift-and-invert Arnoldi steps and backward errors.  See
 * pencil.h. */
#include "pencil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lu.h"

/* Factors of P A = L U, A = J - s M with its columns in pattern order: column k of L starts with
 * its pivot (value 1), column k of U ends with its diagonal, U's other rows ascending.  Rows of
 * both are pivot positions once the factor is complete. */
typedef struct {
    int *lp, *li, *up, *ui;
    double *lx, *ux;   /* complex, interleaved */
    int *pinv;         /* pivot position of original row i (-1: not yet) */
    int ordered;       /* pattern and pivot order held: refactorise on them */
    int row_sign;      /* parity of the row order */
    double s_re, s_im; /* the shift of the last factorisation in this slot */
    long stamp;        /* when it was last used */
} factor_t;

struct fb_pencil {
    int n, nnz, cap, nslots;
    int *colptr, *rowidx, *perm; /* the pattern in factorisation order, copied */
    int perm_sign;               /* parity of perm */
    factor_t *slot;
    int cur;                     /* slot of the factor held (-1: none) */
    int real, det_sign;
    int *stack, *next, *mark, *reach;
    double *x, *w;               /* complex work vectors */
    double *R, *H;               /* a search's Krylov basis ((FB_PENCIL_MAX_DIM + 1) x n) and Hessenberg matrix */
    double *T, *Z, *Y, *th;      /* the small eigenproblem: Schur form, its vectors, eigenvectors, values */
    double *est, *col;           /* a search's error estimates, one vector */
    long clock, full, refactored;
};

/* |a + i b| without hypot (whose glibc symbol is newer than the engine may use: fb_base.h), scaled
 * against overflow. */
static double mod(double a, double b)
{
    double x = fabs(a), y = fabs(b), big = x > y ? x : y, r;
    if (big == 0.0 || !isfinite(big)) return big;
    x /= big;
    y /= big;
    r = big * sqrt(x * x + y * y);
    return r;
}

static void set_msg(char *msg, const char *text)
{
    if (msg) snprintf(msg, FB_MSG_LEN, "%s", text);
}

/* +1 for an even permutation, -1 for an odd one (n minus the number of cycles); seen[n] work. */
static int parity(int n, const int *perm, int *seen)
{
    int i, cycles = 0;
    memset(seen, 0, (size_t)n * sizeof *seen);
    for (i = 0; i < n; i++) {
        int k = i;
        if (seen[i]) continue;
        cycles++;
        while (!seen[k]) {
            seen[k] = 1;
            k = perm[k];
        }
    }
    return (n - cycles) % 2 ? -1 : 1;
}

static void free_factor(factor_t *f)
{
    free(f->lp);
    free(f->li);
    free(f->up);
    free(f->ui);
    free(f->lx);
    free(f->ux);
    free(f->pinv);
}

static int alloc_factor(factor_t *f, size_t n, size_t cap)
{
    f->lp = malloc((n + 1) * sizeof(int));
    f->up = malloc((n + 1) * sizeof(int));
    f->li = malloc(cap * sizeof(int));
    f->ui = malloc(cap * sizeof(int));
    f->lx = malloc(2 * cap * sizeof(double));
    f->ux = malloc(2 * cap * sizeof(double));
    f->pinv = malloc(n * sizeof(int));
    return f->lp && f->up && f->li && f->ui && f->lx && f->ux && f->pinv;
}

void fb_pencil_free(fb_pencil *p)
{
    int s;
    if (!p) return;
    if (p->slot) {
        for (s = 0; s < p->nslots; s++) free_factor(&p->slot[s]);
    }
    free(p->slot);
    free(p->colptr);
    free(p->rowidx);
    free(p->perm);
    free(p->stack);
    free(p->next);
    free(p->mark);
    free(p->reach);
    free(p->x);
    free(p->w);
    free(p->R);
    free(p->H);
    free(p->T);
    free(p->Z);
    free(p->Y);
    free(p->th);
    free(p->est);
    free(p->col);
    free(p);
}

int fb_pencil_create(int n, const int *colptr, const int *rowidx, const int *perm, int capacity, int slots,
                     fb_pencil **out, char *msg)
{
    fb_pencil *p;
    int j, nnz, ok, rc;
    size_t sn;
    if (!out) return FB_ERR_INPUT;
    *out = NULL;
    if (!perm) {
        set_msg(msg, "pencil: no column order (perm is NULL)");
        return FB_ERR_INPUT;
    }
    rc = fb_csc_check(n, colptr, rowidx, "pencil", msg);
    if (rc != FB_OK) return rc;
    nnz = colptr[n];
    if (capacity < nnz + n || capacity > (1 << 28) || slots < 1 || slots > 64) {
        set_msg(msg, "pencil: the factors' capacity must be at least the pattern's non-zeros plus n (and below "
                     "2^28), the slots 1 to 64");
        return FB_ERR_INPUT;
    }
    p = calloc(1, sizeof *p);
    if (!p) {
        set_msg(msg, "pencil: out of memory");
        return FB_ERR_MEMORY;
    }
    sn = (size_t)n;
    p->n = n;
    p->nnz = nnz;
    p->cap = capacity;
    p->cur = -1;
    p->colptr = malloc((sn + 1) * sizeof(int));
    p->rowidx = malloc((size_t)(nnz > 0 ? nnz : 1) * sizeof(int));
    p->perm = malloc(sn * sizeof(int));
    p->stack = malloc(sn * sizeof(int));
    p->next = malloc(sn * sizeof(int));
    p->mark = calloc(sn, sizeof(int));
    p->reach = malloc(sn * sizeof(int));
    p->x = calloc(2 * sn, sizeof(double));
    p->w = calloc(2 * sn, sizeof(double));
    p->slot = calloc((size_t)slots, sizeof(factor_t));
    {
        size_t d = FB_PENCIL_MAX_DIM;
        p->R = malloc(2 * (d + 1) * sn * sizeof(double));
        p->H = malloc(2 * (d + 1) * d * sizeof(double));
        p->T = malloc(2 * d * d * sizeof(double));
        p->Z = malloc(2 * d * d * sizeof(double));
        p->Y = malloc(2 * d * d * sizeof(double));
        p->th = malloc(2 * d * sizeof(double));
        p->est = malloc(d * sizeof(double));
        p->col = malloc(2 * sn * sizeof(double));
    }
    ok = p->colptr && p->rowidx && p->perm && p->stack && p->next && p->mark && p->reach && p->x && p->w && p->slot &&
         p->R && p->H && p->T && p->Z && p->Y && p->th && p->est && p->col;
    if (p->slot) {
        p->nslots = slots;
        for (j = 0; ok && j < slots; j++) ok = alloc_factor(&p->slot[j], sn, (size_t)capacity);
    }
    if (!ok) {
        fb_pencil_free(p);
        set_msg(msg, "pencil: out of memory");
        return FB_ERR_MEMORY;
    }
    memcpy(p->colptr, colptr, (sn + 1) * sizeof(int));
    memcpy(p->rowidx, rowidx, (size_t)nnz * sizeof(int));
    for (j = 0; j < n; j++) {
        if (perm[j] < 0 || perm[j] >= n || p->mark[perm[j]]) {
            fb_pencil_free(p);
            set_msg(msg, "pencil: perm is not a permutation of 0..n-1");
            return FB_ERR_INPUT;
        }
        p->mark[perm[j]] = 1;
        p->perm[j] = perm[j];
    }
    p->perm_sign = parity(n, p->perm, p->mark);
    memset(p->mark, 0, sn * sizeof(int));
    *out = p;
    return FB_OK;
}

/* The rows of column k's non-zeros in L \ A(:, k), in topological order: reach[top..n-1].
 * Depth-first search from each row of A(:, k) through the columns of L already computed (the
 * children of row i, pivot of column pinv[i], are the other rows of that column); mark[] holds
 * k + 1 for the rows visited for column k, so it is cleared once per factorisation. */
static int column_reach(fb_pencil *p, const factor_t *f, int k)
{
    int n = p->n, top = n, q;
    for (q = p->colptr[k]; q < p->colptr[k + 1]; q++) {
        int start = p->rowidx[q], depth = 0;
        if (p->mark[start] == k + 1) continue;
        p->stack[0] = start;
        p->mark[start] = k + 1;
        p->next[0] = f->pinv[start] < 0 ? -1 : f->lp[f->pinv[start]] + 1;
        while (depth >= 0) {
            int i = p->stack[depth], c = f->pinv[i], pushed = 0;
            if (c >= 0) {
                int end = f->lp[c + 1];
                while (p->next[depth] < end) {
                    int child = f->li[p->next[depth]++];
                    if (p->mark[child] != k + 1) {
                        p->mark[child] = k + 1;
                        depth++;
                        p->stack[depth] = child;
                        p->next[depth] = f->pinv[child] < 0 ? -1 : f->lp[f->pinv[child]] + 1;
                        pushed = 1;
                        break;
                    }
                }
            }
            if (!pushed) { /* every child done: post-order */
                p->reach[--top] = i;
                depth--;
            }
        }
    }
    return top;
}

/* The factorisation with a pivot search ([GP88]): each column's pattern from
 * column_reach, the numeric triangular solve in topological order, the pivot the largest
 * modulus among the rows not yet pivotal.  FB_OK, FB_ERR_SINGULAR or FB_ERR_MEMORY. */
static int factor_full(fb_pencil *p, factor_t *f, const double *jd, const double *md, double s_re, double s_im)
{
    int n = p->n, k, q, t, nl = 0, nu = 0;
    double *x = p->x;
    f->ordered = 0;
    for (k = 0; k < n; k++) {
        f->pinv[k] = -1;
        p->mark[k] = 0;
    }
    for (k = 0; k < n; k++) {
        int top, piv = -1;
        double best = -1.0, pr, pi, den, ir, ii;
        f->lp[k] = nl;
        f->up[k] = nu;
        top = column_reach(p, f, k);
        if (nl + (n - top) > p->cap || nu + (n - top) > p->cap) return FB_ERR_MEMORY;
        for (t = top; t < n; t++) x[2 * p->reach[t]] = x[2 * p->reach[t] + 1] = 0.0;
        for (q = p->colptr[k]; q < p->colptr[k + 1]; q++) {
            int i = p->rowidx[q];
            x[2 * i] = jd[q] - s_re * md[q];
            x[2 * i + 1] = -s_im * md[q];
        }
        for (t = top; t < n; t++) { /* x = L \ x */
            int i = p->reach[t], c = f->pinv[i], r;
            double xr, xi;
            if (c < 0) continue;
            xr = x[2 * i];
            xi = x[2 * i + 1];
            for (r = f->lp[c] + 1; r < f->lp[c + 1]; r++) {
                int row = f->li[r];
                double lr = f->lx[2 * r], li = f->lx[2 * r + 1];
                x[2 * row] -= lr * xr - li * xi;
                x[2 * row + 1] -= lr * xi + li * xr;
            }
        }
        for (t = top; t < n; t++) { /* U above the diagonal; the pivot among the rest */
            int i = p->reach[t];
            double m2 = x[2 * i] * x[2 * i] + x[2 * i + 1] * x[2 * i + 1];
            if (f->pinv[i] >= 0) {
                f->ui[nu] = f->pinv[i];
                f->ux[2 * nu] = x[2 * i];
                f->ux[2 * nu + 1] = x[2 * i + 1];
                nu++;
            } else if (m2 > best) {
                best = m2;
                piv = i;
            }
        }
        if (piv < 0 || !(best > 0.0)) return FB_ERR_SINGULAR;
        pr = x[2 * piv];
        pi = x[2 * piv + 1];
        f->ui[nu] = k;
        f->ux[2 * nu] = pr;
        f->ux[2 * nu + 1] = pi;
        nu++;
        f->pinv[piv] = k;
        den = pr * pr + pi * pi;
        ir = pr / den; /* 1 / pivot */
        ii = -pi / den;
        f->li[nl] = piv;
        f->lx[2 * nl] = 1.0;
        f->lx[2 * nl + 1] = 0.0;
        nl++;
        for (t = top; t < n; t++) {
            int i = p->reach[t];
            double xr, xi;
            if (f->pinv[i] >= 0) continue;
            xr = x[2 * i];
            xi = x[2 * i + 1];
            f->li[nl] = i;
            f->lx[2 * nl] = xr * ir - xi * ii;
            f->lx[2 * nl + 1] = xr * ii + xi * ir;
            nl++;
        }
    }
    f->lp[n] = nl;
    f->up[n] = nu;
    for (q = 0; q < nl; q++) f->li[q] = f->pinv[f->li[q]];
    for (k = 0; k < n; k++) { /* U's rows ascending above the diagonal: refactor()'s order */
        int a, b, end = f->up[k + 1] - 1;
        for (a = f->up[k] + 1; a < end; a++) {
            int r = f->ui[a];
            double vr = f->ux[2 * a], vi = f->ux[2 * a + 1];
            for (b = a - 1; b >= f->up[k] && f->ui[b] > r; b--) {
                f->ui[b + 1] = f->ui[b];
                f->ux[2 * (b + 1)] = f->ux[2 * b];
                f->ux[2 * (b + 1) + 1] = f->ux[2 * b + 1];
            }
            f->ui[b + 1] = r;
            f->ux[2 * (b + 1)] = vr;
            f->ux[2 * (b + 1) + 1] = vi;
        }
    }
    f->row_sign = parity(n, f->pinv, p->mark);
    memset(p->mark, 0, (size_t)n * sizeof(int));
    f->ordered = 1;
    p->full++;
    return FB_OK;
}

/* A refactorisation on a slot's pattern and pivot order gives way to a new pivot search when a
 * pivot falls below this fraction of its column's largest candidate (threshold partial
 * pivoting: the factors' growth stays bounded as with the search). */
#define PIVOT_THRESHOLD 0.1

/* The factorisation on the held pattern and pivot order, without a search: column k of P A
 * eliminated by the columns of L in U(:, k)'s rows, ascending.  Returns 1 (the slot's factor then
 * invalid) when a pivot falls below PIVOT_THRESHOLD of its column, else 0. */
static int refactor(fb_pencil *p, factor_t *f, const double *jd, const double *md, double s_re, double s_im)
{
    int n = p->n, k, q;
    double *x = p->x;
    for (k = 0; k < n; k++) {
        int d = f->up[k + 1] - 1;
        double pr, pi, den, ir, ii, best = 0.0;
        for (q = f->up[k]; q <= d; q++) x[2 * f->ui[q]] = x[2 * f->ui[q] + 1] = 0.0;
        for (q = f->lp[k] + 1; q < f->lp[k + 1]; q++) x[2 * f->li[q]] = x[2 * f->li[q] + 1] = 0.0;
        for (q = p->colptr[k]; q < p->colptr[k + 1]; q++) {
            int i = f->pinv[p->rowidx[q]];
            x[2 * i] = jd[q] - s_re * md[q];
            x[2 * i + 1] = -s_im * md[q];
        }
        for (q = f->up[k]; q < d; q++) {
            int j = f->ui[q], r;
            double xr = x[2 * j], xi = x[2 * j + 1];
            f->ux[2 * q] = xr;
            f->ux[2 * q + 1] = xi;
            for (r = f->lp[j] + 1; r < f->lp[j + 1]; r++) {
                int row = f->li[r];
                double lr = f->lx[2 * r], li = f->lx[2 * r + 1];
                x[2 * row] -= lr * xr - li * xi;
                x[2 * row + 1] -= lr * xi + li * xr;
            }
        }
        pr = x[2 * k];
        pi = x[2 * k + 1];
        den = pr * pr + pi * pi;
        for (q = f->lp[k] + 1; q < f->lp[k + 1]; q++) {
            int i = f->li[q];
            double m2 = x[2 * i] * x[2 * i] + x[2 * i + 1] * x[2 * i + 1];
            if (m2 > best) best = m2;
        }
        if (!(den > 0.0) || den < PIVOT_THRESHOLD * PIVOT_THRESHOLD * best) return 1;
        f->ux[2 * d] = pr;
        f->ux[2 * d + 1] = pi;
        ir = pr / den;
        ii = -pi / den;
        for (q = f->lp[k] + 1; q < f->lp[k + 1]; q++) {
            int i = f->li[q];
            double xr = x[2 * i], xi = x[2 * i + 1];
            f->lx[2 * q] = xr * ir - xi * ii;
            f->lx[2 * q + 1] = xr * ii + xi * ir;
        }
    }
    p->refactored++;
    return 0;
}

int fb_pencil_factor(fb_pencil *p, const double *jd, const double *md, double s_re, double s_im)
{
    int q, s, near = -1, spare = -1, rc;
    double dist = 0.0;
    factor_t *f;
    if (!p || !jd || !md) return FB_ERR_INPUT;
    p->cur = -1;
    if (!isfinite(s_re) || !isfinite(s_im)) return FB_ERR_NONFINITE;
    for (q = 0; q < p->nnz; q++) {
        if (!isfinite(jd[q]) || !isfinite(md[q])) return FB_ERR_NONFINITE;
    }
    /* the slot whose last shift is nearest: its pivot order suits this shift best; a failed
     * refactorisation leaves its pattern and order intact (only values were written) */
    for (s = 0; s < p->nslots; s++) {
        f = &p->slot[s];
        if (!f->ordered) {
            if (spare < 0 || p->slot[spare].ordered) spare = s;
            continue;
        }
        if (spare < 0 || (p->slot[spare].ordered && f->stamp < p->slot[spare].stamp)) spare = s;
        if (near < 0 || mod(s_re - f->s_re, s_im - f->s_im) < dist) {
            near = s;
            dist = mod(s_re - f->s_re, s_im - f->s_im);
        }
    }
    if (near >= 0 && !refactor(p, &p->slot[near], jd, md, s_re, s_im)) {
        s = near;
    } else { /* a pivot search, into an empty slot or the one used least recently */
        s = spare;
        rc = factor_full(p, &p->slot[s], jd, md, s_re, s_im);
        if (rc != FB_OK) return rc;
    }
    f = &p->slot[s];
    f->s_re = s_re;
    f->s_im = s_im;
    f->stamp = ++p->clock;
    p->cur = s;
    p->real = s_im == 0.0;
    p->det_sign = 0;
    if (p->real) {
        int k, neg = 0;
        for (k = 0; k < p->n; k++) neg += f->ux[2 * (f->up[k + 1] - 1)] < 0.0;
        p->det_sign = f->row_sign * p->perm_sign * (neg % 2 ? -1 : 1);
    }
    return FB_OK;
}

int fb_pencil_solve(fb_pencil *p, double *b)
{
    int n, i, j, q;
    double *z;
    const factor_t *f;
    if (!p || !b) return FB_ERR_INPUT;
    if (p->cur < 0) return FB_ERR_STATE;
    f = &p->slot[p->cur];
    n = p->n;
    z = p->x;
    for (i = 0; i < n; i++) {
        z[2 * f->pinv[i]] = b[2 * i];
        z[2 * f->pinv[i] + 1] = b[2 * i + 1];
    }
    for (j = 0; j < n; j++) { /* L z = z, unit diagonal first in each column */
        double zr = z[2 * j], zi = z[2 * j + 1];
        if (zr == 0.0 && zi == 0.0) continue;
        for (q = f->lp[j] + 1; q < f->lp[j + 1]; q++) {
            int r = f->li[q];
            double lr = f->lx[2 * q], li = f->lx[2 * q + 1];
            z[2 * r] -= lr * zr - li * zi;
            z[2 * r + 1] -= lr * zi + li * zr;
        }
    }
    for (j = n - 1; j >= 0; j--) { /* U z = z, diagonal last in each column */
        int d = f->up[j + 1] - 1;
        double dr = f->ux[2 * d], di = f->ux[2 * d + 1], den = dr * dr + di * di;
        double zr = z[2 * j], zi = z[2 * j + 1];
        double yr = (zr * dr + zi * di) / den, yi = (zi * dr - zr * di) / den;
        z[2 * j] = yr;
        z[2 * j + 1] = yi;
        if (yr == 0.0 && yi == 0.0) continue;
        for (q = f->up[j]; q < d; q++) {
            int r = f->ui[q];
            double ur = f->ux[2 * q], ui = f->ux[2 * q + 1];
            z[2 * r] -= ur * yr - ui * yi;
            z[2 * r + 1] -= ur * yi + ui * yr;
        }
    }
    for (j = 0; j < n; j++) { /* column j of the factorised matrix is unknown perm[j] */
        b[2 * p->perm[j]] = z[2 * j];
        b[2 * p->perm[j] + 1] = z[2 * j + 1];
    }
    return FB_OK;
}

/* y += A v for the pattern's values a (real) and v complex in the unknowns' order, scaled by
 * scale[] (NULL: 1). */
static void product(const fb_pencil *p, const double *a, const double *v, const double *scale, double *y)
{
    int k, q;
    for (k = 0; k < p->n; k++) {
        int c = p->perm[k];
        double s = scale ? scale[c] : 1.0, vr = v[2 * c] * s, vi = v[2 * c + 1] * s;
        if (vr == 0.0 && vi == 0.0) continue;
        for (q = p->colptr[k]; q < p->colptr[k + 1]; q++) {
            int row = p->rowidx[q];
            y[2 * row] += a[q] * vr;
            y[2 * row + 1] += a[q] * vi;
        }
    }
}

/* Step j of the Arnoldi iteration of (J - s M)^-1 M in scaled unknowns: with the basis rows
 * R[0..j] (row r at R + 2 n r, orthonormal), w = D^-1 (J - s M)^-1 M D R[j], D = diag(xscale),
 * made orthogonal to them by classical Gram-Schmidt done twice; the coefficients added to column
 * j of H ((dim + 1) x dim, row-major, complex), ||w|| is H(j + 1, j) and R[j + 1] = w / ||w||.
 * Returns 1 at a breakdown (||w|| <= 1e-14 times the largest entry of H's column: an invariant
 * subspace), 0, or an FB_ERR code of the solve. */
static int arnoldi_step(fb_pencil *p, const double *md, const double *xscale, int j, int dim, double *R,
                        double *H)
{
    int n = p->n, k, r, pass, rc;
    size_t n2 = 2 * (size_t)n;
    double *w = p->w, *v, norm = 0.0, hmax = 0.0;
    memset(w, 0, n2 * sizeof(double));
    product(p, md, R + n2 * (size_t)j, xscale, w);
    rc = fb_pencil_solve(p, w);
    if (rc != FB_OK) return rc;
    for (k = 0; k < n; k++) {
        w[2 * k] /= xscale[k];
        w[2 * k + 1] /= xscale[k];
    }
    for (pass = 0; pass < 2; pass++) { /* classical Gram-Schmidt, twice: orthogonal to round-off */
        for (r = 0; r <= j; r++) { /* h_r = R_r^H w */
            const double *b = R + n2 * (size_t)r;
            double hr = 0.0, hi = 0.0;
            for (k = 0; k < n; k++) {
                hr += b[2 * k] * w[2 * k] + b[2 * k + 1] * w[2 * k + 1];
                hi += b[2 * k] * w[2 * k + 1] - b[2 * k + 1] * w[2 * k];
            }
            H[2 * ((size_t)r * (size_t)dim + (size_t)j)] += hr;
            H[2 * ((size_t)r * (size_t)dim + (size_t)j) + 1] += hi;
            p->x[2 * r] = hr; /* (x is free between solves) */
            p->x[2 * r + 1] = hi;
        }
        for (r = 0; r <= j; r++) {
            const double *b = R + n2 * (size_t)r;
            double hr = p->x[2 * r], hi = p->x[2 * r + 1];
            for (k = 0; k < n; k++) {
                w[2 * k] -= hr * b[2 * k] - hi * b[2 * k + 1];
                w[2 * k + 1] -= hr * b[2 * k + 1] + hi * b[2 * k];
            }
        }
    }
    for (k = 0; k < 2 * n; k++) norm += w[k] * w[k];
    norm = sqrt(norm);
    H[2 * ((size_t)(j + 1) * (size_t)dim + (size_t)j)] = norm;
    H[2 * ((size_t)(j + 1) * (size_t)dim + (size_t)j) + 1] = 0.0;
    v = R + n2 * (size_t)(j + 1);
    for (k = 0; k < 2 * n; k++) v[k] = norm > 0.0 ? w[k] / norm : w[k];
    for (r = 0; r <= j + 1; r++) {
        double a = mod(H[2 * ((size_t)r * (size_t)dim + (size_t)j)], H[2 * ((size_t)r * (size_t)dim + (size_t)j) + 1]);
        if (a > hmax) hmax = a;
    }
    return norm <= 1e-14 * hmax;
}

int fb_pencil_residual(fb_pencil *p, const double *jd, const double *md, const double *xscale,
                       const double *rscale, double norm_j, double norm_m, const double *lam, const double *X,
                       int k, double *out)
{
    int c, i, n;
    double *y, *z;
    if (!p || !jd || !md || !xscale || !rscale || !lam || !X || !out || k < 0) return FB_ERR_INPUT;
    n = p->n;
    y = p->w; /* J x, M x: the two work vectors (no factor is touched) */
    z = p->x;
    for (c = 0; c < k; c++) {
        double num = 0.0, nx = 0.0, lr = lam[2 * c], li = lam[2 * c + 1], den;
        for (i = 0; i < n; i++) { /* column c of X (n x k, row-major) into w as a vector */
            z[2 * i] = X[2 * ((size_t)i * (size_t)k + (size_t)c)];
            z[2 * i + 1] = X[2 * ((size_t)i * (size_t)k + (size_t)c) + 1];
            nx += (z[2 * i] * z[2 * i] + z[2 * i + 1] * z[2 * i + 1]) / (xscale[i] * xscale[i]);
        }
        memset(y, 0, 2 * (size_t)n * sizeof(double));
        {
            int kk, q;
            for (kk = 0; kk < n; kk++) { /* y = (J - lam M) z */
                int col = p->perm[kk];
                double vr = z[2 * col], vi = z[2 * col + 1];
                for (q = p->colptr[kk]; q < p->colptr[kk + 1]; q++) {
                    int row = p->rowidx[q];
                    double ar = jd[q] - lr * md[q], ai = -li * md[q];
                    y[2 * row] += ar * vr - ai * vi;
                    y[2 * row + 1] += ar * vi + ai * vr;
                }
            }
        }
        for (i = 0; i < n; i++) {
            double yr = y[2 * i] / rscale[i], yi = y[2 * i + 1] / rscale[i];
            num += yr * yr + yi * yi;
        }
        den = (norm_j + mod(lr, li) * norm_m) * sqrt(nx);
        out[c] = sqrt(num) / (den > 1e-300 ? den : 1e-300);
    }
    return FB_OK;
}

int fb_pencil_det_sign(const fb_pencil *p)
{
    if (!p || p->cur < 0 || !p->real) return 0;
    return p->det_sign;
}

int fb_pencil_fill(const fb_pencil *p)
{
    if (!p || p->cur < 0) return 0;
    return p->slot[p->cur].lp[p->n] + p->slot[p->cur].up[p->n];
}

void fb_pencil_counts(const fb_pencil *p, long *full, long *refactored)
{
    if (full) *full = p ? p->full : 0;
    if (refactored) *refactored = p ? p->refactored : 0;
}

/* ---- the local search: Arnoldi about a shift with an early stop, Ritz pairs, backward errors ---- */

/* Complex numbers as two doubles: the small dense kernels of the search. */
#define RE(a, i) (a)[2 * (i)]
#define IM(a, i) (a)[2 * (i) + 1]

/* Columns k and k + 1 of the m x m complex A, rows 0..last, times G^H, G = [c, s; -conj(s), c]
 * (c real): a Givens rotation applied from the right. */
static void rotate_columns(double *A, int m, int last, int k, double c, double s_r, double s_i)
{
    int i;
    for (i = 0; i <= last; i++) {
        double u1r = RE(A, i * m + k), u1i = IM(A, i * m + k);
        double u2r = RE(A, i * m + k + 1), u2i = IM(A, i * m + k + 1);
        RE(A, i * m + k) = c * u1r + (u2r * s_r + u2i * s_i);
        IM(A, i * m + k) = c * u1i + (u2i * s_r - u2r * s_i);
        RE(A, i * m + k + 1) = c * u2r - (u1r * s_r - u1i * s_i);
        IM(A, i * m + k + 1) = c * u2i - (u1r * s_i + u1i * s_r);
    }
}

/* The eigenvalues th[m] and eigenvectors Y (m x m, row-major, column k the vector of th[k],
 * unit 2-norm, largest entry real) of the complex upper Hessenberg H (row stride ld): Schur form
 * by the shifted QR algorithm (Wilkinson shifts, Givens rotations, deflation at negligible
 * subdiagonals; [GVL13] sec. 7.5), then back substitution in the triangular
 * factor.  Returns 0, or 1 when the iteration did not converge. */
static int small_eig(fb_pencil *p, const double *H, int ld, int m)
{
    double *T = p->T, *Z = p->Z, *Y = p->Y, *th = p->th, hnorm = 0.0;
    int i, j, k, hi = m - 1, iter = 0, total = 0;
    const double eps = 2.220446049250313e-16;
    for (i = 0; i < m; i++) {
        for (j = 0; j < m; j++) {
            RE(T, i * m + j) = j >= i - 1 ? H[2 * (i * ld + j)] : 0.0;
            IM(T, i * m + j) = j >= i - 1 ? H[2 * (i * ld + j) + 1] : 0.0;
            RE(Z, i * m + j) = i == j;
            IM(Z, i * m + j) = 0.0;
            hnorm += RE(T, i * m + j) * RE(T, i * m + j) + IM(T, i * m + j) * IM(T, i * m + j);
        }
    }
    hnorm = sqrt(hnorm);
    while (hi > 0) {
        int l = hi;
        double mr, mi;
        while (l > 0) { /* a negligible subdiagonal splits the active block */
            double sub = mod(RE(T, l * m + l - 1), IM(T, l * m + l - 1));
            double dia = mod(RE(T, (l - 1) * m + l - 1), IM(T, (l - 1) * m + l - 1)) +
                         mod(RE(T, l * m + l), IM(T, l * m + l));
            if (sub <= eps * (dia > 0.0 ? dia : hnorm)) {
                RE(T, l * m + l - 1) = IM(T, l * m + l - 1) = 0.0;
                break;
            }
            l--;
        }
        if (l == hi) { /* T(hi, hi) converged */
            hi--;
            iter = 0;
            continue;
        }
        if (++total > 60 * m) return 1;
        iter++;
        {   /* the Wilkinson shift: the eigenvalue of the trailing 2 x 2 block nearer T(hi, hi) */
            double ar = RE(T, (hi - 1) * m + hi - 1), ai = IM(T, (hi - 1) * m + hi - 1);
            double br = RE(T, (hi - 1) * m + hi), bi = IM(T, (hi - 1) * m + hi);
            double cr = RE(T, hi * m + hi - 1), ci = IM(T, hi * m + hi - 1);
            double dr = RE(T, hi * m + hi), di = IM(T, hi * m + hi);
            double hr = 0.5 * (ar - dr), hi2 = 0.5 * (ai - di);
            double qr = hr * hr - hi2 * hi2 + (br * cr - bi * ci), qi = 2.0 * hr * hi2 + (br * ci + bi * cr);
            double qm = mod(qr, qi), sp = 0.5 * (qm + qr), sm = 0.5 * (qm - qr);
            double sr = sqrt(sp > 0.0 ? sp : 0.0), si = sqrt(sm > 0.0 ? sm : 0.0);
            if (qi < 0.0) si = -si; /* sqrt(h^2 + b c), the principal root */
            if (hr * sr + hi2 * si < 0.0) { /* the root of larger modulus in the denominator */
                sr = -sr;
                si = -si;
            }
            {
                double er = hr + sr, ei = hi2 + si, den = er * er + ei * ei;
                /* mu = d - b c / (h + sqrt(h^2 + b c)) */
                double bcr = br * cr - bi * ci, bci = br * ci + bi * cr;
                if (den > 0.0) {
                    mr = dr - (bcr * er + bci * ei) / den;
                    mi = di - (bci * er - bcr * ei) / den;
                } else {
                    mr = dr;
                    mi = di;
                }
            }
            if (iter % 10 == 0) { /* an exceptional shift breaks a cycle */
                mr = dr + 0.75 * mod(RE(T, hi * m + hi - 1), IM(T, hi * m + hi - 1));
                mi = di;
            }
        }
        for (k = l; k < hi; k++) { /* one QR step on rows and columns l..hi, the bulge chased down */
            double xr, xi, yr, yi, nx, nrm, c, s_r, s_i;
            int c0 = k > l ? k - 1 : l;
            if (k == l) {
                xr = RE(T, l * m + l) - mr;
                xi = IM(T, l * m + l) - mi;
                yr = RE(T, (l + 1) * m + l);
                yi = IM(T, (l + 1) * m + l);
            } else {
                xr = RE(T, k * m + k - 1);
                xi = IM(T, k * m + k - 1);
                yr = RE(T, (k + 1) * m + k - 1);
                yi = IM(T, (k + 1) * m + k - 1);
            }
            nx = mod(xr, xi);
            nrm = mod(nx, mod(yr, yi));
            if (nrm == 0.0) continue;
            if (nx == 0.0) { /* G = [0, s; -conj(s), 0], s = conj(y) / |y| */
                c = 0.0;
                s_r = yr / nrm;
                s_i = -yi / nrm;
            } else { /* c = |x| / r, s = (x / |x|) conj(y) / r */
                double ur = xr / nx, ui = xi / nx;
                c = nx / nrm;
                s_r = (ur * yr + ui * yi) / nrm;
                s_i = (ui * yr - ur * yi) / nrm;
            }
            for (j = c0; j < m; j++) { /* rows k, k + 1: G */
                double t1r = RE(T, k * m + j), t1i = IM(T, k * m + j);
                double t2r = RE(T, (k + 1) * m + j), t2i = IM(T, (k + 1) * m + j);
                RE(T, k * m + j) = c * t1r + (s_r * t2r - s_i * t2i);
                IM(T, k * m + j) = c * t1i + (s_r * t2i + s_i * t2r);
                RE(T, (k + 1) * m + j) = c * t2r - (s_r * t1r + s_i * t1i);
                IM(T, (k + 1) * m + j) = c * t2i - (s_r * t1i - s_i * t1r);
            }
            rotate_columns(T, m, k + 2 < hi ? k + 2 : hi, k, c, s_r, s_i); /* columns k, k + 1: G^H */
            rotate_columns(Z, m, m - 1, k, c, s_r, s_i);
            if (k > l) RE(T, (k + 1) * m + k - 1) = IM(T, (k + 1) * m + k - 1) = 0.0;
        }
    }
    for (k = 0; k < m; k++) {
        RE(th, k) = RE(T, k * m + k);
        IM(th, k) = IM(T, k * m + k);
    }
    /* eigenvectors of T by back substitution (y_k = 1, y_i = 0 below k), then Y = Z y */
    for (k = 0; k < m; k++) {
        double *y = p->col, nrm = 0.0, big = -1.0, pr = 1.0, pi = 0.0;
        const double small = eps * (hnorm > 0.0 ? hnorm : 1.0);
        for (i = 0; i < m; i++) RE(y, i) = IM(y, i) = 0.0;
        RE(y, k) = 1.0;
        for (i = k - 1; i >= 0; i--) {
            double sr = 0.0, si = 0.0, dr = RE(T, i * m + i) - RE(th, k), di = IM(T, i * m + i) - IM(th, k), den;
            for (j = i + 1; j <= k; j++) {
                sr += RE(T, i * m + j) * RE(y, j) - IM(T, i * m + j) * IM(y, j);
                si += RE(T, i * m + j) * IM(y, j) + IM(T, i * m + j) * RE(y, j);
            }
            if (mod(dr, di) < small) { /* a repeated eigenvalue: perturbed, as LAPACK's ztrevc does */
                dr = small;
                di = 0.0;
            }
            den = dr * dr + di * di;
            RE(y, i) = -(sr * dr + si * di) / den;
            IM(y, i) = -(si * dr - sr * di) / den;
        }
        for (i = 0; i < m; i++) {
            double vr = 0.0, vi = 0.0;
            for (j = 0; j <= k; j++) {
                vr += RE(Z, i * m + j) * RE(y, j) - IM(Z, i * m + j) * IM(y, j);
                vi += RE(Z, i * m + j) * IM(y, j) + IM(Z, i * m + j) * RE(y, j);
            }
            RE(Y, i * m + k) = vr;
            IM(Y, i * m + k) = vi;
            nrm += vr * vr + vi * vi;
            if (vr * vr + vi * vi > big) {
                big = vr * vr + vi * vi;
                pr = vr;
                pi = vi;
            }
        }
        nrm = sqrt(nrm) * mod(pr, pi); /* unit norm, the largest entry real and positive */
        for (i = 0; i < m; i++) {
            double vr = RE(Y, i * m + k), vi = IM(Y, i * m + k);
            RE(Y, i * m + k) = (vr * pr + vi * pi) / nrm;
            IM(Y, i * m + k) = (vi * pr - vr * pi) / nrm;
        }
    }
    return 0;
}

/* For a real search: the eigenvalues of the real H whose imaginary part is round-off made real,
 * and their vectors (unit norm, largest entry real) made real. */
static void make_real(fb_pencil *p, int m)
{
    int k, i;
    for (k = 0; k < m; k++) {
        if (fabs(IM(p->th, k)) > 1e-10 * mod(RE(p->th, k), IM(p->th, k))) continue;
        IM(p->th, k) = 0.0;
        for (i = 0; i < m; i++) IM(p->Y, i * m + k) = 0.0;
    }
}

/* x = (Y(:, k)^T R[0..m-1]) D: Ritz vector k of the basis (unscaled), into out[2 n]. */
static void ritz_vector(const fb_pencil *p, const double *xscale, int m, int k, double *out)
{
    int n = p->n, i, r;
    size_t n2 = 2 * (size_t)n;
    memset(out, 0, n2 * sizeof(double));
    for (r = 0; r < m; r++) {
        const double *b = p->R + n2 * (size_t)r;
        double yr = RE(p->Y, r * m + k), yi = IM(p->Y, r * m + k);
        for (i = 0; i < n; i++) {
            out[2 * i] += yr * b[2 * i] - yi * b[2 * i + 1];
            out[2 * i + 1] += yr * b[2 * i + 1] + yi * b[2 * i];
        }
    }
    for (i = 0; i < n; i++) {
        out[2 * i] *= xscale[i];
        out[2 * i + 1] *= xscale[i];
    }
}

int fb_pencil_search(fb_pencil *p, const double *jd, const double *md, const double *xscale, const double *rscale,
                     double norm_j, double norm_m, double s_re, double s_im, const double *v0, int real, int dim,
                     int has_target, double t_re, double t_im, double *lam, double *vec, double *res, int *count)
{
    int n, m, j, k, r, rc, stop = -1;
    size_t n2;
    double *R, *H, nrm = 0.0, r_stop = 1.0;
    if (count) *count = 0;
    if (real) s_im = 0.0; /* a real search: the shift, and so every result, real */
    if (!p || !jd || !md || !xscale || !rscale || !v0 || !lam || !vec || !res || !count || dim < 3 ||
        dim > FB_PENCIL_MAX_DIM || dim >= p->n)
        return FB_ERR_INPUT;
    rc = fb_pencil_factor(p, jd, md, s_re, s_im);
    if (rc != FB_OK) return rc;
    n = p->n;
    n2 = 2 * (size_t)n;
    R = p->R;
    H = p->H;
    memset(H, 0, 2 * (size_t)(dim + 1) * (size_t)dim * sizeof(double));
    for (k = 0; k < n; k++) {
        R[2 * k] = v0[2 * k] / xscale[k];
        R[2 * k + 1] = real ? 0.0 : v0[2 * k + 1] / xscale[k];
        nrm += R[2 * k] * R[2 * k] + R[2 * k + 1] * R[2 * k + 1];
    }
    nrm = sqrt(nrm);
    if (!(nrm > 0.0)) return FB_ERR_INPUT;
    for (k = 0; k < 2 * n; k++) R[k] /= nrm;
    m = dim;
    for (j = 0; j < dim; j++) {
        rc = arnoldi_step(p, md, xscale, j, dim, R, H);
        if (rc > 1) return rc;
        if (rc == 1) { /* an invariant subspace: exact */
            m = j + 1;
            break;
        }
        if (has_target && j >= 2) { /* stop once the pair best correlated with v0 has converged */
            double best = -1e300, tmod = mod(t_re, t_im);
            int kb = -1;
            if (small_eig(p, H, dim, j + 1)) return FB_ERR_NEWTON;
            if (real) make_real(p, j + 1);
            for (k = 0; k <= j; k++) {
                double tr = RE(p->th, k), ti = IM(p->th, k), t2 = tr * tr + ti * ti, c, lr, li, score;
                if (!(sqrt(t2) > 1e-300)) continue;
                lr = s_re + tr / t2;
                li = s_im - ti / t2;
                c = RE(p->Y, k) * RE(p->Y, k) + IM(p->Y, k) * IM(p->Y, k); /* MAC with R[0] (unit vectors) */
                score = c - 1e-3 * mod(lr - t_re, li - t_im) / (1.0 + tmod);
                if (score > best) {
                    best = score;
                    kb = k;
                }
            }
            if (kb >= 0) {
                double yr = RE(p->Y, j * (j + 1) + kb), yi = IM(p->Y, j * (j + 1) + kb);
                double hr = H[2 * ((size_t)(j + 1) * (size_t)dim + (size_t)j)];
                double tr = RE(p->th, kb), ti = IM(p->th, kb), t2 = tr * tr + ti * ti;
                if (hr * mod(yr, yi) < 1e-9 * sqrt(t2)) {
                    double l2[2];
                    l2[0] = s_re + tr / t2;
                    l2[1] = s_im - ti / t2;
                    ritz_vector(p, xscale, j + 1, kb, p->col);
                    rc = fb_pencil_residual(p, jd, md, xscale, rscale, norm_j, norm_m, l2, p->col, 1, &r_stop);
                    if (rc != FB_OK) return rc;
                    if (r_stop < 1e-12) {
                        m = j + 1;
                        stop = kb;
                        break;
                    }
                }
            }
        }
    }
    if (stop < 0) {
        if (small_eig(p, H, dim, m)) return FB_ERR_NEWTON;
        if (real) make_real(p, m);
    }
    {   /* the Ritz pairs; the backward error of those Arnoldi's estimate says may have converged */
        double hm = H[2 * ((size_t)m * (size_t)dim + (size_t)(m - 1))];
        int cnt = 0, a, b;
        for (k = 0; k < m; k++) {
            double tr = RE(p->th, k), ti = IM(p->th, k), t2 = tr * tr + ti * ti, yr, yi;
            if (!(sqrt(t2) > 1e-300)) continue;
            RE(lam, cnt) = s_re + tr / t2;
            IM(lam, cnt) = s_im - ti / t2;
            ritz_vector(p, xscale, m, k, vec + n2 * (size_t)cnt);
            yr = RE(p->Y, (m - 1) * m + k);
            yi = IM(p->Y, (m - 1) * m + k);
            p->est[cnt] = fabs(hm) * mod(yr, yi) / sqrt(t2);
            res[cnt] = 1.0;
            if (k == stop) {
                res[cnt] = r_stop;
            } else if (p->est[cnt] < 1e-8) {
                rc = fb_pencil_residual(p, jd, md, xscale, rscale, norm_j, norm_m, lam + 2 * cnt,
                                        vec + n2 * (size_t)cnt, 1, res + cnt);
                if (rc != FB_OK) return rc;
            }
            cnt++;
        }
        /* nearest the shift first (insertion sort: at most FB_PENCIL_MAX_DIM pairs) */
        for (a = 1; a < cnt; a++) {
            for (b = a; b > 0; b--) {
                double d1 = mod(RE(lam, b - 1) - s_re, IM(lam, b - 1) - s_im);
                double d2 = mod(RE(lam, b) - s_re, IM(lam, b) - s_im);
                double t;
                if (d1 <= d2) break;
                t = RE(lam, b); RE(lam, b) = RE(lam, b - 1); RE(lam, b - 1) = t;
                t = IM(lam, b); IM(lam, b) = IM(lam, b - 1); IM(lam, b - 1) = t;
                t = res[b]; res[b] = res[b - 1]; res[b - 1] = t;
                for (r = 0; r < 2 * n; r++) {
                    t = vec[n2 * (size_t)b + (size_t)r];
                    vec[n2 * (size_t)b + (size_t)r] = vec[n2 * (size_t)(b - 1) + (size_t)r];
                    vec[n2 * (size_t)(b - 1) + (size_t)r] = t;
                }
            }
        }
        *count = cnt;
    }
    return FB_OK;
}
