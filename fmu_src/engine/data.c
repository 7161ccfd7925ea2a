/* Model data images: see ../include/fb_engine.h ("model data image") for the format. */
#include "fb_data.h"
#include "fb_dae.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

uint64_t fb_fnv1a(const unsigned char *p, size_t n)
{
    uint64_t h = (uint64_t)FB_FNV_OFFSET;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= (uint64_t)FB_FNV_PRIME;
    }
    return h;
}

static uint64_t rd_u(const unsigned char *p, int nbytes)
{
    uint64_t v = 0;
    for (int i = nbytes - 1; i >= 0; i--) v = (v << 8) | p[i];
    return v;
}

int fb_data_parse(const unsigned char *bytes, size_t len, fb_data *out, char *msg)
{
    memset(out, 0, sizeof *out);
    if (!bytes || len < 24 || memcmp(bytes, FB_DATA_MAGIC, 8) != 0) {
        snprintf(msg, FB_MSG_LEN, "not a flexbeam model file (bad magic or too short: %zu bytes)", len);
        return FB_ERR_DATA;
    }
    uint32_t version = (uint32_t)rd_u(bytes + 8, 4);
    if (version != FB_DATA_VERSION) {
        snprintf(msg, FB_MSG_LEN, "model file format version %u, this engine reads version %d: rebuild the "
                 "model data with the matching flexbeam", version, FB_DATA_VERSION);
        return FB_ERR_DATA;
    }
    uint64_t stored = rd_u(bytes + len - 8, 8);
    if (fb_fnv1a(bytes, len - 8) != stored) {
        snprintf(msg, FB_MSG_LEN, "model file checksum mismatch: the file is truncated or corrupted");
        return FB_ERR_DATA;
    }
    uint32_t count = (uint32_t)rd_u(bytes + 12, 4);
    if (count > (len - 24) / 5 || count > INT32_MAX) { /* an entry takes 5 bytes at least */
        snprintf(msg, FB_MSG_LEN, "model file is malformed (%u arrays announced in %zu bytes)", count, len);
        return FB_ERR_DATA;
    }
    unsigned char *buf = malloc(len);
    fb_entry *e = calloc(count ? count : 1, sizeof *e);
    if (!buf || !e) {
        free(buf);
        free(e);
        snprintf(msg, FB_MSG_LEN, "out of memory reading model data (%zu bytes)", len);
        return FB_ERR_MEMORY;
    }
    memcpy(buf, bytes, len);
    size_t pos = 16, end = len - 8;
    for (uint32_t i = 0; i < count; i++) {
        if (pos + 2 > end) goto truncated;
        size_t L = (size_t)rd_u(buf + pos, 2);
        pos += 2;
        if (L == 0 || L >= FB_NAME_LEN || pos + L + 2 > end) goto truncated;
        memcpy(e[i].name, buf + pos, L);
        e[i].name[L] = '\0';
        pos += L;
        e[i].dtype = buf[pos];
        e[i].ndim = buf[pos + 1];
        pos += 2;
        if ((e[i].dtype != FB_F64 && e[i].dtype != FB_I32) || e[i].ndim > 4 || pos + 8 * (size_t)e[i].ndim > end)
            goto truncated;
        /* every size checked before it is used: each dimension below the image's length, the
         * running product of them within the bytes left (checked before each multiplication: no
         * int64 overflow), then the data */
        int64_t size = 1;
        const int64_t elem = e[i].dtype == FB_F64 ? 8 : 4;
        for (int k = 0; k < e[i].ndim; k++) {
            uint64_t dim = rd_u(buf + pos, 8);
            pos += 8;
            if (dim > (uint64_t)len) goto truncated;
            e[i].shape[k] = (int64_t)dim;
            if (e[i].shape[k] != 0 && size > (int64_t)(end - pos) / e[i].shape[k]) goto truncated;
            size *= e[i].shape[k];
        }
        e[i].size = size;
        pos = (pos + 7) & ~(size_t)7;
        if (pos > end || size > (int64_t)((end - pos) / (size_t)elem)) goto truncated;
        size_t nbytes = (size_t)size * (size_t)elem;
        e[i].data = buf + pos;
        pos += nbytes;
    }
    out->count = (int)count;
    out->entries = e;
    out->owned = buf;
    return FB_OK;
truncated:
    free(buf);
    free(e);
    snprintf(msg, FB_MSG_LEN, "model file is malformed (array table runs past the end)");
    return FB_ERR_DATA;
}

