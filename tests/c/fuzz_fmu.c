/* A fuzzer of the FMUs (issue 26 Build 5): mutated FMU state images, model data images and FMI
 * call sequences, against FMI 2.0 and 3.0.  One input:
 *
 *   byte 0: bits 0-1 the target (0 a serialised FMU state, 1 or 3 a call sequence, 2 a model data
 *           image), bit 2 the FMI version (0: 2.0, 1: 3.0), bit 3 reseal (write the image's FNV-1a
 *           checksums again, as a forger with the documented format would), bit 4 patch (the
 *           rest is a list of edits of a valid image the harness made: u16 offset, u8 length
 *           1..16, the bytes; else the rest is the whole image)
 *   then the payload.
 *
 * Every input starts from a fresh instance; what must hold is that nothing crashes, reads
 * outside its memory, converts a float out of range or leaks (the sanitizers, valgrind or the
 * allocator say so), whatever the FMU answers.  The FMUs: environment FUZZ_FMU2 and FUZZ_FMU3,
 * folders of extracted FMUs (their binaries loaded with dlopen; with -DFUZZ_LINKED the FMU
 * sources are linked in instead, for libFuzzer's coverage).
 *
 * Built with clang -fsanitize=fuzzer (-DFUZZ_LIBFUZZER): libFuzzer's main.  Otherwise its own
 * main, a seeded mutation loop:
 *   fuzz_fmu [-runs N] [-seed S] CORPUS_DIR_OR_FILE...
 * replays every corpus input, then N mutated ones (bit flips, interesting bytes and doubles,
 * insertions, deletions, splices), deterministically for a seed.  C99 + POSIX (dirent, mkdtemp). */
#define _POSIX_C_SOURCE 200809L
#include "fmi_host.h"

#include <dirent.h>
#include <float.h>
#include <stdint.h>
#include <sys/stat.h>
#include <unistd.h>

#if defined(FUZZ_LINKED)
/* the FMU sources linked in, with the standard names (FMI*_OVERRIDE_FUNCTION_PREFIX) */
#define FUNCTIONS2(X) X(i2, fmi2Instantiate) X(free2, fmi2FreeInstance) X(setup2, fmi2SetupExperiment) \
    X(enter2, fmi2EnterInitializationMode) X(exit2, fmi2ExitInitializationMode) X(step2, fmi2DoStep) \
    X(get2, fmi2GetReal) X(set2, fmi2SetReal) X(term2, fmi2Terminate) X(reset2, fmi2Reset) \
    X(gs2, fmi2GetFMUstate) X(ss2, fmi2SetFMUstate) X(fs2, fmi2FreeFMUstate) X(sz2, fmi2SerializedFMUstateSize) \
    X(ser2, fmi2SerializeFMUstate) X(de2, fmi2DeSerializeFMUstate) X(rs2, fmi2GetRealStatus)
#define FUNCTIONS3(X) X(i3, fmi3InstantiateCoSimulation) X(free3, fmi3FreeInstance) \
    X(enter3, fmi3EnterInitializationMode) X(exit3, fmi3ExitInitializationMode) X(step3, fmi3DoStep) \
    X(get3, fmi3GetFloat64) X(set3, fmi3SetFloat64) X(term3, fmi3Terminate) X(reset3, fmi3Reset) \
    X(gs3, fmi3GetFMUState) X(ss3, fmi3SetFMUState) X(fs3, fmi3FreeFMUState) X(sz3, fmi3SerializedFMUStateSize) \
    X(ser3, fmi3SerializeFMUState) X(de3, fmi3DeserializeFMUState)
#define DECLARE(field, name) extern name##TYPE name;
#define FILL(field, name) f->field = name;
FUNCTIONS2(DECLARE)
FUNCTIONS3(DECLARE)
extern fmi2GetDirectionalDerivativeTYPE fmi2GetDirectionalDerivative;
extern fmi3GetDirectionalDerivativeTYPE fmi3GetDirectionalDerivative;
#endif

