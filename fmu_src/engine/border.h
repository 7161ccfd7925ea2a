/* Sparse direct solver with a dense border: the band LU of lu.c for a matrix whose few rows and
 * columns coupled to everything (the lifting line's unknowns and equations: every strip's induced
 * velocity on every circulation, flexbeam/aero/lifting_line.py) are split off.
 *
 * With the border rows r_B and columns c_B (nb each) and the rest I,
 *     A = [A_II A_IB; A_BI A_BB],   S = A_BB - A_BI A_II^-1 A_IB   (nb x nb, dense),
 * fb_blu_factor factorises A_II by lu.c (its pattern ordered once, banded as without the border),
 * forms W = A_II^-1 A_IB (ni x nb, kept) by nb solves with it, S from W, and factorises S by
 * Gaussian elimination with partial pivoting; fb_blu_solve then takes one solve with A_II and one
 * with S:
 *     y = A_II^-1 b_I,  x_B = S^-1 (b_B - A_BI y),  x_I = y - W x_B.
 * nb = 0 is lu.c itself.  All memory is allocated by fb_blu_create.  C99, libc and libm only.
 */
#ifndef FB_BORDER_H
#define FB_BORDER_H

#include "fb_base.h" /* first: the contract, the namespace */

#include <stddef.h>

typedef struct fb_blu fb_blu;

/* The n x n pattern (as fb_lu_create) with the border rows brows[nb] and columns bcols[nb]
 * (distinct, in range; NULL when nb = 0).  FB_OK or an fb_lu_create error, msg says why. */
FB_NODISCARD int fb_blu_create(int n, const int *colptr, const int *rowidx, int nb, const int *brows, const int *bcols,
                  fb_blu **out, char *msg);
void fb_blu_free(fb_blu *b);
/* Factorise the matrix of values vals[nnz] (pattern order): FB_OK or FB_ERR_SINGULAR. */
FB_NODISCARD int fb_blu_factor(fb_blu *b, const double *vals);
/* Solve A x = rhs in place with the last factor: FB_OK or FB_ERR_STATE. */
FB_NODISCARD int fb_blu_solve(fb_blu *b, double *rhs);
/* Bandwidths of the banded block, the border's size, bytes allocated. */
void fb_blu_bandwidth(const fb_blu *b, int *kl, int *ku);
int fb_blu_border(const fb_blu *b);
size_t fb_blu_memory(const fb_blu *b);

#endif
