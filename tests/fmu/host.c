/* A minimal C co-simulation host for the flexbeam FMUs (FMI 2.0 or 3.0), run by
 * tests/fmu/test_c_host.py under AddressSanitizer/UBSan.
 *
 *   host VERSION DIR_A ID_A TOKEN_A VR_A DIR_B ID_B TOKEN_B VR_B
 *
 * Loads two different FMUs (extracted in DIR_A, DIR_B; binaries/<platform>/<ID>.so), makes two
 * instances of A and one of B, steps them interleaved, saves a state, steps on, restores it and
 * steps again (the outputs must repeat bit for bit), serialises and reads back the state,
 * checks that garbage state bytes are refused, sets a state into a fresh instance and frees states
 * as fmusim does, resets an instance and runs again, then frees everything and unloads both
 * libraries.  Prints key=value lines; exit 0 on success.
 */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

#define FAIL(...) do { fprintf(stderr, __VA_ARGS__); fprintf(stderr, "\n"); exit(1); } while (0)
#define NSTEP 20
#define H 0.01

static void *sym(void *lib, const char *name)
{
    void *p = dlsym(lib, name);
    if (!p) FAIL("missing symbol %s", name);
    return p;
}

static int logged = 0;

static void host_log2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String cat, fmi2String msg, ...)
{
    (void)env; (void)cat;
    logged++;
    fprintf(stderr, "[%s %d] %s\n", name, (int)status, msg);
}

static void host_log3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String cat, fmi3String msg)
{
    (void)env; (void)cat;
    logged++;
    fprintf(stderr, "[%d] %s\n", (int)status, msg);
}

/* ------------------------------------------------------------------ one FMU, either version */

typedef struct {
    int version;
    void *lib;
    /* FMI 2.0 */
    fmi2InstantiateTYPE *i2;
    fmi2FreeInstanceTYPE *free2;
    fmi2SetupExperimentTYPE *setup2;
    fmi2EnterInitializationModeTYPE *enter2;
    fmi2ExitInitializationModeTYPE *exit2;
    fmi2DoStepTYPE *step2;
    fmi2GetRealTYPE *get2;
    fmi2SetRealTYPE *set2;
    fmi2TerminateTYPE *term2;
    fmi2ResetTYPE *reset2;
    fmi2GetFMUstateTYPE *gs2;
    fmi2SetFMUstateTYPE *ss2;
    fmi2FreeFMUstateTYPE *fs2;
    fmi2SerializedFMUstateSizeTYPE *sz2;
    fmi2SerializeFMUstateTYPE *ser2;
    fmi2DeSerializeFMUstateTYPE *de2;
    /* FMI 3.0 */
    fmi3InstantiateCoSimulationTYPE *i3;
    fmi3FreeInstanceTYPE *free3;
    fmi3EnterInitializationModeTYPE *enter3;
    fmi3ExitInitializationModeTYPE *exit3;
    fmi3DoStepTYPE *step3;
    fmi3GetFloat64TYPE *get3;
    fmi3SetFloat64TYPE *set3;
    fmi3TerminateTYPE *term3;
    fmi3ResetTYPE *reset3;
    fmi3GetFMUStateTYPE *gs3;
    fmi3SetFMUStateTYPE *ss3;
    fmi3FreeFMUStateTYPE *fs3;
    fmi3SerializedFMUStateSizeTYPE *sz3;
    fmi3SerializeFMUStateTYPE *ser3;
    fmi3DeserializeFMUStateTYPE *de3;
    char resources[4096];
    const char *token;
    unsigned vr;
} fmu;

static fmi2CallbackFunctions callbacks2 = {host_log2, calloc, free, NULL, NULL};

