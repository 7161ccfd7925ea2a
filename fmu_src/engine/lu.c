/* Sparse direct solver: transversal + reverse Cuthill-McKee ordering, band LU with partial
 * pivoting.  See lu.h. */
#include "lu.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fb_dae.h"

struct fb_lu {
    int n, nnz;
    int kl, ku;       /* bandwidths of the ordered matrix */
    int kv;           /* kl + ku: upper bandwidth of U after row interchanges */
    int ld;           /* leading dimension of the band storage, 2 kl + ku + 1 */
    size_t bytes;     /* allocated */
    int *rpos;        /* ordered position of original row i */
    int *cpos;        /* ordered position of original column j */
    size_t *slot;     /* band-storage index of pattern entry k */
    int *ipiv;        /* row interchanged with row j at step j */
    int *lnz;         /* multipliers of column j end at row j + lnz[j] (trailing zeros skipped) */
    int *utop;        /* U column j starts at row j - utop[j] (leading zeros skipped) */
    double *ab;       /* band storage, column-major: A(r, c) at ab[c ld + kv + r - c] */
    double *work;     /* n */
    int valid;        /* a successful factor is held */
};

static void set_msg(char *msg, const char *text)
{
    if (msg) {
        snprintf(msg, FB_MSG_LEN, "%s", text);
    }
}

int fb_csc_check(int n, const int *colptr, const int *rowidx, const char *who, char *msg)
{
    int j, k;
    if (n <= 0 || !colptr || !rowidx || colptr[0] != 0) {
        if (msg) {
            snprintf(msg, FB_MSG_LEN, "%s: empty or malformed CSC pattern (n <= 0, NULL arrays or colptr[0] != 0)",
                     who);
        }
        return FB_ERR_INPUT;
    }
    for (j = 0; j < n; j++) {
        if (colptr[j + 1] < colptr[j]) {
            if (msg) snprintf(msg, FB_MSG_LEN, "%s: colptr is not non-decreasing", who);
            return FB_ERR_INPUT;
        }
        for (k = colptr[j]; k < colptr[j + 1]; k++) {
            if (rowidx[k] < 0 || rowidx[k] >= n || (k > colptr[j] && rowidx[k] <= rowidx[k - 1])) {
                if (msg) {
                    snprintf(msg, FB_MSG_LEN, "%s: rows of column %d are out of range or not strictly "
                             "increasing (entry %d)", who, j, k);
                }
                return FB_ERR_INPUT;
            }
        }
    }
    return FB_OK;
}

/* Maximum transversal by depth-first augmenting paths with cheap assignment (Duff 1981,
 * ACM TOMS 7, 315-330).  On return col_of_row[i] is the column matched to row i.
 * Scratch: four int arrays of n (stack columns, stack pointers, path rows, row marks) and
 * cheap[n].  Returns the first unmatched column, or -1 when every column is matched. */
static int transversal(int n, const int *colptr, const int *rowidx, int *col_of_row, int *scratch)
{
    int *stack = scratch, *next = scratch + n, *path = scratch + 2 * n, *mark = scratch + 3 * n;
    int *cheap = scratch + 4 * n;
    int j0, i, k;
    for (i = 0; i < n; i++) {
        col_of_row[i] = -1;
        mark[i] = -1;
    }
    for (k = 0; k < n; k++) {
        cheap[k] = colptr[k];
    }
    for (j0 = 0; j0 < n; j0++) {
        int depth = 0, found = -1;
        stack[0] = j0;
        next[0] = colptr[j0];
        while (depth >= 0) {
            int j = stack[depth];
            /* cheap assignment: an unmatched row in column j (rows never become unmatched) */
            for (k = cheap[j]; k < colptr[j + 1] && col_of_row[rowidx[k]] >= 0; k++) {
            }
            cheap[j] = k;
            if (k < colptr[j + 1]) {
                found = rowidx[k];
                cheap[j] = k + 1;
                break;
            }
            /* otherwise go through a matched row not yet visited in this search */
            for (k = next[depth]; k < colptr[j + 1] && mark[rowidx[k]] == j0; k++) {
            }
            if (k < colptr[j + 1]) {
                i = rowidx[k];
                next[depth] = k + 1;
                mark[i] = j0;
                depth++;
                stack[depth] = col_of_row[i];
                next[depth] = colptr[col_of_row[i]];
                path[depth] = i;
            } else {
                depth--;
            }
        }
        if (found < 0) {
            return j0;
        }
        /* augment: the free row goes to the deepest column, each path row moves one level up */
        col_of_row[found] = stack[depth];
        for (; depth > 0; depth--) {
            col_of_row[path[depth]] = stack[depth - 1];
        }
    }
    return -1;
}

