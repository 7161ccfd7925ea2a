/* Regressions of issue 26 (a hostile importer's findings) as one C host, FMI 2.0 or 3.0:
 *
 *   regress_fmu VERSION DIR ID TOKEN VR_AIRSPEED VR_STEP VR_TRIM_AIRSPEED VR_TRIM_ALPHA CHECK [ARGS...]
 *
 * CHECK is one of: long_step, double_free, leak, tiny_trim, uri, get_instantiated, error_state,
 * forged, calc_param.  Exit 0: the FMU answered as the standard and fmu_src/README.md say;
 * otherwise "FAIL: ..." on stderr and exit 1.  Built with ASan/UBSan (-fsanitize=float-cast-
 * overflow too) by tests/c/test_fmu_regressions.py, against FMU binaries built the same way;
 * `leak` relies on LeakSanitizer (or valgrind) to see what freeInstance does not free. */
#include "fmi_host.h"

#define FAIL(...) do { fprintf(stderr, "FAIL: "); fprintf(stderr, __VA_ARGS__); \
                       fprintf(stderr, " (last FMU message: %s)\n", fh_last_message); exit(1); } while (0)
#define EXPECT(call, want) do { int rc_ = (call); if (rc_ != (want)) FAIL("%s returned %d, expected %d", #call, rc_, \
                                                                           (want)); } while (0)

static fh_fmu F;
static unsigned VR_AIRSPEED, VR_STEP, VR_TRIM_AIRSPEED, VR_TRIM_ALPHA;

static void *fresh(void)
{
    void *c = fh_instantiate(&F, "regress", NULL);
    if (!c) FAIL("instantiation failed");
    return c;
}

static void *started(void)
{
    void *c = fresh();
    EXPECT(fh_init(&F, c), 0);
    return c;
}

/* 1: any finite positive step runs (counted without overflow) or is discarded before anything
 * is computed; internal_step_s has a declared maximum */
static void long_step(void)
{
    const double bad[] = {2.0, 1e-300, 3e9};     /* above its max (1 s), below its min (1e-9 s) */
    for (int k = 0; k < 3; k++) {
        void *b = fresh();
        EXPECT(fh_set(&F, b, VR_STEP, bad[k]), 3);  /* (an Error: the instance is then in the error state) */
        fh_free(&F, b);
    }
    void *c = fresh();
    EXPECT(fh_set(&F, c, VR_STEP, 1.0), 0);      /* the declared max is a value */
    EXPECT(fh_set(&F, c, VR_STEP, 0.01), 0);
    EXPECT(fh_init(&F, c), 0);
    double t = -1, v0 = 0, v1 = 0;
    EXPECT(fh_get(&F, c, VR_AIRSPEED, &v0), 0);
    EXPECT(fh_step(&F, c, 0.0, 3e7), 2);         /* 3e9 internal steps: it used to overflow an int */
    EXPECT(fh_time(&F, c, &t), 0);
    if (t != 0.0) FAIL("the discarded step moved the time to %g", t);
    if (F.v == 2) {                               /* stepFailed: a reset goes back */
        EXPECT(fh_reset(&F, c), 0);
        EXPECT(fh_init(&F, c), 0);
    }
    EXPECT(fh_step(&F, c, 0.0, 1000.01), 2);     /* 100 001 internal steps of 0.01 s */
    if (F.v == 2) {
        EXPECT(fh_reset(&F, c), 0);
        EXPECT(fh_init(&F, c), 0);
    }
    EXPECT(fh_step(&F, c, 0.0, 0.01), 0);
    EXPECT(fh_get(&F, c, VR_AIRSPEED, &v1), 0);
    if (!(fabs(v1 - v0) < 1e-6)) FAIL("the trimmed airspeed moved from %g to %g", v0, v1);
    fh_free(&F, c);
}

/* 2: a state freed twice (a stale copy of its pointer) is an Error, whatever the allocator;
 * the next two states are two */
static void double_free(void)
{
    void *c = started(), *s1 = NULL, *s2 = NULL, *s3 = NULL;
    EXPECT(fh_get_state(&F, c, &s1), 0);
    void *stale = s1;
    EXPECT(fh_free_state(&F, c, &s1), 0);
    if (s1) FAIL("freeFMUState did not set the variable to NULL");
    EXPECT(fh_free_state(&F, c, &stale), 3);
    EXPECT(fh_get_state(&F, c, &s2), 0);
    EXPECT(fh_get_state(&F, c, &s3), 0);
    if (!s2 || s2 == s3) FAIL("two getFMUState calls returned %p and %p", s2, s3);
    void *other = fresh();
    EXPECT(fh_set_state(&F, other, s2), 3);       /* another instance's state */
    fh_free(&F, other);
    EXPECT(fh_free_state(&F, c, &s2), 0);
    EXPECT(fh_free_state(&F, c, &s3), 0);
    fh_free(&F, c);
}

