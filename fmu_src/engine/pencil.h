/* Shifted factorisations of a matrix pencil J - s M (s complex) on a fixed sparse pattern, and
 * the local root searches of flutter sweeps on them (flexbeam/analysis/flutter_track.py's
 * local_roots: shift-and-invert Arnoldi), hundreds of them on one pattern per sweep.
 *
 * The pattern is given with its columns already in a fill-reducing order (column k of the
 * factorised matrix is column perm[k] of J and M).  Each factorisation is a left-looking sparse
 * LU with partial pivoting by rows ([GP88], docs/references.md: a depth-first search of the
 * graph of L gives each column's non-zeros in topological order, then a sparse triangular
 * solve), in complex arithmetic with the real and imaginary parts interleaved (a real shift and
 * real values stay real to the last bit: every imaginary part is an exact zero).  Its cost is
 * proportional to the arithmetic on the non-zeros, a few ten thousand operations for beam pencils.
 *
 * A factorisation first tries the pattern and pivot order of an earlier one (a numeric
 * refactorisation, no search: about half the cost), from the slot whose shift was nearest, and
 * searches for pivots afresh only when a pivot falls below a tenth of its column's largest
 * candidate (threshold partial pivoting).  The slots keep the orders of the last few distinct
 * shift regions: a sweep follows each root with nearby shifts from speed to speed.
 *
 * Vectors are complex, interleaved (re, im) of length 2 n, in the unknowns' own order.  All
 * memory is allocated by fb_pencil_create; nothing else allocates.  The factors' capacity (non-
 * zeros of L and U together, per slot) is fixed there: a factorisation that needs more returns
 * FB_ERR_MEMORY and the caller creates the object again with more.  C99, libc and libm only.
 */
#ifndef FB_PENCIL_H
#define FB_PENCIL_H

#include "fb_base.h" /* first: the contract, the namespace */

typedef struct fb_pencil fb_pencil;

#define FB_PENCIL_MAX_DIM 32 /* largest Krylov dimension of fb_pencil_search */

/* The n x n pattern (colptr[n + 1], rowidx[colptr[n]], rows strictly increasing within a
 * column) in the factorisation's column order, perm[n] (a permutation of 0..n-1: column k of the
 * pattern is unknown perm[k]) and capacity, the non-zeros of L and U together that the factors
 * may take (at least colptr[n] + n) in each of slots (1 to 64) kept pivot orders.  FB_OK,
 * FB_ERR_INPUT (malformed) or FB_ERR_MEMORY; msg (FB_MSG_LEN bytes, may be NULL) says why. */
FB_NODISCARD int fb_pencil_create(int n, const int *colptr, const int *rowidx, const int *perm, int capacity,
                                  int slots, fb_pencil **out, char *msg);

/* Free everything (NULL is allowed). */
void fb_pencil_free(fb_pencil *p);

/* Factorise J - (s_re + i s_im) M, jd and md the values of J and M in pattern order.  FB_OK,
 * FB_ERR_SINGULAR (a column without a non-zero pivot), FB_ERR_MEMORY (more fill than the
 * capacity) or FB_ERR_NONFINITE (a value or the shift not finite); on an error no factor is
 * held. */
FB_NODISCARD int fb_pencil_factor(fb_pencil *p, const double *jd, const double *md, double s_re, double s_im);

/* Solve (J - s M) x = b in place (x[2 n]: b on entry, x on return) with the factor held.
 * FB_OK or FB_ERR_STATE (no factor). */
FB_NODISCARD int fb_pencil_solve(fb_pencil *p, double *x);

/* Backward errors ||D_r^-1 (J - lam_c M) x_c|| / ((norm_j + |lam_c| norm_m) ||D_x^-1 x_c||) of k
 * pairs (lam[2 k] complex, X n x k row-major complex), D_x = diag(xscale), D_r = diag(rscale),
 * norm_j and norm_m the scaled norms of J and M: out[k].  Uses the work vectors only (the factor
 * held stays).  FB_OK or FB_ERR_INPUT. */
FB_NODISCARD int fb_pencil_residual(fb_pencil *p, const double *jd, const double *md, const double *xscale,
                                    const double *rscale, double norm_j, double norm_m, const double *lam,
                                    const double *X, int k, double *out);

/* One local search (flexbeam.analysis.flutter_track.local_roots): factorise J - s M, then up to
 * dim (3 <= dim <= FB_PENCIL_MAX_DIM, dim < n) Arnoldi steps from v0 (complex[2 n], unscaled;
 * with real != 0 the shift and v0 are taken real and so is every result).  With has_target,
 * from the third step on, the Ritz pair best correlated with v0 (its squared component along
 * v0 minus 1e-3 |lambda - target| / (1 + |target|)) is checked after each step, and the steps
 * stop once its backward error (fb_pencil_residual, norm_j and norm_m the scaled norms) is below
 * 1e-12.  Then the Ritz pairs of the basis built: lam[count] (complex), their vectors (rows of
 * vec, count x n complex, unscaled) and res[count], the backward error of the pairs whose
 * Arnoldi estimate |H(m, m-1) y_m| / |theta| is below 1e-8 and 1.0 for the others; nearest the
 * shift first.  The Ritz values come from the Hessenberg matrix's Schur form (complex shifted
 * QR).  FB_OK, FB_ERR_INPUT, an fb_pencil_factor error, or FB_ERR_NEWTON (the small
 * eigenproblem's QR iteration did not converge). */
FB_NODISCARD int fb_pencil_search(fb_pencil *p, const double *jd, const double *md, const double *xscale,
                                  const double *rscale, double norm_j, double norm_m, double s_re, double s_im,
                                  const double *v0, int real, int dim, int has_target, double t_re, double t_im,
                                  double *lam, double *vec, double *res, int *count);

/* Sign of det(J - s M) of the factor held, for a real shift: +1 or -1; 0 when no factor is
 * held or the shift was complex. */
int fb_pencil_det_sign(const fb_pencil *p);

/* Non-zeros of L and U of the factor held (0 without one), for reports and tests. */
int fb_pencil_fill(const fb_pencil *p);

/* Factorisations so far with a pivot search (full) and on the held pivot order (refactored). */
void fb_pencil_counts(const fb_pencil *p, long *full, long *refactored);

#endif