/* Adjacency (CSR: adjp[n + 1], adj) of the symmetrised pattern of B = A with row i moved to
 * position vrow[i], without self loops.  B(v, c) and B(c, v) both make c a neighbour of v.
 * adj must hold 2 nnz entries; mark[n] is scratch.  rowptr/rowcol: CSR of A (n + 1, nnz). */
static void symmetric_graph(int n, const int *colptr, const int *rowidx, const int *vrow, const int *rowptr,
                            const int *rowcol, int *adjp, int *adj, int *mark)
{
    int v, k, len = 0;
    for (v = 0; v < n; v++) {
        mark[v] = -1;
    }
    for (v = 0; v < n; v++) {
        adjp[v] = len;
        mark[v] = v;
        for (k = colptr[v]; k < colptr[v + 1]; k++) { /* column v of B: rows vrow[i] */
            int c = vrow[rowidx[k]];
            if (mark[c] != v) {
                mark[c] = v;
                adj[len++] = c;
            }
        }
        /* row v of B is row i of A with vrow[i] = v; the caller passes rowptr indexed by v */
        for (k = rowptr[v]; k < rowptr[v + 1]; k++) {
            int c = rowcol[k];
            if (mark[c] != v) {
                mark[c] = v;
                adj[len++] = c;
            }
        }
    }
    adjp[n] = len;
}

/* Breadth-first level structure from root over vertices with done[v] == 0.  Fills order[]
 * (visit order) and returns the number of vertices reached; *levels = eccentricity + 1,
 * *last = index in order[] where the last level starts.  level[] is scratch (-1 = unseen). */
static int level_structure(int root, const int *adjp, const int *adj, const int *done, int *level, int *order,
                           int *levels, int *last)
{
    int head = 0, tail = 0, k;
    level[root] = 0;
    order[tail++] = root;
    *last = 0;
    while (head < tail) {
        int v = order[head++];
        for (k = adjp[v]; k < adjp[v + 1]; k++) {
            int c = adj[k];
            if (!done[c] && level[c] < 0) {
                level[c] = level[v] + 1;
                if (level[c] != level[order[tail - 1]]) {
                    *last = tail;
                }
                order[tail++] = c;
            }
        }
    }
    *levels = level[order[tail - 1]] + 1;
    for (k = 0; k < tail; k++) {
        level[order[k]] = -1;
    }
    return tail;
}

/* Pseudo-peripheral vertex of start's component (George & Liu 1979): move to a vertex of
 * least degree in the last level while the eccentricity grows. */
static int pseudo_peripheral(int start, const int *adjp, const int *adj, const int *done, int *level, int *order)
{
    int root = start, levels, last, count, k;
    count = level_structure(root, adjp, adj, done, level, order, &levels, &last);
    for (;;) {
        int best = order[last], nl, nlast;
        for (k = last; k < count; k++) {
            int v = order[k];
            if (adjp[v + 1] - adjp[v] < adjp[best + 1] - adjp[best]) {
                best = v;
            }
        }
        level_structure(best, adjp, adj, done, level, order, &nl, &nlast);
        if (nl <= levels) {
            return root;
        }
        root = best;
        levels = nl;
        count = level_structure(root, adjp, adj, done, level, order, &levels, &last);
    }
}

/* Reverse Cuthill-McKee order of the graph: perm[k] = vertex at position k.  Each component
 * starts at a pseudo-peripheral vertex; neighbours enter by increasing degree.
 * Scratch: done, level, order (n each). */