/* 7: freeInstance frees the states the importer did not (LeakSanitizer / valgrind watch) */
static void leak(void)
{
    void *c = started(), *s[3] = {NULL, NULL, NULL};
    for (int k = 0; k < 3; k++) {
        EXPECT(fh_get_state(&F, c, &s[k]), 0);
        EXPECT(fh_step(&F, c, 0.01 * k, 0.01), 0);
    }
    fh_free(&F, c);
}

/* 3: a trim airspeed of ~0 is refused (declared min), not reported trimmed; the declared min is
 * accepted by setReal (the trim then fails with a reason) */
static void tiny_trim(void)
{
    void *c = fresh();
    EXPECT(fh_set(&F, c, VR_TRIM_AIRSPEED, 1e-17), 3);
    fh_free(&F, c);
    c = fresh();
    EXPECT(fh_set(&F, c, VR_TRIM_AIRSPEED, 0.1), 0);
    EXPECT(fh_enter(&F, c), 0);
    EXPECT(fh_exit(&F, c), 3);
    if (!strstr(fh_last_message, "trim")) FAIL("no reason logged for the failed trim");
    fh_free(&F, c);
}

/* 4: resource locations, each argument "1:LOCATION" (instantiates) or "0:LOCATION" (refused) */
static void uri(int argc, char **argv)
{
    for (int k = 0; k < argc; k++) {
        int want = argv[k][0] == '1';
        void *c = fh_instantiate(&F, "uri", argv[k] + 2);
        if ((c != NULL) != want) FAIL("resource location '%s': %s", argv[k] + 2, c ? "accepted" : "refused");
        if (c) {
            EXPECT(fh_init(&F, c), 0);
            fh_free(&F, c);
        }
    }
}

/* 5: FMI 3.0 allows fmi3GetFloat64 in Instantiated (3.0.2); FMI 2.0's fmi2GetReal is not
 * allowed before initialisation mode */
static void get_instantiated(void)
{
    void *c = fresh();
    double v = NAN;
    if (F.v == 3) {
        EXPECT(fh_get(&F, c, VR_AIRSPEED, &v), 0);
        if (!(fabs(v - 20.0) < 1e-6)) FAIL("airspeed in Instantiated %g, the trim's is 20", v);
        EXPECT(fh_init(&F, c), 0);
    } else {
        EXPECT(fh_get(&F, c, VR_AIRSPEED, &v), 3);
    }
    fh_free(&F, c);
}

static unsigned char *serialize(void *c, void *s, size_t *n)
{
    EXPECT(fh_state_size(&F, c, s, n), 0);
    unsigned char *buf = malloc(*n);
    if (!buf) FAIL("out of memory");
    EXPECT(fh_serialize(&F, c, s, buf, *n), 0);
    return buf;
}

/* 8: a state taken in the error state serialises and deserialises */
static void error_state(void)
{
    void *c = started(), *s = NULL, *back = NULL;
    EXPECT(fh_step(&F, c, 0.0, 0.01), 0);
    EXPECT(fh_set(&F, c, VR_STEP, 0.02), 3);    /* a fixed parameter after initialisation: Error */
    EXPECT(fh_get_state(&F, c, &s), 0);
    size_t n = 0;
    unsigned char *buf = serialize(c, s, &n);
    EXPECT(fh_deserialize(&F, c, buf, n, &back), 0);
    EXPECT(fh_set_state(&F, c, back), 0);
    void *c2 = fresh(), *s2 = NULL;
    EXPECT(fh_deserialize(&F, c2, buf, n, &s2), 0);
    EXPECT(fh_set_state(&F, c2, s2), 0);
    EXPECT(fh_free_state(&F, c2, &s2), 0);
    fh_free(&F, c2);
    EXPECT(fh_free_state(&F, c, &s), 0);
    EXPECT(fh_free_state(&F, c, &back), 0);
    free(buf);
    fh_free(&F, c);
}

/* ---- 9: forged states (the formats of fmu_src/include/fb_engine.h) ---- */

typedef struct {
    size_t n, fmu_doubles, engine, engine_len, n_in, nx, nu, e_body, e_march;
} layout;

static layout layout_of(const unsigned char *buf, size_t n)
{
    layout L;
    L.n = n;
    L.n_in = fh_get32(buf + 12);
    L.engine_len = (size_t)fh_get64(buf + 16);
    L.fmu_doubles = 32;
    L.engine = fh_state_engine_offset(buf, n);      /* after time, start, mode, the parameters, the inputs */
    const unsigned char *e = buf + L.engine;
    L.nx = fh_get32(e + 12);
    L.nu = fh_get32(e + 16);
    if (!L.engine || memcmp(e, "FBSTATE", 8) || fh_get32(e + 20) != L.n_in || (L.engine - 32) % 8 ||
        (L.engine - 32) / 8 < 3 + 5 + L.n_in)
        FAIL("unexpected state layout");
    L.e_body = L.engine + 32;                         /* flags (3), options (6), gust (6), ... */
    L.e_march = L.e_body + 8 * (3 + 6 + 6 + L.n_in + L.nu + 5);
    return L;
}

static void put_double(unsigned char *p, double x)
{
    unsigned long long b;
    memcpy(&b, &x, 8);
    fh_put64(p, b);
}

