/* Sparse direct solver with a dense border (see border.h). */
#include "border.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fb_dae.h"
#include "lu.h"

struct fb_blu {
    int n, nb, ni;       /* size, border, inner block */
    fb_lu *lu;           /* the inner block's factor (or the whole matrix when nb = 0) */
    int nnz;
    int *dest;           /* per pattern entry: >= 0 inner slot, -1 - k entry k of the coupling lists */
    int *irow, *icol;    /* inner index of original row / column, -1 on the border */
    int *brow, *bcol;    /* border index of original row / column, -1 inside */
    int *inner_rows, *inner_cols; /* original row / column of inner index */
    int *border_rows, *border_cols;
    /* couplings: entries k of kind 0 (A_IB: inner row a, border column b; those of border column
     * c are k = ib_ptr[c] .. ib_ptr[c + 1] - 1), 1 (A_BI: border row a, inner column b), 2 (A_BB:
     * a, b); values per factorisation */
    int nc, *ckind, *ca, *cb, *ib_ptr, bi_end; /* kind 1: k = ib_ptr[nb] .. bi_end - 1, kind 2 after */
    double *cval;
    double *ivals;       /* the inner block's values (its pattern order) */
    double *S;           /* nb x nb, row-major: the Schur complement, then its LU */
    double *W;           /* ni x nb, column c at W + c ni: A_II^-1 A_IB (kept: one solve with A_II per solve) */
    int *piv;            /* nb: row interchanges of S */
    double *wi, *wb;     /* ni, nb: work */
    size_t bytes;
    int valid;
};

static void *grab(fb_blu *b, size_t count, size_t size, int *ok)
{
    void *p = calloc(count ? count : 1, size);
    if (!p) *ok = 0;
    b->bytes += (count ? count : 1) * size;
    return p;
}