typedef struct {
    int ready;
    fh_fmu f;
    char dir[4096], id[256], token[256], tmp[4096], tmp_resources[4200];
    unsigned nvar;                 /* the largest value reference */
    unsigned char *state;          /* a valid serialised state (after 5 steps) */
    size_t state_len;
    unsigned char *model;          /* the model data image */
    size_t model_len;
    fmi2GetDirectionalDerivativeTYPE *dd2;
    fmi3GetDirectionalDerivativeTYPE *dd3;
} target;

static target T[2];

/* how far the inputs got (printed by the mutation loop: a fuzzer that never passes the first
 * check tests nothing) */
static long n_state_accepted, n_data_instantiated, n_calls, n_steps_ok;

static void die(const char *what)
{
    fprintf(stderr, "fuzz_fmu set-up: %s (%s)\n", what, fh_last_message);
    exit(2);
}

static unsigned char *slurp(const char *path, size_t *len)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return NULL;
    unsigned char *buf = NULL;
    long n = -1;
    if (fseek(fp, 0, SEEK_END) == 0) n = ftell(fp);
    if (n >= 0 && fseek(fp, 0, SEEK_SET) == 0 && (buf = malloc((size_t)n + 1)) &&
        fread(buf, 1, (size_t)n, fp) != (size_t)n) {
        free(buf);
        buf = NULL;
    }
    fclose(fp);
    *len = buf ? (size_t)n : 0;
    return buf;
}

/* the attribute value after `key="` in text into out */
static int attribute(const char *text, const char *key, char *out, size_t n)
{
    const char *p = strstr(text, key);
    if (!p) return 1;
    p += strlen(key);
    size_t k = 0;
    while (*p && *p != '"' && k + 1 < n) out[k++] = *p++;
    out[k] = '\0';
    return 0;
}

static void cleanup(void);

static void setup(int v)
{
    target *t = &T[v - 2];
    if (t->ready) return;
    static int registered = 0;
    if (!registered++) atexit(cleanup); /* (libFuzzer's main exits without returning) */
    const char *dir = getenv(v == 2 ? "FUZZ_FMU2" : "FUZZ_FMU3");
    if (!dir) die(v == 2 ? "FUZZ_FMU2 is not set" : "FUZZ_FMU3 is not set");
    snprintf(t->dir, sizeof t->dir, "%s", dir);
    char path[4300];
    size_t n = 0;
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    char *md = (char *)slurp(path, &n);
    if (!md) die("cannot read modelDescription.xml");
    md[n] = '\0';
    if (attribute(md, "modelIdentifier=\"", t->id, sizeof t->id) ||
        attribute(md, v == 2 ? "guid=\"" : "instantiationToken=\"", t->token, sizeof t->token))
        die("no model identifier or token");
    for (const char *p = md; (p = strstr(p, "valueReference=\"")); p++) {
        unsigned vr = (unsigned)strtoul(p + 16, NULL, 10);
        if (vr > t->nvar) t->nvar = vr;
    }
    free(md);
#if defined(FUZZ_LINKED)
    {
        fh_fmu *f = &t->f;
        memset(f, 0, sizeof *f);
        f->v = v;
        if (v == 2) {
            FUNCTIONS2(FILL)
            snprintf(f->resources, sizeof f->resources, "file://%s/resources", dir);
            t->dd2 = fmi2GetDirectionalDerivative;
        } else {
            FUNCTIONS3(FILL)
            snprintf(f->resources, sizeof f->resources, "%s/resources/", dir);
            t->dd3 = fmi3GetDirectionalDerivative;
        }
    }
#else
    if (fh_load(&t->f, v, dir, t->id, NULL)) die("cannot load the binary");
    if (v == 2) t->dd2 = (fmi2GetDirectionalDerivativeTYPE *)fh_sym(&t->f, "fmi2GetDirectionalDerivative");
    else t->dd3 = (fmi3GetDirectionalDerivativeTYPE *)fh_sym(&t->f, "fmi3GetDirectionalDerivative");
#endif
    t->f.token = t->token;
    snprintf(path, sizeof path, "%s/resources/flexbeam_model.fbd", dir);
    if (!(t->model = slurp(path, &t->model_len))) die("cannot read the model data");
    /* a folder of its own for mutated model data */
    char tmp[64] = "/tmp/fuzz_fmu_XXXXXX";
    if (!mkdtemp(tmp)) die("mkdtemp");
    snprintf(t->tmp, sizeof t->tmp, "%s", tmp);
    snprintf(t->tmp_resources, sizeof t->tmp_resources, "%s/resources", tmp);
    if (mkdir(t->tmp_resources, 0700)) die("mkdir");
    /* a valid state: 5 steps after initialisation */
    void *c = fh_instantiate(&t->f, "setup", NULL), *s = NULL;
    if (!c || fh_init(&t->f, c)) die("instantiate and initialise");
    for (int k = 0; k < 5; k++)
        if (fh_step(&t->f, c, 0.01 * k, 0.01)) die("step");
    if (fh_get_state(&t->f, c, &s) || fh_state_size(&t->f, c, s, &t->state_len)) die("get state");
    t->state = malloc(t->state_len);
    if (!t->state || fh_serialize(&t->f, c, s, t->state, t->state_len)) die("serialise");
    if (fh_free_state(&t->f, c, &s)) die("free state");
    fh_free(&t->f, c);
    t->ready = 1;
}