int fb_data_read(const char *path, fb_data *out, char *msg)
{
    memset(out, 0, sizeof *out);
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(msg, FB_MSG_LEN, "cannot open model file '%s'", path);
        return FB_ERR_DATA;
    }
    if (fseek(f, 0, SEEK_END) != 0) {
        fclose(f);
        snprintf(msg, FB_MSG_LEN, "cannot read model file '%s'", path);
        return FB_ERR_DATA;
    }
    long n = ftell(f);
    rewind(f);
    unsigned char *bytes = n > 0 ? malloc((size_t)n) : NULL;
    if (!bytes || fread(bytes, 1, (size_t)n, f) != (size_t)n) {
        free(bytes);
        fclose(f);
        snprintf(msg, FB_MSG_LEN, "cannot read model file '%s' (%ld bytes)", path, n);
        return FB_ERR_DATA;
    }
    fclose(f);
    int rc = fb_data_parse(bytes, (size_t)n, out, msg);
    free(bytes);
    return rc;
}

void fb_data_free(fb_data *d)
{
    if (!d) return;
    if (d->owned) {
        free(d->entries);
        free(d->owned);
    }
    d->entries = NULL;
    d->owned = NULL;
    d->count = 0;
}

const fb_entry *fb_data_get(const fb_data *d, const char *name)
{
    for (int i = 0; i < d->count; i++)
        if (strcmp(d->entries[i].name, name) == 0) return &d->entries[i];
    return NULL;
}

static const fb_entry *typed(const fb_data *d, const char *name, int dtype, int64_t expected, char *msg)
{
    const fb_entry *e = fb_data_get(d, name);
    if (!e) {
        snprintf(msg, FB_MSG_LEN, "model data has no array '%s'", name);
        return NULL;
    }
    if (e->dtype != dtype) {
        snprintf(msg, FB_MSG_LEN, "model array '%s' is %s, expected %s", name, e->dtype == FB_F64 ? "float64" : "int32",
                 dtype == FB_F64 ? "float64" : "int32");
        return NULL;
    }
    if (expected >= 0 && e->size != expected) {
        snprintf(msg, FB_MSG_LEN, "model array '%s' has %lld entries, expected %lld", name, (long long)e->size,
                 (long long)expected);
        return NULL;
    }
    return e;
}

const double *fb_data_f64(const fb_data *d, const char *name, int64_t expected, char *msg)
{
    const fb_entry *e = typed(d, name, FB_F64, expected, msg);
    return e ? (const double *)e->data : NULL;
}

const int32_t *fb_data_i32(const fb_data *d, const char *name, int64_t expected, char *msg)
{
    const fb_entry *e = typed(d, name, FB_I32, expected, msg);
    return e ? (const int32_t *)e->data : NULL;
}

int fb_data_scalar(const fb_data *d, const char *name, double *value, char *msg)
{
    const fb_entry *e = fb_data_get(d, name);
    if (e && e->dtype == FB_I32 && e->size == 1) {
        *value = (double)*(const int32_t *)e->data;
        return FB_OK;
    }
    const double *p = fb_data_f64(d, name, 1, msg);
    if (!p) return FB_ERR_DATA;
    *value = p[0];
    return FB_OK;
}

int fb_data_int(const fb_data *d, const char *name, int *value, char *msg)
{
    const int32_t *p = fb_data_i32(d, name, 1, msg);
    if (!p) return FB_ERR_DATA;
    *value = (int)p[0];
    return FB_OK;
}
