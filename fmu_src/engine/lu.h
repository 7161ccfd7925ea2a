/* Sparse direct solver for the Newton matrix A = a E + dR/dx in a fixed CSC pattern.
 *
 * At creation the pattern is ordered once:
 *   1. a maximum transversal (row permutation putting a structural nonzero on every diagonal
 *      position; depth-first augmenting paths with cheap assignment, Duff 1981), because the
 *      DAE's equation and unknown numberings are unrelated and its diagonal has zeros;
 *   2. reverse Cuthill-McKee (George & Liu 1981) on the symmetrised pattern of the row-permuted
 *      matrix, from a pseudo-peripheral vertex of each connected component.
 * The permuted matrix is then factorised as a band matrix with kl sub- and ku super-diagonals
 * by Gaussian elimination with partial pivoting inside the band (row interchanges widen the
 * upper band to kl + ku, as in LAPACK's dgbtrf storage scheme).
 *
 * All memory is allocated by fb_lu_create; factor and solve allocate nothing.
 * C99, libc and libm only.
 */
#ifndef FB_LU_H
#define FB_LU_H

#include "fb_base.h" /* first: the contract, the namespace */

#include <stddef.h>

typedef struct fb_lu fb_lu;

/* Check an n x n CSC pattern (colptr[n + 1], rowidx[colptr[n]]): n > 0, colptr[0] = 0 and
 * non-decreasing, rows in range and strictly increasing within every column.  FB_OK or
 * FB_ERR_INPUT with the reason in msg (FB_MSG_LEN bytes, may be NULL), prefixed by who. */
FB_NODISCARD int fb_csc_check(int n, const int *colptr, const int *rowidx, const char *who, char *msg);

/* Order the n x n pattern (colptr[n + 1], rowidx[colptr[n]], rows strictly increasing within a
 * column) and allocate the band factor.  Returns FB_OK, FB_ERR_INPUT (malformed pattern),
 * FB_ERR_SINGULAR (structurally singular: no transversal) or FB_ERR_MEMORY; msg (FB_MSG_LEN
 * bytes, may be NULL) says why. */
FB_NODISCARD int fb_lu_create(int n, const int *colptr, const int *rowidx, fb_lu **out, char *msg);

/* Free everything (NULL is allowed). */
void fb_lu_free(fb_lu *lu);

/* Factorise the matrix whose values are vals[nnz] in pattern order.  Returns FB_OK or
 * FB_ERR_SINGULAR (an exactly zero pivot: the factor is then invalid). */
FB_NODISCARD int fb_lu_factor(fb_lu *lu, const double *vals);

/* Solve A x = b in place (b[n] becomes x) with the last successful factor.  Returns FB_OK or
 * FB_ERR_STATE (no valid factor). */
FB_NODISCARD int fb_lu_solve(fb_lu *lu, double *b);

/* Lower and upper bandwidth of the ordered matrix (before pivoting). */
void fb_lu_bandwidth(const fb_lu *lu, int *kl, int *ku);

/* Bytes allocated by fb_lu_create (for reports). */
size_t fb_lu_memory(const fb_lu *lu);

/* Position of the ordered matrix's row and column of original row i / column j:
 * rpos[n], cpos[n] copied out (either may be NULL), for tests and diagnostics. */
void fb_lu_ordering(const fb_lu *lu, int *rpos, int *cpos);

#endif
