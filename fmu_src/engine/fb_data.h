/* Model data: a table of named arrays (float64 or int32), read from the versioned file that
 * flexbeam.engine.datafile writes, or assembled in memory by a caller (tests).
 *
 * File format, version 1 (all little-endian):
 *   8 bytes  magic "FBMODEL\0"
 *   uint32   format version (1)
 *   uint32   number of arrays
 *   per array:
 *     uint16 name length L, L bytes of name (no terminator), uint8 dtype (0 float64, 1 int32),
 *     uint8 ndim (0..4), int64 shape[ndim], zero padding to a multiple of 8 bytes from the
 *     file start, then the data (C order)
 *   uint64   FNV-1a 64-bit hash of every byte before it
 * Scalars are arrays of ndim 0.  Names are dotted paths ("mesh.T", "aero.strip_b").
 */
#ifndef FB_DATA_H
#define FB_DATA_H

#include <stddef.h>
#include <stdint.h>

#define FB_DTYPE_F64 0
#define FB_DTYPE_I32 1
#define FB_DATA_NAME_LEN 64           /* bytes of a name, its NUL included */
#define FB_F64 FB_DTYPE_F64
#define FB_I32 FB_DTYPE_I32
#define FB_NAME_LEN FB_DATA_NAME_LEN
#define FB_DATA_VERSION 1
#define FB_DATA_MAGIC "FBMODEL"       /* then a NUL: 8 bytes */
#define FB_DATA_MAX_NDIM 4
/* The checksum: FNV-1a 64 with this offset basis and prime (fb_fnv1a). */
#define FB_FNV_OFFSET 1469598103934665603u
#define FB_FNV_PRIME 1099511628211u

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
int fb_data_read(const char *path, fb_data *out, char *msg);
/* Parse a model image held in memory (the bytes are copied). */
int fb_data_parse(const unsigned char *bytes, size_t len, fb_data *out, char *msg);
void fb_data_free(fb_data *d);

/* Look up an array by name: NULL if absent. */
const fb_entry *fb_data_get(const fb_data *d, const char *name);
/* Typed look-ups that check dtype and size (expected < 0: any size); NULL with a message
 * naming the array otherwise. */
const double *fb_data_f64(const fb_data *d, const char *name, int64_t expected, char *msg);
const int32_t *fb_data_i32(const fb_data *d, const char *name, int64_t expected, char *msg);
/* A scalar (ndim 0 or size 1) as double / int; returns 0 on success. */
int fb_data_scalar(const fb_data *d, const char *name, double *value, char *msg);
int fb_data_int(const fb_data *d, const char *name, int *value, char *msg);

uint64_t fb_fnv1a(const unsigned char *p, size_t n);

#endif