static void cleanup(void)
{
    for (int k = 0; k < 2; k++) {
        if (!T[k].ready) continue;
        char path[4400];
        snprintf(path, sizeof path, "%s/flexbeam_model.fbd", T[k].tmp_resources);
        remove(path);
        rmdir(T[k].tmp_resources);
        rmdir(T[k].tmp);
        free(T[k].state);
        free(T[k].model);
#if !defined(FUZZ_LINKED)
        dlclose(T[k].f.lib);
#endif
        T[k].ready = 0;
    }
}

/* ------------------------------------------------------------------ reading the input */

typedef struct {
    const uint8_t *p;
    size_t n;
} cursor;

static unsigned byte(cursor *c)
{
    if (!c->n) return 0;
    c->n--;
    return *c->p++;
}

static double raw_double(cursor *c)
{
    unsigned char b[8] = {0};
    for (int k = 0; k < 8; k++) b[k] = (unsigned char)byte(c);
    double x;
    memcpy(&x, b, 8);
    return x;
}

static const double INTERESTING[] = {0.0, -0.0, 1.0, -1.0, 0.01, 0.5, 25.0, 1e-17, 1e-9, 1e-300, 1e300, 3e9,
                                     2147483648.0, 9.3e18, DBL_MAX, DBL_MIN, NAN, INFINITY, -INFINITY};
#define N_INTERESTING (sizeof INTERESTING / sizeof INTERESTING[0])

static double value(cursor *c)
{
    unsigned sel = byte(c);
    return sel < 200 ? INTERESTING[sel % N_INTERESTING] : raw_double(c);
}

/* a step size: mostly short ones; a long raw one is shortened (a doStep of up to 1e5 internal
 * steps is allowed and would only slow the fuzzer), extreme ones kept (refused at once) */
static double step_size(cursor *c)
{
    static const double H[] = {0.01, 0.02, 0.05, 0.005, 0.013, 1e-12, 1e-9, 0.25};
    unsigned sel = byte(c);
    if (sel < 200) return H[sel % 8];
    double h = raw_double(c);
    if (isfinite(h) && fabs(h) > 0.25 && fabs(h) < 1e6) h = copysign(0.25, h);
    return h;
}

/* the edits of a patch-mode payload onto img (n bytes) */
static void patch(unsigned char *img, size_t n, cursor *c)
{
    while (c->n >= 3 && n) {
        size_t off = (byte(c) | byte(c) << 8) % n, len = 1 + byte(c) % 16;
        for (size_t k = 0; k < len && c->n; k++) img[(off + k) % n] = (unsigned char)byte(c);
    }
}

/* an FMU state image with both its checksums written again (lengths from its header, bounded) */
static void reseal_state(unsigned char *b, size_t n)
{
    if (n < 40) return;
    size_t elen = (size_t)fh_get64(b + 16), off = fh_state_engine_offset(b, n);
    if (off && elen >= 8)
        fh_put64(b + off + elen - 8, fh_fnv1a(b + off, elen - 8));
    fh_put64(b + n - 8, fh_fnv1a(b, n - 8));
}

