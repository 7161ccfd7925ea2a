/* The contract between the compiled aircraft model and the compiled time stepper.
 *
 * The aircraft DAE is R(xdot, x, u) = E(u) xdot + f(x, u) = 0 with n unknowns and n equations
 * (the layout of flexbeam.state), nu inputs (the layout of System.input_names()).  E(u) and
 * dR/dx share one fixed sparsity pattern, stored column-compressed (CSC: colptr[n + 1], rowidx[nnz],
 * rows sorted within each column), the pattern flexbeam.System assembles in Python.
 *
 * The model side (model.c) fills an fb_dae from model data written by Python; the stepper side
 * (march.c) only calls through it, so it can be tested with any DAE, including one whose callbacks
 * are Python functions.  Every callback returns 0 on success or a nonzero FB_ERR_* code
 * (../include/fb_engine.h).
 * C99, libc and libm only.
 */
#ifndef FB_DAE_H
#define FB_DAE_H

#include "fb_base.h" /* first: the contract's codes (FB_OK, FB_ERR_*, FB_MSG_LEN), the namespace */

#include <stddef.h>

typedef struct fb_dae {
    int n;                 /* unknowns = equations */
    int nu;                /* inputs */
    int nnz;               /* entries of the shared CSC pattern */
    const int *colptr;     /* n + 1 */
    const int *rowidx;     /* nnz */
    void *ctx;             /* owned by the model side */
    /* f(x, u) -> out[n] */
    int (*f)(void *ctx, const double *x, const double *u, double *out);
    /* dR/dx at (x, u), values in pattern order -> vals[nnz] */
    int (*jac)(void *ctx, const double *x, const double *u, double *vals);
    /* E(u), values in pattern order -> vals[nnz] */
    int (*rate)(void *ctx, const double *u, double *vals);
} fb_dae;

#endif