static void rcm(int n, const int *adjp, const int *adj, int *perm, int *done, int *level, int *order)
{
    int v, k, pos = 0;
    for (v = 0; v < n; v++) {
        done[v] = 0;
        level[v] = -1;
    }
    while (pos < n) {
        int start = -1, head;
        for (v = 0; v < n; v++) { /* least-degree vertex not yet numbered */
            if (!done[v] && (start < 0 || adjp[v + 1] - adjp[v] < adjp[start + 1] - adjp[start])) {
                start = v;
            }
        }
        start = pseudo_peripheral(start, adjp, adj, done, level, order);
        head = pos;
        perm[pos++] = start;
        done[start] = 1;
        while (head < pos) {
            int u = perm[head++], first = pos;
            for (k = adjp[u]; k < adjp[u + 1]; k++) {
                int c = adj[k];
                if (!done[c]) {
                    int m = pos++, deg = adjp[c + 1] - adjp[c];
                    done[c] = 1;
                    /* insertion by degree (stable: ties keep adjacency order) */
                    while (m > first && adjp[perm[m - 1] + 1] - adjp[perm[m - 1]] > deg) {
                        perm[m] = perm[m - 1];
                        m--;
                    }
                    perm[m] = c;
                }
            }
        }
    }
    for (k = 0; k < n / 2; k++) {
        v = perm[k];
        perm[k] = perm[n - 1 - k];
        perm[n - 1 - k] = v;
    }
}

/* Compute rpos/cpos (ordered positions of rows/columns).  Scratch allocated here and freed
 * (creation only). */
static int order_pattern(fb_lu *lu, const int *colptr, const int *rowidx, char *msg)
{
    int n = lu->n, nnz = lu->nnz, i, j, k, bad;
    int *iw = malloc(sizeof(int) * ((size_t)9 * n + 2 + (size_t)3 * nnz));
    int *col_of_row, *scratch, *rowptr, *rowcol, *adjp, *adj, *perm, *fill;
    if (!iw) {
        set_msg(msg, "lu: out of memory while ordering the pattern");
        return FB_ERR_MEMORY;
    }
    col_of_row = iw;
    scratch = iw + n;                        /* 5 n */
    rowptr = iw + 6 * n;                     /* n + 1, rows in B order */
    adjp = iw + 7 * n + 1;                   /* n + 1 */
    perm = iw + 8 * n + 2;                   /* n */
    rowcol = iw + 9 * n + 2;                 /* nnz */
    adj = rowcol + nnz;                      /* 2 nnz */
    bad = transversal(n, colptr, rowidx, col_of_row, scratch);
    if (bad >= 0) {
        if (msg) {
            snprintf(msg, FB_MSG_LEN, "lu: the pattern is structurally singular (column %d cannot be matched "
                     "to a row: some unknown appears in no equation of its own)", bad);
        }
        free(iw);
        return FB_ERR_SINGULAR;
    }
    /* CSR of B = A with row i at position col_of_row[i] (so B has a zero-free diagonal) */
    fill = scratch; /* n insertion points */
    for (i = 0; i <= n; i++) {
        rowptr[i] = 0;
    }
    for (k = 0; k < nnz; k++) {
        rowptr[col_of_row[rowidx[k]] + 1]++;
    }
    for (i = 0; i < n; i++) {
        rowptr[i + 1] += rowptr[i];
    }
    for (i = 0; i < n; i++) {
        fill[i] = rowptr[i];
    }
    for (j = 0; j < n; j++) {
        for (k = colptr[j]; k < colptr[j + 1]; k++) {
            rowcol[fill[col_of_row[rowidx[k]]]++] = j;
        }
    }
    symmetric_graph(n, colptr, rowidx, col_of_row, rowptr, rowcol, adjp, adj, scratch);
    rcm(n, adjp, adj, perm, scratch, scratch + n, scratch + 2 * n);
    for (k = 0; k < n; k++) { /* vertex perm[k] goes to position k */
        lu->cpos[perm[k]] = k;
    }
    for (i = 0; i < n; i++) {
        lu->rpos[i] = lu->cpos[col_of_row[i]];
    }
    free(iw);
    return FB_OK;
}