int fb_blu_create(int n, const int *colptr, const int *rowidx, int nb, const int *brows, const int *bcols,
                  fb_blu **out, char *msg)
{
    *out = NULL;
    fb_blu *b = calloc(1, sizeof *b);
    if (!b) {
        if (msg) snprintf(msg, FB_MSG_LEN, "border lu: out of memory");
        return FB_ERR_MEMORY;
    }
    b->n = n;
    b->nb = nb;
    if (nb == 0) {
        int rc = fb_lu_create(n, colptr, rowidx, &b->lu, msg);
        if (rc) {
            free(b);
            return rc;
        }
        *out = b;
        return FB_OK;
    }
    if (nb < 0 || nb >= n || !brows || !bcols || !colptr || !rowidx) {
        if (msg) snprintf(msg, FB_MSG_LEN, "border lu: a border of %d in %d unknowns", nb, n);
        free(b);
        return FB_ERR_INPUT;
    }
    int ok = 1;
    const int nnz = colptr[n];
    b->nnz = nnz;
    b->ni = n - nb;
    b->irow = grab(b, (size_t)n, sizeof(int), &ok);
    b->icol = grab(b, (size_t)n, sizeof(int), &ok);
    b->brow = grab(b, (size_t)n, sizeof(int), &ok);
    b->bcol = grab(b, (size_t)n, sizeof(int), &ok);
    b->inner_rows = grab(b, (size_t)b->ni, sizeof(int), &ok);
    b->inner_cols = grab(b, (size_t)b->ni, sizeof(int), &ok);
    b->border_rows = grab(b, (size_t)nb, sizeof(int), &ok);
    b->border_cols = grab(b, (size_t)nb, sizeof(int), &ok);
    b->dest = grab(b, (size_t)nnz, sizeof(int), &ok);
    b->ib_ptr = grab(b, (size_t)nb + 1, sizeof(int), &ok);
    b->ckind = grab(b, (size_t)nnz, sizeof(int), &ok);
    b->ca = grab(b, (size_t)nnz, sizeof(int), &ok);
    b->cb = grab(b, (size_t)nnz, sizeof(int), &ok);
    b->cval = grab(b, (size_t)nnz, sizeof(double), &ok);
    b->ivals = grab(b, (size_t)nnz, sizeof(double), &ok);
    b->S = grab(b, (size_t)nb * nb, sizeof(double), &ok);
    b->W = grab(b, (size_t)nb * b->ni, sizeof(double), &ok);
    b->piv = grab(b, (size_t)nb, sizeof(int), &ok);
    b->wi = grab(b, (size_t)b->ni, sizeof(double), &ok);
    b->wb = grab(b, (size_t)nb, sizeof(double), &ok);
    int *icp = grab(b, (size_t)b->ni + 1, sizeof(int), &ok);
    int *iri = grab(b, (size_t)nnz, sizeof(int), &ok);
    if (!ok) {
        free(icp);
        free(iri);
        fb_blu_free(b);
        if (msg) snprintf(msg, FB_MSG_LEN, "border lu: out of memory");
        return FB_ERR_MEMORY;
    }
    for (int i = 0; i < n; i++) b->brow[i] = b->bcol[i] = -1;
    for (int k = 0; k < nb; k++) {
        if (brows[k] < 0 || brows[k] >= n || bcols[k] < 0 || bcols[k] >= n || b->brow[brows[k]] >= 0
            || b->bcol[bcols[k]] >= 0) {
            if (msg) snprintf(msg, FB_MSG_LEN, "border lu: border entry %d (row %d, column %d) repeated or out of "
                              "range", k, brows[k], bcols[k]);
            free(icp);
            free(iri);
            fb_blu_free(b);
            return FB_ERR_INPUT;
        }
        b->brow[brows[k]] = k;
        b->bcol[bcols[k]] = k;
        b->border_rows[k] = brows[k];
        b->border_cols[k] = bcols[k];
    }
    int qi = 0, qj = 0;
    for (int i = 0; i < n; i++) {
        b->irow[i] = b->brow[i] >= 0 ? -1 : qi;
        if (b->brow[i] < 0) b->inner_rows[qi++] = i;
        b->icol[i] = b->bcol[i] >= 0 ? -1 : qj;
        if (b->bcol[i] < 0) b->inner_cols[qj++] = i;
    }
    /* A_IB first, grouped by border column; then the inner pattern (rows stay increasing: the map
     * is monotone), A_BI and A_BB, and every entry's destination */
    for (int c = 0; c < nb; c++) {
        const int j = b->border_cols[c];
        b->ib_ptr[c] = b->nc;
        for (int p = colptr[j]; p < colptr[j + 1]; p++) {
            const int ir = b->irow[rowidx[p]];
            if (ir < 0) continue;
            const int k = b->nc++;
            b->dest[p] = -1 - k;
            b->ckind[k] = 0, b->ca[k] = ir, b->cb[k] = c;
        }
    }
    b->ib_ptr[nb] = b->nc;
    int q = 0;
    for (int j = 0; j < n; j++) {
        const int ic = b->icol[j];
        if (ic >= 0) icp[ic] = q;
        for (int p = colptr[j]; p < colptr[j + 1]; p++) {
            const int r = rowidx[p], ir = b->irow[r];
            if (ic >= 0 && ir >= 0) {
                b->dest[p] = q;
                iri[q++] = ir;
            } else if (ir < 0 && ic >= 0) {
                const int k = b->nc++;
                b->dest[p] = -1 - k;
                b->ckind[k] = 1, b->ca[k] = b->brow[r], b->cb[k] = ic;
            }
        }
    }
    icp[b->ni] = q;
    b->bi_end = b->nc;
    for (int c = 0; c < nb; c++) {
        const int j = b->border_cols[c];
        for (int p = colptr[j]; p < colptr[j + 1]; p++) {
            const int r = rowidx[p];
            if (b->irow[r] >= 0) continue;
            const int k = b->nc++;
            b->dest[p] = -1 - k;
            b->ckind[k] = 2, b->ca[k] = b->brow[r], b->cb[k] = c;
        }
    }
    int rc = fb_lu_create(b->ni, icp, iri, &b->lu, msg);
    free(icp);
    free(iri);
    if (rc) {
        fb_blu_free(b);
        return rc;
    }
    *out = b;
    return FB_OK;
}

void fb_blu_free(fb_blu *b)
{
    if (!b) return;
    fb_lu_free(b->lu);
    free(b->irow), free(b->icol), free(b->brow), free(b->bcol);
    free(b->inner_rows), free(b->inner_cols), free(b->border_rows), free(b->border_cols);
    free(b->dest), free(b->ckind), free(b->ca), free(b->cb), free(b->cval), free(b->ivals), free(b->ib_ptr);
    free(b->S), free(b->W), free(b->piv), free(b->wi), free(b->wb);
    free(b);
}