static void load(fmu *f, int version, const char *dir, const char *id, const char *token, unsigned vr)
{
    memset(f, 0, sizeof *f);
    f->version = version;
    f->token = token;
    f->vr = vr;
    char path[4096];
    snprintf(path, sizeof path, "%s/binaries/%s/%s.so", dir, version == 2 ? "linux64" : "x86_64-linux", id);
    f->lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!f->lib) FAIL("dlopen %s: %s", path, dlerror());
    if (version == 2) {
        snprintf(f->resources, sizeof f->resources, "file://%s/resources", dir);  /* a raw space: still decoded */
        f->i2 = sym(f->lib, "fmi2Instantiate"); f->free2 = sym(f->lib, "fmi2FreeInstance");
        f->setup2 = sym(f->lib, "fmi2SetupExperiment"); f->enter2 = sym(f->lib, "fmi2EnterInitializationMode");
        f->exit2 = sym(f->lib, "fmi2ExitInitializationMode"); f->step2 = sym(f->lib, "fmi2DoStep");
        f->get2 = sym(f->lib, "fmi2GetReal"); f->term2 = sym(f->lib, "fmi2Terminate");
        f->set2 = sym(f->lib, "fmi2SetReal");
        f->reset2 = sym(f->lib, "fmi2Reset"); f->gs2 = sym(f->lib, "fmi2GetFMUstate");
        f->ss2 = sym(f->lib, "fmi2SetFMUstate"); f->fs2 = sym(f->lib, "fmi2FreeFMUstate");
        f->sz2 = sym(f->lib, "fmi2SerializedFMUstateSize"); f->ser2 = sym(f->lib, "fmi2SerializeFMUstate");
        f->de2 = sym(f->lib, "fmi2DeSerializeFMUstate");
    } else {
        snprintf(f->resources, sizeof f->resources, "%s/resources/", dir);
        f->i3 = sym(f->lib, "fmi3InstantiateCoSimulation"); f->free3 = sym(f->lib, "fmi3FreeInstance");
        f->enter3 = sym(f->lib, "fmi3EnterInitializationMode"); f->exit3 = sym(f->lib, "fmi3ExitInitializationMode");
        f->step3 = sym(f->lib, "fmi3DoStep"); f->get3 = sym(f->lib, "fmi3GetFloat64");
        f->set3 = sym(f->lib, "fmi3SetFloat64");
        f->term3 = sym(f->lib, "fmi3Terminate"); f->reset3 = sym(f->lib, "fmi3Reset");
        f->gs3 = sym(f->lib, "fmi3GetFMUState"); f->ss3 = sym(f->lib, "fmi3SetFMUState");
        f->fs3 = sym(f->lib, "fmi3FreeFMUState"); f->sz3 = sym(f->lib, "fmi3SerializedFMUStateSize");
        f->ser3 = sym(f->lib, "fmi3SerializeFMUState"); f->de3 = sym(f->lib, "fmi3DeserializeFMUState");
    }
}

static void *instantiate(fmu *f, const char *name)
{
    void *c = f->version == 2
        ? (void *)f->i2(name, fmi2CoSimulation, f->token, f->resources, &callbacks2, fmi2False, fmi2False)
        : (void *)f->i3(name, f->token, f->resources, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0, NULL, host_log3,
                        NULL);
    if (!c) FAIL("instantiate %s failed", name);
    return c;
}

static void initialise(fmu *f, void *c)
{
    int rc = f->version == 2
        ? (f->setup2(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) || f->enter2(c) || f->exit2(c))
        : (f->enter3(c, fmi3False, 0.0, 0.0, fmi3False, 0.0) || f->exit3(c));
    if (rc) FAIL("initialisation failed");
}

static int step(fmu *f, void *c, double t, double h)
{
    if (f->version == 2) return f->step2(c, t, h, fmi2True);
    fmi3Boolean ev, term, early;
    fmi3Float64 last;
    int rc = f->step3(c, t, h, fmi3True, &ev, &term, &early, &last);
    if (!rc && (ev || term || early || last != t + h)) FAIL("fmi3DoStep early-return arguments wrong");
    return rc;
}

static double value(fmu *f, void *c)
{
    double v = NAN;
    unsigned vr = f->vr;
    int rc = f->version == 2 ? f->get2(c, &vr, 1, &v) : f->get3(c, &vr, 1, &v, 1);
    if (rc) FAIL("get failed");
    return v;
}

static void *get_state(fmu *f, void *c)
{
    void *s = NULL;
    int rc = f->version == 2 ? f->gs2(c, (fmi2FMUstate *)&s) : f->gs3(c, (fmi3FMUState *)&s);
    if (rc || !s) FAIL("get state failed");
    return s;
}

static void set_state(fmu *f, void *c, void *s)
{
    if (f->version == 2 ? f->ss2(c, s) : f->ss3(c, s)) FAIL("set state failed");
}

static void free_state(fmu *f, void *c, void *s)
{
    if (f->version == 2 ? f->fs2(c, (fmi2FMUstate *)&s) : f->fs3(c, (fmi3FMUState *)&s)) FAIL("free state failed");
}