int fb_lu_create(int n, const int *colptr, const int *rowidx, fb_lu **out, char *msg)
{
    fb_lu *lu;
    int rc, j, k;
    if (!out) {
        set_msg(msg, "lu: NULL output pointer");
        return FB_ERR_INPUT;
    }
    *out = NULL;
    rc = fb_csc_check(n, colptr, rowidx, "lu", msg);
    if (rc) {
        return rc;
    }
    lu = calloc(1, sizeof *lu);
    if (!lu) {
        set_msg(msg, "lu: out of memory");
        return FB_ERR_MEMORY;
    }
    lu->n = n;
    lu->nnz = colptr[n];
    lu->rpos = malloc(sizeof(int) * (size_t)n);
    lu->cpos = malloc(sizeof(int) * (size_t)n);
    lu->ipiv = malloc(sizeof(int) * (size_t)n);
    lu->lnz = malloc(sizeof(int) * (size_t)n);
    lu->utop = malloc(sizeof(int) * (size_t)n);
    lu->work = malloc(sizeof(double) * (size_t)n);
    lu->slot = malloc(sizeof(size_t) * (size_t)(lu->nnz > 0 ? lu->nnz : 1));
    if (!lu->rpos || !lu->cpos || !lu->ipiv || !lu->lnz || !lu->utop || !lu->work || !lu->slot) {
        fb_lu_free(lu);
        set_msg(msg, "lu: out of memory");
        return FB_ERR_MEMORY;
    }
    rc = order_pattern(lu, colptr, rowidx, msg);
    if (rc) {
        fb_lu_free(lu);
        return rc;
    }
    for (j = 0; j < n; j++) {
        for (k = colptr[j]; k < colptr[j + 1]; k++) {
            int d = lu->rpos[rowidx[k]] - lu->cpos[j];
            if (d > lu->kl) {
                lu->kl = d;
            }
            if (-d > lu->ku) {
                lu->ku = -d;
            }
        }
    }
    lu->kv = lu->kl + lu->ku;
    lu->ld = 2 * lu->kl + lu->ku + 1;
    lu->ab = malloc(sizeof(double) * (size_t)lu->ld * (size_t)n);
    if (!lu->ab) {
        fb_lu_free(lu);
        set_msg(msg, "lu: out of memory for the band factor");
        return FB_ERR_MEMORY;
    }
    for (j = 0; j < n; j++) {
        for (k = colptr[j]; k < colptr[j + 1]; k++) {
            int r = lu->rpos[rowidx[k]], c = lu->cpos[j];
            lu->slot[k] = (size_t)c * (size_t)lu->ld + (size_t)(lu->kv + r - c);
        }
    }
    lu->bytes = sizeof *lu + sizeof(int) * 5 * (size_t)n + sizeof(double) * (size_t)n
                + sizeof(size_t) * (size_t)lu->nnz + sizeof(double) * (size_t)lu->ld * (size_t)n;
    *out = lu;
    return FB_OK;
}

void fb_lu_free(fb_lu *lu)
{
    if (!lu) {
        return;
    }
    free(lu->rpos);
    free(lu->cpos);
    free(lu->slot);
    free(lu->ipiv);
    free(lu->lnz);
    free(lu->utop);
    free(lu->ab);
    free(lu->work);
    free(lu);
}

/* One elimination step at column j: choose the pivot among rows j..j+km, interchange, scale
 * the multipliers and update columns j+1..*ju.  Returns FB_ERR_SINGULAR on a zero pivot. */