/* ------------------------------------------------------------------ the targets */

/* the image an input makes: the rest of it (raw), or the edits it lists of base (patch mode);
 * NULL if out of memory */
static unsigned char *image_of(const unsigned char *base, size_t base_len, int patched, cursor *in, size_t *n)
{
    *n = patched ? base_len : in->n;
    unsigned char *img = malloc(*n ? *n : 1);
    if (!img) return NULL;
    memcpy(img, patched ? base : in->p, *n);
    if (patched) patch(img, *n, in);
    return img;
}

static void state_target(target *t, int reseal, int patched, cursor *in)
{
    size_t n;
    unsigned char *img = image_of(t->state, t->state_len, patched, in, &n);
    if (!img) return;
    if (reseal) reseal_state(img, n);
    fh_fmu *f = &t->f;
    void *c = fh_instantiate(f, "fuzz", NULL), *s = NULL;
    if (c && !fh_init(f, c) && !fh_deserialize(f, c, img, n, &s)) {
        n_state_accepted++;
        double tm = 0.0, y;
        if (!fh_set_state(f, c, s) && !fh_time(f, c, &tm)) {
            (void)fh_step(f, c, tm, 0.01);
            for (unsigned vr = 1; vr <= t->nvar; vr++) (void)fh_get(f, c, vr, &y);
        }
        (void)fh_free_state(f, c, &s);
    }
    if (c) fh_free(f, c);
    free(img);
}

static void data_target(target *t, int reseal, int patched, cursor *in)
{
    size_t n;
    unsigned char *img = image_of(t->model, t->model_len, patched, in, &n);
    if (!img) return;
    if (reseal && n >= 8) fh_put64(img + n - 8, fh_fnv1a(img, n - 8));
    char path[4400], loc[4500];
    snprintf(path, sizeof path, "%s/flexbeam_model.fbd", t->tmp_resources);
    FILE *fp = fopen(path, "wb");
    if (!fp) die("cannot write the model data");
    size_t w = fwrite(img, 1, n, fp);
    fclose(fp);
    free(img);
    if (w != n) die("short write");
    if (t->f.v == 2) snprintf(loc, sizeof loc, "file://%s", t->tmp_resources);
    else snprintf(loc, sizeof loc, "%s/", t->tmp_resources);
    fh_fmu *f = &t->f;
    void *c = fh_instantiate(f, "fuzz", loc), *s = NULL;
    if (!c) return;
    n_data_instantiated++;
    double y;
    size_t sz = 0;
    if (!fh_init(f, c) && !fh_step(f, c, 0.0, 0.01) && !fh_get(f, c, 1, &y) && !fh_get_state(f, c, &s) &&
        !fh_state_size(f, c, s, &sz)) {
        unsigned char *buf = malloc(sz ? sz : 1);
        void *back = NULL;
        if (buf && !fh_serialize(f, c, s, buf, sz) && !fh_deserialize(f, c, buf, sz, &back)) {
            (void)fh_set_state(f, c, back);
            (void)fh_free_state(f, c, &back);
        }
        free(buf);
    }
    if (s) (void)fh_free_state(f, c, &s);
    fh_free(f, c);
}

#define N_SLOTS 4

/* a sequence of FMI calls with fuzzed arguments and order on one instance (re-created when
 * freed); states in N_SLOTS variables the calls pass (possibly NULL, freed or stale: the FMU
 * must look them up, never dereference them) */