/* serialise s, read it back (a new state), and refuse truncated / flipped bytes */
static void *round_trip(fmu *f, void *c, void *s)
{
    size_t n = 0;
    if (f->version == 2 ? f->sz2(c, s, &n) : f->sz3(c, s, &n)) FAIL("state size failed");
    unsigned char *buf = malloc(n);
    if (!buf) FAIL("oom");
    if (f->version == 2 ? f->ser2(c, s, (fmi2Byte *)buf, n) : f->ser3(c, s, buf, n)) FAIL("serialise failed");
    void *back = NULL;
    int rc = f->version == 2 ? f->de2(c, (const fmi2Byte *)buf, n, (fmi2FMUstate *)&back)
                             : f->de3(c, buf, n, (fmi3FMUState *)&back);
    if (rc || !back) FAIL("deserialise failed");
    free(buf);
    return back;
}

static void refuse_garbage(fmu *f)
{
    /* on an instance of its own: an error puts it in the error state */
    void *c = instantiate(f, "garbage");
    initialise(f, c);
    void *s = get_state(f, c);
    size_t n = 0;
    if (f->version == 2 ? f->sz2(c, s, &n) : f->sz3(c, s, &n)) FAIL("state size failed");
    unsigned char *buf = malloc(n);
    if (!buf) FAIL("oom");
    if (f->version == 2 ? f->ser2(c, s, (fmi2Byte *)buf, n) : f->ser3(c, s, buf, n)) FAIL("serialise failed");
    free_state(f, c, s);
    size_t lens[3] = {n - 1, 7, n};
    for (int k = 0; k < 3; k++) {
        if (k == 2) buf[n / 3] ^= 0x55;
        void *back = NULL;
        int rc = f->version == 2 ? f->de2(c, (const fmi2Byte *)buf, lens[k], (fmi2FMUstate *)&back)
                                 : f->de3(c, buf, lens[k], (fmi3FMUState *)&back);
        if (rc != 3 || back) FAIL("garbage state bytes were not refused with Error (%d)", rc);
    }
    free(buf);
    if (f->version == 2) f->free2(c); else f->free3(c);
}

static int set_value(fmu *f, void *c, unsigned vr, double v)
{
    return f->version == 2 ? f->set2(c, &vr, 1, &v) : f->set3(c, &vr, 1, &v, 1);
}

/* exit initialisation, returning the status (the trim at initialisation may fail) */
static int try_initialise(fmu *f, void *c)
{
    if (f->version == 2) {
        if (f->setup2(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) || f->enter2(c)) FAIL("enter initialisation");
        return f->exit2(c);
    }
    if (f->enter3(c, fmi3False, 0.0, 0.0, fmi3False, 0.0)) FAIL("enter initialisation");
    return f->exit3(c);
}

static void finish(fmu *f, void *c);

/* fmusim 0.0.39's --final-fmu-state-file / --initial-fmu-state-file calls: serialise a state of
 * c (at time t), deserialise it into a fresh instance that is never initialised, set it and
 * step there; free each state passing the state itself instead of its address (fmusim's
 * mistake: the FMU must free it, with no leak and no crash).  Returns the largest difference
 * of the fresh instance's outputs from c's over 5 further steps (0: bit for bit). */
static double fmusim_calls(fmu *f, void *c, double t)
{
    void *s = get_state(f, c);
    size_t n = 0;
    if (f->version == 2 ? f->sz2(c, s, &n) : f->sz3(c, s, &n)) FAIL("state size failed");
    unsigned char *buf = malloc(n);
    if (!buf) FAIL("oom");
    if (f->version == 2 ? f->ser2(c, s, (fmi2Byte *)buf, n) : f->ser3(c, s, buf, n)) FAIL("serialise failed");
    if (f->version == 2 ? f->fs2(c, (fmi2FMUstate *)s) : f->fs3(c, (fmi3FMUState *)s))
        FAIL("freeing a state passed as itself failed");
    void *fresh = instantiate(f, "fresh"), *back = NULL;
    int rc = f->version == 2 ? f->de2(fresh, (const fmi2Byte *)buf, n, (fmi2FMUstate *)&back)
                             : f->de3(fresh, buf, n, (fmi3FMUState *)&back);
    if (rc || !back) FAIL("deserialise into a fresh instance failed");
    free(buf);
    set_state(f, fresh, back);
    if (f->version == 2 ? f->fs2(fresh, (fmi2FMUstate *)back) : f->fs3(fresh, (fmi3FMUState *)back))
        FAIL("freeing a state passed as itself failed");
    double diff = 0.0;
    for (int k = 0; k < 5; k++, t += H) {
        if (step(f, c, t, H) || step(f, fresh, t, H)) FAIL("step after a state set into a fresh instance");
        diff = fmax(diff, fabs(value(f, fresh) - value(f, c)));
    }
    finish(f, fresh);
    return diff;
}

