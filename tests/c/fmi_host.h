/* A small FMI 2.0 / 3.0 co-simulation importer for the C test hosts (regressions, fuzzer):
 * one struct of function pointers loaded with dlopen from an extracted FMU, and thin calls that
 * hide the version.  Header-only (static functions); C99 plus dlopen (POSIX).
 * The last message an FMU logged is kept in fh_last_message (what the checks match). */
#ifndef FMI_HOST_H
#define FMI_HOST_H

#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

static char fh_last_message[2048];
static int fh_messages, fh_quiet = 1;

static inline void fh_log2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String cat, fmi2String msg,
                    ...)
{
    (void)env; (void)name; (void)cat;
    fh_messages++;
    snprintf(fh_last_message, sizeof fh_last_message, "%s", msg ? msg : "");
    if (!fh_quiet) fprintf(stderr, "[fmu %d] %s\n", (int)status, fh_last_message);
}

static inline void fh_log3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String cat, fmi3String msg)
{
    (void)env; (void)cat;
    fh_messages++;
    snprintf(fh_last_message, sizeof fh_last_message, "%s", msg ? msg : "");
    if (!fh_quiet) fprintf(stderr, "[fmu %d] %s\n", (int)status, fh_last_message);
}

typedef struct {
    int v;                       /* FMI version: 2 or 3 */
    void *lib;
    char dir[4096], resources[4096];
    const char *token;
    fmi2InstantiateTYPE *i2; fmi2FreeInstanceTYPE *free2; fmi2SetupExperimentTYPE *setup2;
    fmi2EnterInitializationModeTYPE *enter2; fmi2ExitInitializationModeTYPE *exit2; fmi2DoStepTYPE *step2;
    fmi2GetRealTYPE *get2; fmi2SetRealTYPE *set2; fmi2TerminateTYPE *term2; fmi2ResetTYPE *reset2;
    fmi2GetFMUstateTYPE *gs2; fmi2SetFMUstateTYPE *ss2; fmi2FreeFMUstateTYPE *fs2;
    fmi2SerializedFMUstateSizeTYPE *sz2; fmi2SerializeFMUstateTYPE *ser2; fmi2DeSerializeFMUstateTYPE *de2;
    fmi2GetRealStatusTYPE *rs2;
    fmi3InstantiateCoSimulationTYPE *i3; fmi3FreeInstanceTYPE *free3; fmi3EnterInitializationModeTYPE *enter3;
    fmi3ExitInitializationModeTYPE *exit3; fmi3DoStepTYPE *step3; fmi3GetFloat64TYPE *get3;
    fmi3SetFloat64TYPE *set3; fmi3TerminateTYPE *term3; fmi3ResetTYPE *reset3; fmi3GetFMUStateTYPE *gs3;
    fmi3SetFMUStateTYPE *ss3; fmi3FreeFMUStateTYPE *fs3; fmi3SerializedFMUStateSizeTYPE *sz3;
    fmi3SerializeFMUStateTYPE *ser3; fmi3DeserializeFMUStateTYPE *de3;
} fh_fmu;

static fmi2CallbackFunctions fh_callbacks2 = {fh_log2, calloc, free, NULL, NULL};

static void *fh_sym(fh_fmu *f, const char *name)
{
    void *p = dlsym(f->lib, name);
    if (!p) {
        fprintf(stderr, "missing symbol %s\n", name);
        exit(2);
    }
    return p;
}

