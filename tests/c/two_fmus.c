/* Two source FMUs linked into ONE program (FMI 2.0 or 3.0, -DFMI_VERSION=2 or 3): the sources of
 * FMU A and FMU B, compiled as they are (each external name prefixed with its model identifier,
 * sources/include/fb_prefix.h), are called here by their prefixed names, side by side, and
 * compared with the shipped binaries of the same FMUs loaded with dlopen.
 *
 *   two_fmus DIR_A TOKEN_A VRS_A DIR_B TOKEN_B VRS_B
 *
 * VRS: comma-separated value references, a control input then the outputs to compare (as many
 * for both).  -DA_PREFIX=<id A>_ -DB_PREFIX=<id B>_ -DA_ID=<id A> -DB_ID=<id B> at compile time.
 * Both FMUs run 100 steps of 0.01 s with their control +0.01 rad from the start; prints
 * "max_rel_diff=<worst relative difference against the shipped binaries> moved=... apart=...". */
#include "fmi_host.h"

#define PASTE_(a, b) a##b
#define PASTE(a, b) PASTE_(a, b)
#define STR_(a) #a
#define STR(a) STR_(a)

#if FMI_VERSION == 2
#define FUNCTIONS(X) X(i2, fmi2Instantiate) X(free2, fmi2FreeInstance) X(setup2, fmi2SetupExperiment) \
    X(enter2, fmi2EnterInitializationMode) X(exit2, fmi2ExitInitializationMode) X(step2, fmi2DoStep) \
    X(get2, fmi2GetReal) X(set2, fmi2SetReal) X(term2, fmi2Terminate) X(reset2, fmi2Reset) \
    X(gs2, fmi2GetFMUstate) X(ss2, fmi2SetFMUstate) X(fs2, fmi2FreeFMUstate) X(sz2, fmi2SerializedFMUstateSize) \
    X(ser2, fmi2SerializeFMUstate) X(de2, fmi2DeSerializeFMUstate) X(rs2, fmi2GetRealStatus)
#else
#define FUNCTIONS(X) X(i3, fmi3InstantiateCoSimulation) X(free3, fmi3FreeInstance) \
    X(enter3, fmi3EnterInitializationMode) X(exit3, fmi3ExitInitializationMode) X(step3, fmi3DoStep) \
    X(get3, fmi3GetFloat64) X(set3, fmi3SetFloat64) X(term3, fmi3Terminate) X(reset3, fmi3Reset) \
    X(gs3, fmi3GetFMUState) X(ss3, fmi3SetFMUState) X(fs3, fmi3FreeFMUState) X(sz3, fmi3SerializedFMUStateSize) \
    X(ser3, fmi3SerializeFMUState) X(de3, fmi3DeserializeFMUState)
#endif

/* the prefixed functions of both FMUs, declared by their standard types */
#define DECLARE_A(field, name) extern PASTE(name, TYPE) PASTE(A_PREFIX, name);
#define DECLARE_B(field, name) extern PASTE(name, TYPE) PASTE(B_PREFIX, name);
FUNCTIONS(DECLARE_A)
FUNCTIONS(DECLARE_B)

#define FILL_A(field, name) f->field = PASTE(A_PREFIX, name);
#define FILL_B(field, name) f->field = PASTE(B_PREFIX, name);

static void linked(fh_fmu *f, int which, const char *dir, const char *token)
{
    memset(f, 0, sizeof *f);
    f->v = FMI_VERSION;
    f->token = token;
    if (which == 0) {
        FUNCTIONS(FILL_A)
    } else {
        FUNCTIONS(FILL_B)
    }
    if (FMI_VERSION == 2) snprintf(f->resources, sizeof f->resources, "file://%s/resources", dir);
    else snprintf(f->resources, sizeof f->resources, "%s/resources/", dir);
}

#define N_STEPS 100

/* the run: outputs after every step into y[N_STEPS][nout] */
static void run(fh_fmu *f, unsigned vr_flap, const unsigned *vr, int nout, double *y)
{
    void *c = fh_instantiate(f, "linked", NULL);
    double flap = 0.0, t = 0.0;
    if (!c || fh_init(f, c) || fh_get(f, c, vr_flap, &flap) || fh_set(f, c, vr_flap, flap + 0.01)) {
        fprintf(stderr, "start failed: %s\n", fh_last_message);
        exit(1);
    }
    for (int k = 0; k < N_STEPS; k++, t += 0.01) {
        if (fh_step(f, c, t, 0.01)) {
            fprintf(stderr, "step %d failed: %s\n", k, fh_last_message);
            exit(1);
        }
        for (int j = 0; j < nout; j++)
            if (fh_get(f, c, vr[j], &y[k * nout + j])) exit(1);
    }
    fh_free(f, c);
}

/* "vr,vr,..." into v (at most 64); the count */
static int parse_vrs(const char *text, unsigned *v)
{
    int n = 0;
    for (const char *p = text; *p && n < 64; n++) {
        v[n] = (unsigned)strtoul(p, NULL, 10);
        p = strchr(p, ',');
        if (!p) return n + 1;
        p++;
    }
    return n;
}

int main(int argc, char **argv)
{
    if (argc != 7) {
        fprintf(stderr, "usage: two_fmus DIR_A TOKEN_A VRS_A DIR_B TOKEN_B VRS_B\n");
        return 2;
    }
    unsigned vr[2][64];
    int nv = parse_vrs(argv[3], vr[0]);
    if (nv < 2 || parse_vrs(argv[6], vr[1]) != nv) return 2;
    const int nout = nv - 1;
    const char *ids[2] = {STR(A_ID), STR(B_ID)};
    double worst = 0.0, moved = 0.0;
    static double y_linked[2][N_STEPS * 64], y_shipped[2][N_STEPS * 64];
    fh_fmu lf[2], sf[2];
    for (int w = 0; w < 2; w++) linked(&lf[w], w, argv[1 + 3 * w], argv[2 + 3 * w]);
    /* instances of A and B in this program, then the shipped binaries */
    for (int w = 0; w < 2; w++) run(&lf[w], vr[w][0], vr[w] + 1, nout, y_linked[w]);
    for (int w = 0; w < 2; w++) {
        if (fh_load(&sf[w], FMI_VERSION, argv[1 + 3 * w], ids[w], argv[2 + 3 * w])) return 1;
        run(&sf[w], vr[w][0], vr[w] + 1, nout, y_shipped[w]);
        dlclose(sf[w].lib);
    }
    for (int w = 0; w < 2; w++)
        for (int i = 0; i < N_STEPS * nout; i++) {
            double a = y_linked[w][i], b = y_shipped[w][i];
            double d = fabs(a - b) / fmax(1.0, fabs(b));
            if (!(d <= worst)) worst = d; /* (NaN propagates) */
            if (i >= nout) moved = fmax(moved, fabs(y_linked[w][i] - y_linked[w][i % nout]));
        }
    /* the two models differ, and each one moved */
    double apart = 0.0;
    for (int i = 0; i < N_STEPS * nout; i++) apart = fmax(apart, fabs(y_linked[0][i] - y_linked[1][i]));
    printf("max_rel_diff=%.3g moved=%.3g apart=%.3g\n", worst, moved, apart);
    return 0;
}
