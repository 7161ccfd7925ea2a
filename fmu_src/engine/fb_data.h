/* Model data: a table of named arrays (float64 or int32), read from the versioned image that
 * flexbeam.engine.datafile writes (its format: ../include/fb_engine.h, "model data image"), or
 * assembled in memory by a caller (tests).  Every size in an image is checked before use: the
 * shape products for overflow, every array within the image.
 */
#ifndef FB_DATA_H
#define FB_DATA_H

#include "fb_base.h" /* first: the contract, the namespace */

#include <stddef.h>
#include <stdint.h>

#define FB_F64 FB_DTYPE_F64
#define FB_I32 FB_DTYPE_I32
#define FB_NAME_LEN FB_DATA_NAME_LEN

typedef struct fb_entry {
    char name[FB_NAME_LEN];
    int dtype;            /* FB_F64 or FB_I32 */
    int ndim;
    int64_t shape[4];
    int64_t size;         /* number of elements */
    const void *data;
} fb_entry;

typedef struct fb_data {
    int count;
    fb_entry *entries;
    void *owned;          /* file buffer when read from a file, else NULL */
} fb_data;

/* Read a model file; 0 or FB_ERR_DATA/FB_ERR_MEMORY with a message in msg (FB_MSG_LEN). */
FB_NODISCARD int fb_data_read(const char *path, fb_data *out, char *msg);
/* Parse a model image held in memory (the bytes are copied). */
FB_NODISCARD int fb_data_parse(const unsigned char *bytes, size_t len, fb_data *out, char *msg);
void fb_data_free(fb_data *d);

/* Look up an array by name: NULL if absent. */
const fb_entry *fb_data_get(const fb_data *d, const char *name);
/* Typed look-ups that check dtype and size (expected < 0: any size); NULL with a message
 * naming the array otherwise. */
const double *fb_data_f64(const fb_data *d, const char *name, int64_t expected, char *msg);
const int32_t *fb_data_i32(const fb_data *d, const char *name, int64_t expected, char *msg);
/* A scalar (ndim 0 or size 1) as double / int; returns 0 on success. */
FB_NODISCARD int fb_data_scalar(const fb_data *d, const char *name, double *value, char *msg);
FB_NODISCARD int fb_data_int(const fb_data *d, const char *name, int *value, char *msg);

uint64_t fb_fnv1a(const unsigned char *p, size_t n);

#endif