/* Load the binary of the FMU extracted in dir (model identifier id); 0 on success. */
static inline int fh_load(fh_fmu *f, int version, const char *dir, const char *id, const char *token)
{
    memset(f, 0, sizeof *f);
    f->v = version;
    f->token = token;
    snprintf(f->dir, sizeof f->dir, "%s", dir);
    char path[4200];
    snprintf(path, sizeof path, "%s/binaries/%s/%s.so", dir, version == 2 ? "linux64" : "x86_64-linux", id);
    f->lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!f->lib) {
        fprintf(stderr, "dlopen %s: %s\n", path, dlerror());
        return 1;
    }
    if (version == 2) {
        snprintf(f->resources, sizeof f->resources, "file://%s/resources", dir);
        f->i2 = fh_sym(f, "fmi2Instantiate"); f->free2 = fh_sym(f, "fmi2FreeInstance");
        f->setup2 = fh_sym(f, "fmi2SetupExperiment"); f->enter2 = fh_sym(f, "fmi2EnterInitializationMode");
        f->exit2 = fh_sym(f, "fmi2ExitInitializationMode"); f->step2 = fh_sym(f, "fmi2DoStep");
        f->get2 = fh_sym(f, "fmi2GetReal"); f->set2 = fh_sym(f, "fmi2SetReal"); f->term2 = fh_sym(f, "fmi2Terminate");
        f->reset2 = fh_sym(f, "fmi2Reset"); f->gs2 = fh_sym(f, "fmi2GetFMUstate"); f->ss2 = fh_sym(f, "fmi2SetFMUstate");
        f->fs2 = fh_sym(f, "fmi2FreeFMUstate"); f->sz2 = fh_sym(f, "fmi2SerializedFMUstateSize");
        f->ser2 = fh_sym(f, "fmi2SerializeFMUstate"); f->de2 = fh_sym(f, "fmi2DeSerializeFMUstate");
        f->rs2 = fh_sym(f, "fmi2GetRealStatus");
    } else {
        snprintf(f->resources, sizeof f->resources, "%s/resources/", dir);
        f->i3 = fh_sym(f, "fmi3InstantiateCoSimulation"); f->free3 = fh_sym(f, "fmi3FreeInstance");
        f->enter3 = fh_sym(f, "fmi3EnterInitializationMode"); f->exit3 = fh_sym(f, "fmi3ExitInitializationMode");
        f->step3 = fh_sym(f, "fmi3DoStep"); f->get3 = fh_sym(f, "fmi3GetFloat64"); f->set3 = fh_sym(f, "fmi3SetFloat64");
        f->term3 = fh_sym(f, "fmi3Terminate"); f->reset3 = fh_sym(f, "fmi3Reset");
        f->gs3 = fh_sym(f, "fmi3GetFMUState"); f->ss3 = fh_sym(f, "fmi3SetFMUState"); f->fs3 = fh_sym(f, "fmi3FreeFMUState");
        f->sz3 = fh_sym(f, "fmi3SerializedFMUStateSize"); f->ser3 = fh_sym(f, "fmi3SerializeFMUState");
        f->de3 = fh_sym(f, "fmi3DeserializeFMUState");
    }
    return 0;
}

/* An instance (NULL if refused); resources NULL: the FMU's own folder */
static void *fh_instantiate(fh_fmu *f, const char *name, const char *resources)
{
    const char *r = resources ? resources : f->resources;
    if (f->v == 2) return f->i2(name, fmi2CoSimulation, f->token, r, &fh_callbacks2, fmi2False, fmi2False);
    return f->i3(name, f->token, r, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0, NULL, fh_log3, NULL);
}

static inline void fh_free(fh_fmu *f, void *c)
{
    if (f->v == 2) f->free2(c);
    else f->free3(c);
}