int fb_blu_factor(fb_blu *b, const double *vals)
{
    if (!b->nb) return fb_lu_factor(b->lu, vals);
    const int nb = b->nb, ni = b->ni;
    b->valid = 0;
    for (int p = 0; p < b->nnz; p++) {
        const int d = b->dest[p];
        if (d >= 0) b->ivals[d] = vals[p];
        else b->cval[-1 - d] = vals[p];
    }
    if (fb_lu_factor(b->lu, b->ivals)) return FB_ERR_SINGULAR;
    /* S = A_BB - A_BI A_II^-1 A_IB, one border column at a time */
    double *S = b->S;
    memset(S, 0, (size_t)nb * nb * sizeof *S);
    for (int k = b->bi_end; k < b->nc; k++) S[(size_t)b->ca[k] * nb + b->cb[k]] += b->cval[k];
    for (int c = 0; c < nb; c++) {
        double *w = b->W + (size_t)c * ni;
        memset(w, 0, (size_t)ni * sizeof *w);
        if (b->ib_ptr[c + 1] == b->ib_ptr[c]) continue; /* no coupling: A_II^-1 A_IB's column is zero */
        for (int k = b->ib_ptr[c]; k < b->ib_ptr[c + 1]; k++) w[b->ca[k]] += b->cval[k];
        int rc = fb_lu_solve(b->lu, w);
        if (rc) return rc;
        for (int k = b->ib_ptr[nb]; k < b->bi_end; k++) S[(size_t)b->ca[k] * nb + c] -= b->cval[k] * w[b->cb[k]];
    }
    /* LU of S with partial pivoting (row-major, in place) */
    for (int j = 0; j < nb; j++) {
        int p = j;
        double big = fabs(S[(size_t)j * nb + j]);
        for (int i = j + 1; i < nb; i++)
            if (fabs(S[(size_t)i * nb + j]) > big) big = fabs(S[(size_t)i * nb + j]), p = i;
        if (big == 0.0) return FB_ERR_SINGULAR;
        b->piv[j] = p;
        if (p != j)
            for (int c = 0; c < nb; c++) {
                double t = S[(size_t)j * nb + c];
                S[(size_t)j * nb + c] = S[(size_t)p * nb + c];
                S[(size_t)p * nb + c] = t;
            }
        const double d = S[(size_t)j * nb + j];
        for (int i = j + 1; i < nb; i++) {
            double *ri = S + (size_t)i * nb;
            const double l = ri[j] / d;
            ri[j] = l;
            if (l != 0.0)
                for (int c = j + 1; c < nb; c++) ri[c] -= l * S[(size_t)j * nb + c];
        }
    }
    b->valid = 1;
    return FB_OK;
}

int fb_blu_solve(fb_blu *b, double *rhs)
{
    if (!b->nb) return fb_lu_solve(b->lu, rhs);
    if (!b->valid) return FB_ERR_STATE;
    const int nb = b->nb, ni = b->ni;
    double *y = b->wi, *t = b->wb;
    for (int i = 0; i < ni; i++) y[i] = rhs[b->inner_rows[i]];
    for (int k = 0; k < nb; k++) t[k] = rhs[b->border_rows[k]];
    int rc = fb_lu_solve(b->lu, y);                          /* y = A_II^-1 b_I */
    if (rc) return rc;
    for (int k = b->ib_ptr[nb]; k < b->bi_end; k++)          /* t = b_B - A_BI y */
        t[b->ca[k]] -= b->cval[k] * y[b->cb[k]];
    for (int j = 0; j < nb; j++) {                           /* x_B = S^-1 t: P t (the factor swapped */
        const int p = b->piv[j];                             /* whole rows, multipliers too), then L */
        if (p != j) {
            double s = t[j];
            t[j] = t[p];
            t[p] = s;
        }
    }
    for (int j = 0; j < nb; j++)
        for (int i = j + 1; i < nb; i++) t[i] -= b->S[(size_t)i * nb + j] * t[j];
    for (int i = nb - 1; i >= 0; i--) {
        double s = t[i];
        for (int c = i + 1; c < nb; c++) s -= b->S[(size_t)i * nb + c] * t[c];
        t[i] = s / b->S[(size_t)i * nb + i];
    }
    int c = 0;                                               /* x_I = y - W x_B, four columns */
    for (; c + 4 <= nb; c += 4) {                            /* a pass (y read and written once) */
        const double *w0 = b->W + (size_t)c * ni, *w1 = w0 + ni, *w2 = w1 + ni, *w3 = w2 + ni;
        const double t0 = t[c], t1 = t[c + 1], t2 = t[c + 2], t3 = t[c + 3];
        for (int i = 0; i < ni; i++) y[i] -= (w0[i] * t0 + w1[i] * t1) + (w2[i] * t2 + w3[i] * t3);
    }
    for (; c < nb; c++) {
        const double *w = b->W + (size_t)c * ni, tc = t[c];
        for (int i = 0; i < ni; i++) y[i] -= w[i] * tc;
    }
    for (int i = 0; i < ni; i++) rhs[b->inner_cols[i]] = y[i];
    for (int k = 0; k < nb; k++) rhs[b->border_cols[k]] = t[k];
    return FB_OK;
}

void fb_blu_bandwidth(const fb_blu *b, int *kl, int *ku) { fb_lu_bandwidth(b->lu, kl, ku); }

int fb_blu_border(const fb_blu *b) { return b ? b->nb : 0; }

size_t fb_blu_memory(const fb_blu *b) { return b ? b->bytes + fb_lu_memory(b->lu) : 0; }
