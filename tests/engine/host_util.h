/* What the engine's C test programs share (engine_check.c, model_host.c, trim_check.c): reading
 * a whole file, the image and expected-values arguments, and counting failed checks
 * (HOST_UTIL_NO_CHECK defined: the file reading alone).
 * Test code only. */
#ifndef FB_TESTS_HOST_UTIL_H
#define FB_TESTS_HOST_UTIL_H

#include <stdio.h>
#include <stdlib.h>

/* The bytes of a file (malloc'ed; NULL if it cannot be read), its length in *len. */
static unsigned char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    rewind(f);
    unsigned char *b = malloc((size_t)n);
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
        free(b);
        b = NULL;
    }
    fclose(f);
    *len = (size_t)n;
    return b;
}

#ifndef HOST_UTIL_NO_CHECK
/* The engine image argv[1] (malloc'ed, its length in *len) and the expected values argv[2]
 * (fb_data.h must be included first); 0, or 2 after printing why (nothing left to free). */
static int read_inputs(char **argv, unsigned char **img, size_t *len, fb_data *ex)
{
    char msg[FB_MSG_LEN];
    *img = slurp(argv[1], len);
    if (!*img || fb_data_read(argv[2], ex, msg)) {
        printf("cannot read the input files: %s\n", *img ? msg : argv[1]);
        free(*img);
        return 2;
    }
    return 0;
}

/* A check that counts and reports its failure (the program prints "...: N failures"). */
static int failures = 0;

#define CHECK(cond, ...)                                   \
    do {                                                   \
        if (!(cond)) {                                     \
            failures++;                                    \
            printf("FAIL line %d: ", __LINE__);            \
            printf(__VA_ARGS__);                           \
            printf("\n");                                  \
        }                                                  \
    } while (0)
#endif

#endif