/* both checksums written again, as a forger with the documented format would */
static void reseal(unsigned char *buf, const layout *L)
{
    unsigned char *e = buf + L->engine;
    fh_put64(e + L->engine_len - 8, fh_fnv1a(e, L->engine_len - 8));
    fh_put64(buf + L->n - 8, fh_fnv1a(buf, L->n - 8));
}

static void forged(void)
{
    void *c = started(), *s = NULL;
    for (int k = 0; k < 3; k++) EXPECT(fh_step(&F, c, 0.01 * k, 0.01), 0);
    EXPECT(fh_get_state(&F, c, &s), 0);
    size_t n = 0;
    unsigned char *good = serialize(c, s, &n), *bad = malloc(n);
    layout L = layout_of(good, n);
    const size_t m = L.e_march, pos = m + 8 * (7 + 3 * L.nx + L.nu), q = pos + 24;
    struct { const char *what; size_t off; double value; } forge[] = {
        {"FMU mode NaN", 48, NAN},
        {"FMU mode 99", 48, 99.0},
        {"FMU time 1e300", 32, 1e300},
        {"FMU start time NaN", 40, NAN},
        {"FMU internal_step_s 1e-300", 56, 1e-300},
        {"FMU internal_step_s 3e9", 56, 3e9},
        {"FMU trim airspeed 0", 56 + 8 * 2, 0.0},
        {"engine flag fresh 0.5", L.e_body, 0.5},
        {"engine internal_step_s 1e-300", L.e_body + 24, 1e-300},
        {"engine internal_step_s 3e9", L.e_body + 24, 3e9},
        {"engine max_iter 1e30", L.e_body + 24 + 24, 1e30},
        {"engine input NaN", L.e_body + 8 * 15, NAN},
        {"engine input change NaN", L.e_body + 8 * (15 + L.n_in), NAN},
        {"march time 1e300", m + 32, 1e300},
        {"march previous step -0.01", m + 40, -0.01},
        {"march history flag 2", m + 48, 2.0},
        {"march position 1e300", pos, 1e300},
        {"march quaternion w 2", q, 2.0},
    };
    memcpy(bad, good, n);
    reseal(bad, &L);
    void *t = NULL;
    EXPECT(fh_deserialize(&F, c, bad, n, &t), 0);    /* the forger's checksums are the FMU's */
    EXPECT(fh_free_state(&F, c, &t), 0);
    for (size_t k = 0; k < sizeof forge / sizeof forge[0]; k++) {
        memcpy(bad, good, n);
        put_double(bad + forge[k].off, forge[k].value);
        reseal(bad, &L);
        t = NULL;
        int rc = fh_deserialize(&F, c, bad, n, &t);
        if (rc != 3 || t) FAIL("forged state (%s) accepted: status %d", forge[k].what, rc);
    }
    EXPECT(fh_set_state(&F, c, s), 0);               /* the instance is unharmed */
    EXPECT(fh_step(&F, c, 0.03, 0.01), 0);
    EXPECT(fh_free_state(&F, c, &s), 0);
    free(good);
    free(bad);
    fh_free(&F, c);
}

/* 10: a calculated parameter is not "an output" */
static void calc_param(void)
{
    void *c = fresh();
    EXPECT(fh_set(&F, c, VR_TRIM_ALPHA, 0.1), 3);
    if (!strstr(fh_last_message, "calculated parameter")) FAIL("message: %s", fh_last_message);
    fh_free(&F, c);
}

int main(int argc, char **argv)
{
    if (argc < 10) {
        fprintf(stderr, "usage: regress_fmu VERSION DIR ID TOKEN VR_AIRSPEED VR_STEP VR_TRIM_AIRSPEED VR_TRIM_ALPHA "
                "CHECK [ARGS...]\n");
        return 2;
    }
    fh_quiet = getenv("FH_VERBOSE") == NULL;
    if (fh_load(&F, atoi(argv[1]), argv[2], argv[3], argv[4])) return 2;
    VR_AIRSPEED = (unsigned)atoi(argv[5]);
    VR_STEP = (unsigned)atoi(argv[6]);
    VR_TRIM_AIRSPEED = (unsigned)atoi(argv[7]);
    VR_TRIM_ALPHA = (unsigned)atoi(argv[8]);
    const char *check = argv[9];
    if (!strcmp(check, "long_step")) long_step();
    else if (!strcmp(check, "double_free")) double_free();
    else if (!strcmp(check, "leak")) leak();
    else if (!strcmp(check, "tiny_trim")) tiny_trim();
    else if (!strcmp(check, "uri")) uri(argc - 10, argv + 10);
    else if (!strcmp(check, "get_instantiated")) get_instantiated();
    else if (!strcmp(check, "error_state")) error_state();
    else if (!strcmp(check, "forged")) forged();
    else if (!strcmp(check, "calc_param")) calc_param();
    else {
        fprintf(stderr, "unknown check %s\n", check);
        return 2;
    }
    dlclose(F.lib);
    printf("%s: ok\n", check);
    return 0;
}