static int eliminate(fb_lu *lu, int j, int *ju)
{
    const int n = lu->n, ld = lu->ld, kv = lu->kv;
    int km = lu->kl < n - 1 - j ? lu->kl : n - 1 - j;
    double *col = lu->ab + (size_t)j * ld + kv; /* col[i] = A(j + i, j) */
    int p = 0, i, c, last;
    double big = fabs(col[0]), piv;
    for (i = 1; i <= km; i++) {
        if (fabs(col[i]) > big) {
            big = fabs(col[i]);
            p = i;
        }
    }
    lu->ipiv[j] = j + p;
    if (col[p] == 0.0) {
        return FB_ERR_SINGULAR;
    }
    /* row j + p had entries up to column j + p + ku; rows below carry at most the fill of
     * earlier pivot rows, which *ju already covers */
    last = j + p + lu->ku;
    if (last > n - 1) {
        last = n - 1;
    }
    if (last > *ju) {
        *ju = last;
    }
    if (p != 0) { /* interchange rows j and j + p in columns j..ju */
        for (c = j; c <= *ju; c++) {
            double *a = lu->ab + (size_t)c * ld + kv + j - c;
            double t = a[0];
            a[0] = a[p];
            a[p] = t;
        }
    }
    piv = col[0];
    for (i = 1; i <= km; i++) {
        col[i] /= piv;
    }
    while (km > 0 && col[km] == 0.0) { /* exact zeros at the end of the band: no work */
        km--;
    }
    lu->lnz[j] = km;
    for (c = j + 1; c <= *ju; c++) { /* A(j+1..j+km, c) -= l A(j, c) */
        double *a = lu->ab + (size_t)c * ld + kv + j - c;
        double s = a[0];
        if (s != 0.0) {
            for (i = 1; i <= km; i++) {
                a[i] -= col[i] * s;
            }
        }
    }
    return FB_OK;
}

int fb_lu_factor(fb_lu *lu, const double *vals)
{
    int j, k, ju = 0;
    lu->valid = 0;
    memset(lu->ab, 0, sizeof(double) * (size_t)lu->ld * (size_t)lu->n);
    for (k = 0; k < lu->nnz; k++) {
        lu->ab[lu->slot[k]] = vals[k];
    }
    for (j = 0; j < lu->n; j++) {
        if (eliminate(lu, j, &ju)) {
            return FB_ERR_SINGULAR;
        }
    }
    for (j = 0; j < lu->n; j++) { /* leading zeros of each U column, skipped by the solve */
        const double *u = lu->ab + (size_t)j * lu->ld;
        int top = j < lu->kv ? lu->kv - j : 0; /* band rows above row 0 do not exist */
        while (top < lu->kv && u[top] == 0.0) {
            top++;
        }
        lu->utop[j] = lu->kv - top;
    }
    lu->valid = 1;
    return FB_OK;
}

int fb_lu_solve(fb_lu *lu, double *b)
{
    const int n = lu->n, ld = lu->ld, kv = lu->kv;
    double *y = lu->work;
    int i, j;
    if (!lu->valid) {
        return FB_ERR_STATE;
    }
    for (i = 0; i < n; i++) {
        y[lu->rpos[i]] = b[i];
    }
    for (j = 0; j < n - 1; j++) { /* L: interchanges and unit lower band */
        const int km = lu->lnz[j];
        const double *l = lu->ab + (size_t)j * ld + kv;
        double t;
        int p = lu->ipiv[j];
        if (p != j) {
            t = y[p];
            y[p] = y[j];
            y[j] = t;
        }
        t = y[j];
        if (t != 0.0) {
            for (i = 1; i <= km; i++) {
                y[j + i] -= l[i] * t;
            }
        }
    }
    for (j = n - 1; j >= 0; j--) { /* U: upper band of width kv, by columns */
        const double *u = lu->ab + (size_t)j * ld + kv; /* u[-m] = U(j - m, j) */
        int top = j - lu->utop[j];
        double t;
        y[j] /= u[0];
        t = y[j];
        if (t != 0.0) {
            for (i = top; i < j; i++) {
                y[i] -= u[i - j] * t;
            }
        }
    }
    for (j = 0; j < n; j++) {
        b[j] = y[lu->cpos[j]];
    }
    return FB_OK;
}

void fb_lu_bandwidth(const fb_lu *lu, int *kl, int *ku)
{
    if (kl) {
        *kl = lu->kl;
    }
    if (ku) {
        *ku = lu->ku;
    }
}

size_t fb_lu_memory(const fb_lu *lu)
{
    return lu->bytes;
}

void fb_lu_ordering(const fb_lu *lu, int *rpos, int *cpos)
{
    if (rpos) {
        memcpy(rpos, lu->rpos, sizeof(int) * (size_t)lu->n);
    }
    if (cpos) {
        memcpy(cpos, lu->cpos, sizeof(int) * (size_t)lu->n);
    }
}
