/* fb_base.h: what every translation unit of fmu_src includes (through fb_dae.h, fb_data.h,
 * lu.h, kinematics.h or fmi_common.h) before anything else of its own.
 *
 * - The public contract (status codes, limits) and the namespace of source FMUs
 *   (../include/fb_engine.h, ../include/fb_namespace.h).
 * - Old-glibc portability: on glibc the maths functions whose symbol got a new version after
 *   glibc 2.17 (pow, exp, log, exp2, log2: GLIBC_2.29, their faster implementations) are bound
 *   to the version every glibc since the architecture's first has (x86-64: GLIBC_2.2.5, AArch64:
 *   GLIBC_2.17), so a binary built on a new system loads on RHEL/Rocky 8, Debian 10 and Ubuntu
 *   18.04.  The old symbols are the same functions with the System V error handling around them
 *   (no other result); tests/c checks `objdump -T` lists no GLIBC_2.18 or later symbol.
 * - The one conversion of a double to an integer: fb_d2i, range-checked first (converting an
 *   out-of-range or NaN double to an integer type is undefined behaviour, C99 6.3.1.4).  No other
 *   floating-to-integer conversion is written in fmu_src (tests/c checks it in clang's AST, and
 *   the sanitizer runs include -fsanitize=float-cast-overflow).
 * C99, libc and libm only.
 */
#ifndef FB_BASE_H
#define FB_BASE_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h> /* (defines __GLIBC__ on glibc) */

#include "../include/fb_engine.h"

#if defined(__GLIBC__) && (defined(__x86_64__) || defined(__aarch64__)) && !defined(FB_NO_SYMVER)
#if defined(__x86_64__)
#define FB_GLIBC_PIN(f) __asm__(".symver " #f "," #f "@GLIBC_2.2.5")
#else
#define FB_GLIBC_PIN(f) __asm__(".symver " #f "," #f "@GLIBC_2.17")
#endif
FB_GLIBC_PIN(pow);
FB_GLIBC_PIN(exp);
FB_GLIBC_PIN(log);
FB_GLIBC_PIN(exp2);
FB_GLIBC_PIN(log2);
#endif

/* *out = x converted to int, if x is within [lo, hi] (so finite): returns 0; else returns 1
 * and leaves *out alone.  The fraction is truncated (pass ceil(x) or floor(x) to round). */
static inline int fb_d2i(double x, int lo, int hi, int *out)
{
    if (!(x >= (double)lo && x <= (double)hi)) return 1;
    *out = (int)x;
    return 0;
}

/* 1 if x is integral and within [lo, hi] (so finite): the check of a count or a flag stored as
 * a double (options, saved states) before fb_d2i converts it. */
static inline int fb_is_int_in(double x, int lo, int hi)
{
    return x >= (double)lo && x <= (double)hi && x == floor(x);
}

#endif