static void call_target(target *t, cursor *in)
{
    fh_fmu *f = &t->f;
    void *c = fh_instantiate(f, "fuzz", NULL), *slot[N_SLOTS] = {NULL, NULL, NULL, NULL};
    if (!c) return;
    size_t cap = t->state_len + 64, len = 0;
    unsigned char *buf = calloc(cap, 1);
    if (!buf) {
        fh_free(f, c);
        return;
    }
    n_calls++;
    for (int ops = 0; ops < 64 && in->n; ops++) {
        unsigned op = byte(in) % 20, k = byte(in) % N_SLOTS;
        unsigned vr = byte(in) % (t->nvar + 2);
        double x, tm = 0.0;
        switch (op) {
        case 0: (void)fh_init(f, c); break;
        case 1: (void)fh_enter(f, c); break;
        case 2: (void)fh_exit(f, c); break;
        case 3: {
            double h = step_size(in);
            if (fh_time(f, c, &tm)) tm = 0.0;
            if (byte(in) > 240) tm = value(in);
            n_steps_ok += fh_step(f, c, tm, h) == 0;
            break;
        }
        case 4: (void)fh_set(f, c, vr, value(in)); break;
        case 5: (void)fh_get(f, c, vr, &x); break;
        case 6: (void)fh_get_state(f, c, &slot[k]); break;
        case 7: (void)fh_set_state(f, c, slot[k]); break;
        case 8: (void)fh_free_state(f, c, &slot[k]); break;
        case 9: {
            size_t n = 0;
            if (!fh_state_size(f, c, slot[k], &n) && n <= cap && !fh_serialize(f, c, slot[k], buf, n)) len = n;
            break;
        }
        case 10: (void)fh_deserialize(f, c, buf, byte(in) > 250 ? len / 2 : len, &slot[k]); break;
        case 11:
            if (len) buf[(byte(in) | byte(in) << 8) % len] = (unsigned char)byte(in);
            break;
        case 12: (void)fh_reset(f, c); break;
        case 13: (void)fh_terminate(f, c); break;
        case 14: /* a new instance; the slots keep their (now dangling) pointers */
            fh_free(f, c);
            if (!(c = fh_instantiate(f, "fuzz", NULL))) {
                free(buf);
                return;
            }
            break;
        case 15: {
            unsigned unk = vr, known = byte(in) % (t->nvar + 2);
            double seed = value(in), sens = 0.0;
            if (f->v == 2) (void)t->dd2(c, &unk, 1, &known, 1, &seed, &sens);
            else (void)t->dd3(c, &unk, 1, &known, 1, &seed, 1, &sens, 1);
            break;
        }
        case 16: (void)fh_time(f, c, &tm); break;
        case 17:
            if (f->v == 2) (void)f->setup2(c, fmi2True, value(in), value(in), byte(in) & 1, value(in));
            else (void)f->enter3(c, fmi3True, value(in), value(in), byte(in) & 1, value(in));
            break;
        case 18: { /* a batch of values, one call */
            unsigned vrs[4];
            double vals[4];
            for (int j = 0; j < 4; j++) vrs[j] = byte(in) % (t->nvar + 2), vals[j] = value(in);
            if (f->v == 2) (void)f->set2(c, vrs, 4, vals);
            else (void)f->set3(c, vrs, 4, vals, 4);
            break;
        }
        case 19: slot[(k + 1) % N_SLOTS] = slot[k]; break; /* a copy of the pointer: later a stale one */
        }
    }
    free(buf);
    fh_free(f, c); /* with the states still held: freeInstance frees them */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) return 0;
    unsigned head = data[0];
    int v = head & 4 ? 3 : 2, reseal = (head >> 3) & 1, patched = (head >> 4) & 1;
    setup(v);
    cursor in = {data + 1, size - 1};
    switch (head & 3) {
    case 0: state_target(&T[v - 2], reseal, patched, &in); break;
    case 2: data_target(&T[v - 2], reseal, patched, &in); break;
    default: call_target(&T[v - 2], &in); break;
    }
    return 0;
}

#if !defined(FUZZ_LIBFUZZER)
/* ------------------------------------------------------------------ the mutation loop */

static uint64_t rng_state = 0x9E3779B97F4A7C15ULL;

static uint64_t rnd(void) /* xorshift64* */
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 2685821657736338717ULL;
}

typedef struct {
    unsigned char *p;
    size_t n;
} blob;

static blob *corpus;
static size_t n_corpus, cap_corpus;

static void add(unsigned char *p, size_t n)
{
    if (n_corpus == cap_corpus) {
        cap_corpus = cap_corpus ? 2 * cap_corpus : 64;
        corpus = realloc(corpus, cap_corpus * sizeof *corpus);
        if (!corpus) exit(2);
    }
    corpus[n_corpus].p = p;
    corpus[n_corpus++].n = n;
}

