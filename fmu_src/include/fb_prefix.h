/* fb_prefix.h: the model identifier of a source FMU, the prefix of its external names.
 *
 * The FMU builder writes this file into the FMU's sources/include/ as
 *     #define FB_PREFIX <modelIdentifier>_
 * and FMI2_FUNCTION_PREFIX / FMI3_FUNCTION_PREFIX the same (FMI 2.0.5 section 2.1.1: the FMU's
 * C files define the prefix; FMI 3.0.2 section 2.2.1 allows it there or on the command line), so
 * the sources of several FMUs link into one program: fb_namespace.h prefixes every other
 * external name of the engine and the wrapper with FB_PREFIX.  A shared library is built with
 * FMI2_OVERRIDE_FUNCTION_PREFIX / FMI3_OVERRIDE_FUNCTION_PREFIX defined (the standard names
 * exported, everything else hidden).  Here, in the repository, no prefix: the Python engine
 * library is a shared library. */
#ifndef FB_PREFIX_H
#define FB_PREFIX_H
#endif