static void finish(fmu *f, void *c)
{
    if (f->version == 2) { if (f->term2(c)) FAIL("terminate"); f->free2(c); }
    else { if (f->term3(c)) FAIL("terminate"); f->free3(c); }
}

int main(int argc, char **argv)
{
    if (argc != 11) FAIL("usage: host VERSION DIR_A ID_A TOKEN_A VR_A DIR_B ID_B TOKEN_B VR_B VR_A_TRIM_AIRSPEED");
    int version = atoi(argv[1]);
    fmu A, B;
    load(&A, version, argv[2], argv[3], argv[4], (unsigned)atoi(argv[5]));
    load(&B, version, argv[6], argv[7], argv[8], (unsigned)atoi(argv[9]));
    void *a1 = instantiate(&A, "a1"), *a2 = instantiate(&A, "a2"), *b1 = instantiate(&B, "b1");
    initialise(&A, a1);
    initialise(&A, a2);
    initialise(&B, b1);
    double t = 0.0, ya[NSTEP], yb[NSTEP];
    for (int k = 0; k < NSTEP; k++, t += H) {
        if (step(&A, a1, t, H) || step(&A, a2, t, H) || step(&B, b1, t, H)) FAIL("step %d failed", k);
        ya[k] = value(&A, a1);
        yb[k] = value(&B, b1);
        if (value(&A, a2) != ya[k]) FAIL("two instances of one FMU differ");
    }
    /* rollback: save, step on, restore, step again */
    void *s = get_state(&A, a1);
    double t0 = t, first[5], again[5], third[5];
    for (int k = 0; k < 5; k++, t += H) { if (step(&A, a1, t, H)) FAIL("step"); first[k] = value(&A, a1); }
    set_state(&A, a1, s);
    t = t0;
    for (int k = 0; k < 5; k++, t += H) { if (step(&A, a1, t, H)) FAIL("step"); again[k] = value(&A, a1); }
    void *back = round_trip(&A, a1, s);
    set_state(&A, a1, back);
    t = t0;
    for (int k = 0; k < 5; k++, t += H) { if (step(&A, a1, t, H)) FAIL("step"); third[k] = value(&A, a1); }
    free_state(&A, a1, back);
    free_state(&A, a1, s);
    double rollback_diff = 0.0;
    for (int k = 0; k < 5; k++) rollback_diff = fmax(rollback_diff, fmax(fabs(first[k] - again[k]), fabs(first[k] - third[k])));
    double fresh_diff = fmusim_calls(&A, a1, t);
    refuse_garbage(&A);
    /* reset and run again: the same values */
    if (version == 2 ? A.reset2(a2) : A.reset3(a2)) FAIL("reset");
    initialise(&A, a2);
    double reset_diff = 0.0;
    t = 0.0;
    for (int k = 0; k < NSTEP; k++, t += H) {
        if (step(&A, a2, t, H)) FAIL("step after reset");
        reset_diff = fmax(reset_diff, fabs(value(&A, a2) - ya[k]));
    }
    /* a trim at initialisation at another airspeed (25 m/s), then, after a reset, one that fails
     * (8 m/s: the control saturates): Error, the instance freed from its error state */
    unsigned vr_trim = (unsigned)atoi(argv[10]);
    void *a3 = instantiate(&A, "a3");
    if (set_value(&A, a3, vr_trim, 25.0)) FAIL("setting trim_airspeed_m_s");
    if (try_initialise(&A, a3)) FAIL("the trim at 25 m/s failed");
    t = 0.0;
    for (int k = 0; k < NSTEP; k++, t += H)
        if (step(&A, a3, t, H)) FAIL("step of the trimmed instance");
    double trimmed = value(&A, a3);
    if (version == 2 ? A.reset2(a3) : A.reset3(a3)) FAIL("reset after the trim");
    if (set_value(&A, a3, vr_trim, 8.0)) FAIL("setting trim_airspeed_m_s");
    int trim_fail_status = try_initialise(&A, a3);
    if (version == 2) A.free2(a3); else A.free3(a3);
    finish(&A, a1);
    finish(&A, a2);
    finish(&B, b1);
    if (dlclose(A.lib) || dlclose(B.lib)) FAIL("dlclose");
    printf("a=%.17g\nb=%.17g\nrollback_diff=%g\nreset_diff=%g\nfresh_diff=%g\ntrimmed=%.17g\ntrim_fail_status=%d\n",
           ya[NSTEP - 1], yb[NSTEP - 1], rollback_diff, reset_diff, fresh_diff, trimmed, trim_fail_status);
    return 0;
}