static void load(const char *path)
{
    struct stat st;
    if (stat(path, &st)) {
        fprintf(stderr, "no such corpus: %s\n", path);
        exit(2);
    }
    if (S_ISDIR(st.st_mode)) {
        DIR *d = opendir(path);
        struct dirent *e;
        char sub[4400];
        while (d && (e = readdir(d)))
            if (e->d_name[0] != '.') {
                snprintf(sub, sizeof sub, "%s/%s", path, e->d_name);
                load(sub);
            }
        if (d) closedir(d);
        return;
    }
    size_t n;
    unsigned char *p = slurp(path, &n);
    if (p) add(p, n);
}

#define MAX_LEN 4096

static size_t mutate(unsigned char *b, size_t n)
{
    int m = 1 + (int)(rnd() % 6);
    for (int j = 0; j < m; j++) {
        size_t at = n ? rnd() % n : 0;
        switch (rnd() % 7) {
        case 0: if (n) b[at] ^= (unsigned char)(1u << (rnd() % 8)); break;
        case 1: if (n) b[at] = (unsigned char)rnd(); break;
        case 2: if (n) b[at] = (unsigned char[]){0, 1, 0x7f, 0x80, 0xff, 200, 250}[rnd() % 7]; break;
        case 3: if (n < MAX_LEN) { memmove(b + at + 1, b + at, n - at); b[at] = (unsigned char)rnd(); n++; } break;
        case 4: if (n > 1) { memmove(b + at, b + at + 1, n - at - 1); n--; } break;
        case 5: /* an interesting double (as the call target reads raw ones) */
            if (n >= 9) {
                double x = INTERESTING[rnd() % N_INTERESTING];
                at = 1 + rnd() % (n - 8);
                memcpy(b + at, &x, 8);
            }
            break;
        case 6: { /* splice a piece of another input */
            const blob *o = &corpus[rnd() % n_corpus];
            if (o->n > 1 && n > 1) {
                size_t from = rnd() % o->n, len = 1 + rnd() % (o->n - from);
                if (at + len > MAX_LEN) len = MAX_LEN - at;
                if (at + len > n) n = at + len;
                memcpy(b + at, o->p + from, len);
            }
            break;
        }
        }
    }
    if (n == 0) b[n++] = (unsigned char)rnd();
    return n;
}

int main(int argc, char **argv)
{
    long runs = 0;
    int k = 1;
    for (; k + 1 < argc && argv[k][0] == '-'; k += 2) {
        if (!strcmp(argv[k], "-runs")) runs = atol(argv[k + 1]);
        else if (!strcmp(argv[k], "-seed")) rng_state ^= (uint64_t)strtoull(argv[k + 1], NULL, 10) * 0x2545F4914F6CDD1DULL;
        else break;
    }
    for (; k < argc; k++) load(argv[k]);
    if (!n_corpus) {
        fprintf(stderr, "no corpus inputs\n");
        return 2;
    }
    for (size_t j = 0; j < n_corpus; j++) (void)LLVMFuzzerTestOneInput(corpus[j].p, corpus[j].n);
    unsigned char *b = malloc(MAX_LEN + 16);
    if (!b) return 2;
    for (long r = 0; r < runs; r++) {
        const blob *o = &corpus[rnd() % n_corpus];
        size_t n = o->n < MAX_LEN ? o->n : MAX_LEN;
        memcpy(b, o->p, n);
        n = mutate(b, n);
        (void)LLVMFuzzerTestOneInput(b, n);
    }
    free(b);
    for (size_t j = 0; j < n_corpus; j++) free(corpus[j].p);
    free(corpus);
    printf("fuzz_fmu: %zu corpus inputs, %ld mutated runs: clean (states accepted %ld, data images instantiated "
           "%ld, call sequences %ld with %ld steps taken)\n", n_corpus, runs, n_state_accepted, n_data_instantiated,
           n_calls, n_steps_ok);
    return 0;
}
#endif