/* setup + enter initialisation mode */
static inline int fh_enter(fh_fmu *f, void *c)
{
    if (f->v == 2) {
        int rc = (int)f->setup2(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
        return rc ? rc : (int)f->enter2(c);
    }
    return (int)f->enter3(c, fmi3False, 0.0, 0.0, fmi3False, 0.0);
}

static inline int fh_exit(fh_fmu *f, void *c) { return f->v == 2 ? (int)f->exit2(c) : (int)f->exit3(c); }

static inline int fh_init(fh_fmu *f, void *c)
{
    int rc = fh_enter(f, c);
    return rc ? rc : fh_exit(f, c);
}

static inline int fh_step(fh_fmu *f, void *c, double t, double h)
{
    if (f->v == 2) return (int)f->step2(c, t, h, fmi2True);
    fmi3Boolean ev, term, early;
    fmi3Float64 last;
    return (int)f->step3(c, t, h, fmi3True, &ev, &term, &early, &last);
}

static inline int fh_get(fh_fmu *f, void *c, unsigned vr, double *v)
{
    return f->v == 2 ? (int)f->get2(c, &vr, 1, v) : (int)f->get3(c, &vr, 1, v, 1);
}

static inline int fh_set(fh_fmu *f, void *c, unsigned vr, double v)
{
    return f->v == 2 ? (int)f->set2(c, &vr, 1, &v) : (int)f->set3(c, &vr, 1, &v, 1);
}

static inline int fh_terminate(fh_fmu *f, void *c) { return f->v == 2 ? (int)f->term2(c) : (int)f->term3(c); }
static inline int fh_reset(fh_fmu *f, void *c) { return f->v == 2 ? (int)f->reset2(c) : (int)f->reset3(c); }

/* the FMU's time: fmi2GetRealStatus(fmi2LastSuccessfulTime) / value reference 0 */
static inline int fh_time(fh_fmu *f, void *c, double *t)
{
    return f->v == 2 ? (int)f->rs2(c, fmi2LastSuccessfulTime, t) : fh_get(f, c, 0, t);
}

static inline int fh_get_state(fh_fmu *f, void *c, void **s)
{
    return f->v == 2 ? (int)f->gs2(c, (fmi2FMUstate *)s) : (int)f->gs3(c, (fmi3FMUState *)s);
}

static inline int fh_set_state(fh_fmu *f, void *c, void *s) { return f->v == 2 ? (int)f->ss2(c, s) : (int)f->ss3(c, s); }

static inline int fh_free_state(fh_fmu *f, void *c, void **s)
{
    return f->v == 2 ? (int)f->fs2(c, (fmi2FMUstate *)s) : (int)f->fs3(c, (fmi3FMUState *)s);
}

static inline int fh_state_size(fh_fmu *f, void *c, void *s, size_t *n)
{
    return f->v == 2 ? (int)f->sz2(c, s, n) : (int)f->sz3(c, s, n);
}

static inline int fh_serialize(fh_fmu *f, void *c, void *s, unsigned char *buf, size_t n)
{
    return f->v == 2 ? (int)f->ser2(c, s, (fmi2Byte *)buf, n) : (int)f->ser3(c, s, buf, n);
}

static inline int fh_deserialize(fh_fmu *f, void *c, const unsigned char *buf, size_t n, void **s)
{
    return f->v == 2 ? (int)f->de2(c, (const fmi2Byte *)buf, n, (fmi2FMUstate *)s) : (int)f->de3(c, buf, n, (fmi3FMUState *)s);
}

/* FNV-1a 64 with the standard's offset basis and prime (the images' checksum) */
static inline unsigned long long fh_fnv1a(const unsigned char *p, size_t n)
{
    unsigned long long h = 14695981039346656037ULL;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ULL;
    }
    return h;
}

static inline void fh_put64(unsigned char *p, unsigned long long v)
{
    for (int i = 0; i < 8; i++) p[i] = (unsigned char)(v >> (8 * i));
}

static inline unsigned long long fh_get64(const unsigned char *p)
{
    unsigned long long v = 0;
    for (int i = 0; i < 8; i++) v |= (unsigned long long)p[i] << (8 * i);
    return v;
}

static inline unsigned fh_get32(const unsigned char *p)
{
    return (unsigned)p[0] | (unsigned)p[1] << 8 | (unsigned)p[2] << 16 | (unsigned)p[3] << 24;
}

/* The offset of the engine's image in an FMU state image of n bytes (fmu_src/include/fb_engine.h:
 * a 32-byte header whose bytes 16..23 are the engine image's length, the FMU's doubles, the
 * engine image, an 8-byte checksum), or 0 if the lengths do not fit */
static inline size_t fh_state_engine_offset(const unsigned char *buf, size_t n)
{
    if (n < 48) return 0;
    size_t elen = (size_t)fh_get64(buf + 16);
    return elen < n - 40 ? n - 8 - elen : 0;
}

#endif
